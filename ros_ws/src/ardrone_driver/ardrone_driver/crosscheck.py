"""Comparison helpers against the independent PyPI implementation ``pyardrone`` (tests, benchmarks).

pyardrone decodes navdata with ctypes structs and encodes AT commands with its own classes; these
helpers flatten its results to plain numbers in wire order so that they can be compared with
:mod:`ardrone_driver.navdata` field by field. Imported only where pyardrone is installed.
"""

from __future__ import annotations

import numpy as np


def flatten(value) -> list:
    """Numbers of a scalar, tuple or (nested) array in row-major order."""
    if isinstance(value, (tuple, list)):
        return [x for v in value for x in flatten(v)]
    if isinstance(value, np.ndarray):
        return [x.item() for x in value.reshape(-1)]
    if isinstance(value, bytes):  # pyardrone maps C ``char`` to a 1-byte bytes object
        return list(value) or [0]
    if hasattr(value, '_length_'):  # a ctypes array not converted by pyardrone
        return [x for v in value for x in flatten(v)]
    return [value]


def pyardrone_options(data: bytes) -> dict:
    """Decode with pyardrone: tag → flat list of field values (tag/size header excluded).

    Raises whatever pyardrone raises (it rejects unknown tags and non-SDK option sizes).
    """
    from pyardrone.navdata import NavData
    from pyardrone.navdata.options import index

    nav = NavData(data)
    out = {'_header': [nav.metadata.state, nav.metadata.sequence_number, nav.metadata.vision_flag]}
    for tag, cls in index.items():
        option = getattr(nav, cls._attrname, None)
        if option is None:
            continue
        values = []
        for name, _ctype in cls._fields_:
            if name in ('tag', 'size'):
                continue
            values.extend(flatten(getattr(option, name)))
        out[tag] = values
    return out


def ours_options(data: bytes) -> dict:
    """The same view from :mod:`ardrone_driver.navdata`."""
    from .navdata import decode

    nav = decode(data)
    out: dict = {'_header': [nav.state, nav.sequence, nav.vision_flag]}
    for option in nav.options.values():
        if option.tag == 0xFFFF or not option.fields:
            continue
        out[option.tag] = [x for v in option.fields.values() for x in flatten(v)]
    out[0xFFFF] = [nav.checksum]
    return out


def pyardrone_at(command_name: str, args: tuple, seq: int) -> bytes:
    """Encode with pyardrone's AT classes (its REF adds the same base bits as ours)."""
    from pyardrone import at as pat

    cls = getattr(pat, command_name)
    return cls(*args)._pack(seq)

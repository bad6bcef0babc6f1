"""Keyword arguments taken from parsed options or a configuration object, by name.

Command lines and nodes often pass options on one to one (``rate=args.rate, loop=args.loop``);
these helpers do it by the names of the options or of a dataclass's fields.
"""

from __future__ import annotations

import dataclasses
from typing import Any, TypeVar

T = TypeVar('T')


def keywords_from(source: object, *names: str) -> dict[str, Any]:
    """``{name: source.name}`` for each of ``names`` (an argparse namespace, a config object).

    Returns the dict, to be passed on as ``**keywords``; raises AttributeError naming the first
    attribute ``source`` does not have (a typo, an option the parser does not define).
    """
    return {name: getattr(source, name) for name in names}


def dataclass_from(cls: type[T], source: object, **given: Any) -> T:
    """An instance of the dataclass ``cls`` built from ``source``'s attributes of the same names.

    Each field takes its value from ``given`` if named there, else from ``source`` if it has an
    attribute of that name, else its default. Returns the instance; raises TypeError if ``cls``
    is not a dataclass, if ``given`` names something that is not a field, or if a field without
    a default gets no value.
    """
    if not dataclasses.is_dataclass(cls):
        raise TypeError(f'{cls!r} is not a dataclass')
    fields = [f.name for f in dataclasses.fields(cls) if f.init]
    unknown = sorted(set(given) - set(fields))
    if unknown:
        raise TypeError(f'{cls.__name__} has no field {", ".join(unknown)}')
    values = {name: getattr(source, name) for name in fields if name not in given and hasattr(source, name)}
    return cls(**values, **given)

"""Navdata datagrams: decoder, encoder, state bits, sequence filter (docs/protocols/ardrone2.md §3).

A datagram is a 16-byte little-endian header (magic, state mask, sequence, vision flag) followed by
TLV options (u16 tag, u16 size incl. header) ending with the checksum option (tag 0xFFFF, size 8,
u32 = byte sum of everything before it, §3.7). Unknown tags are skipped by size; options whose size
differs from the SDK struct are accepted (the known prefix is decoded when it fits, the rest kept).
"""

from __future__ import annotations

import enum
import struct
from dataclasses import dataclass, field
from typing import Iterable, Mapping

import numpy as np

from .navdata_options import CHECKSUM_TAG, LAYOUTS, pack_fields, unpack_fields

NAVDATA_MAGIC = 0x55667788
NAVDATA_MAGIC_ALT = 0x55667789  # accepted by node-ar-drone (§3.2)
HEADER = struct.Struct('<IIII')
OPTION_HEADER = struct.Struct('<HH')
CHECKSUM = struct.Struct('<HHI')
MAX_NAVDATA_SIZE = 4096


class DroneState(enum.IntFlag):
    """``def_ardrone_state_mask_t`` (§3.3)."""

    FLY = 1 << 0
    VIDEO = 1 << 1
    VISION = 1 << 2
    CONTROL = 1 << 3
    ALTITUDE = 1 << 4
    USER_FEEDBACK_START = 1 << 5
    COMMAND = 1 << 6  # ACK of a configuration command; cleared by AT*CTRL=n,5,0
    CAMERA = 1 << 7
    TRAVELLING = 1 << 8
    USB = 1 << 9
    NAVDATA_DEMO = 1 << 10
    NAVDATA_BOOTSTRAP = 1 << 11
    MOTORS = 1 << 12
    COM_LOST = 1 << 13
    SOFTWARE_FAULT = 1 << 14
    VBAT_LOW = 1 << 15
    USER_EL = 1 << 16
    TIMER_ELAPSED = 1 << 17
    MAGNETO_NEEDS_CALIB = 1 << 18
    ANGLES_OUT_OF_RANGE = 1 << 19
    WIND = 1 << 20
    ULTRASOUND = 1 << 21
    CUTOUT = 1 << 22
    PIC_VERSION = 1 << 23
    ATCODEC_THREAD_ON = 1 << 24
    NAVDATA_THREAD_ON = 1 << 25
    VIDEO_THREAD_ON = 1 << 26
    ACQ_THREAD_ON = 1 << 27
    CTRL_WATCHDOG = 1 << 28
    ADC_WATCHDOG = 1 << 29
    COM_WATCHDOG = 1 << 30
    EMERGENCY = 1 << 31


class ControlState(enum.IntEnum):
    """Major control state, high 16 bits of ``demo.ctrl_state`` (§3.5)."""

    DEFAULT = 0
    INIT = 1
    LANDED = 2
    FLYING = 3
    HOVERING = 4
    TEST = 5
    TRANS_TAKEOFF = 6
    TRANS_GOTOFIX = 7
    TRANS_LANDING = 8
    TRANS_LOOPING = 9


class NavdataError(ValueError):
    """A datagram that is not valid navdata; the reason is in the message, its class in ``kind``
    (given in the subclass's header: ``class BadMagic(NavdataError, kind='bad_magic')``)."""

    kind = 'malformed'

    def __init_subclass__(cls, kind: str = 'malformed', **kwargs) -> None:
        super().__init_subclass__(**kwargs)
        cls.kind = kind


class BadMagic(NavdataError, kind='bad_magic'): ...  # the first word is not a navdata magic


class Truncated(NavdataError, kind='truncated'): ...  # too short or long, or an option runs past the end


class BadOption(NavdataError, kind='bad_option'): ...  # an option size below 4, a checksum option not of 8


class MissingChecksum(NavdataError, kind='missing_checksum'): ...  # no checksum option at the end


class ChecksumMismatch(NavdataError, kind='checksum'): ...  # the byte sum differs from the checksum option


@dataclass
class NavdataOption:
    """One decoded option. ``fields`` is empty when the payload is shorter than the known layout or
    the tag is unknown; ``raw`` is always the payload, so re-encoding reproduces the bytes."""

    tag: int
    name: str
    size: int
    raw: bytes
    fields: dict = field(default_factory=dict)

    @property
    def size_matches(self) -> bool:
        layout = LAYOUTS.get(self.tag)
        return layout is not None and layout.size == self.size


@dataclass
class Navdata:
    state: int
    sequence: int
    vision_flag: int
    options: dict  # name → NavdataOption, in wire order
    checksum: int
    magic: int = NAVDATA_MAGIC
    unknown_tags: tuple = ()
    size_mismatches: tuple = ()

    def has(self, bit: DroneState) -> bool:
        return bool(self.state & bit)

    @property
    def demo(self) -> dict | None:
        opt = self.options.get('demo')
        return opt.fields if opt is not None and opt.fields else None

    def fields(self, name: str) -> dict | None:
        opt = self.options.get(name)
        return opt.fields if opt is not None and opt.fields else None

    @property
    def bootstrap(self) -> bool:
        return bool(self.state & DroneState.NAVDATA_BOOTSTRAP)

    @property
    def control_state(self) -> int | None:
        demo = self.demo
        return None if demo is None else demo['ctrl_state'] >> 16


def checksum(data: bytes | bytearray | memoryview) -> int:
    """Unsigned 32-bit byte sum (§3.7)."""
    if len(data) > 256:
        return int(np.frombuffer(data, dtype=np.uint8).sum(dtype=np.uint64)) & 0xFFFFFFFF
    return sum(data) & 0xFFFFFFFF


def decode(
    data: bytes | bytearray | memoryview, verify_checksum: bool = True, decode_tags: Iterable[int] | None = None
) -> Navdata:
    """Decode one navdata datagram; raises :class:`NavdataError` (and nothing else) on bad input.

    ``decode_tags`` limits field decoding to those tags (others are kept raw), for speed.
    """
    view = memoryview(bytes(data)) if not isinstance(data, (bytes, memoryview)) else memoryview(data)
    length = len(view)
    if length < HEADER.size + CHECKSUM.size:
        raise Truncated(f'datagram of {length} bytes is shorter than header + checksum (24)')
    if length > MAX_NAVDATA_SIZE:
        raise Truncated(f'datagram of {length} bytes exceeds the navdata maximum {MAX_NAVDATA_SIZE}')
    magic, state, sequence, vision = HEADER.unpack_from(view, 0)
    if magic not in (NAVDATA_MAGIC, NAVDATA_MAGIC_ALT):
        raise BadMagic(f'bad magic 0x{magic:08x}')
    verified_end = None
    if verify_checksum and view[length - 8 : length - 4] == b'\xff\xff\x08\x00':
        # The checksum option is last on every drone: reject corrupted packets before parsing.
        claimed = struct.unpack_from('<I', view, length - 4)[0]
        computed = checksum(view[: length - 8])
        if computed != claimed:
            raise ChecksumMismatch(f'checksum mismatch: computed {computed}, packet says {claimed}')
        verified_end = length - 8
    wanted = None if decode_tags is None else set(decode_tags)
    options: dict = {}
    unknown, mismatched = [], []
    offset = HEADER.size
    cks_value = None
    while offset + OPTION_HEADER.size <= length:
        tag, size = OPTION_HEADER.unpack_from(view, offset)
        if size < OPTION_HEADER.size:
            raise BadOption(f'option tag {tag} at offset {offset} has invalid size {size}')
        if offset + size > length:
            raise Truncated(f'option tag {tag} at offset {offset} (size {size}) runs past the datagram end')
        if tag == CHECKSUM_TAG:
            if size != CHECKSUM.size:
                raise BadOption(f'checksum option has size {size}, expected 8')
            cks_value = struct.unpack_from('<I', view, offset + 4)[0]
            if verify_checksum and offset != verified_end:
                computed = checksum(view[:offset])
                if computed != cks_value:
                    raise ChecksumMismatch(f'checksum mismatch: computed {computed}, packet says {cks_value}')
            break
        payload = bytes(view[offset + 4 : offset + size])
        layout = LAYOUTS.get(tag)
        if layout is None:
            name = f'unknown_{tag}'
            unknown.append(tag)
            opt = NavdataOption(tag, name, size, payload)
        else:
            name = 'gps' if tag == 27 and size != layout.size else layout.name
            opt = NavdataOption(tag, name, size, payload)
            if size != layout.size:
                mismatched.append(tag)
            if (wanted is None or tag in wanted) and name != 'gps' and size - 4 >= layout.struct.size:
                opt.fields = unpack_fields(layout, view, offset + 4)
        if name in options:  # a repeated tag: keep the first, record the rest under a suffix
            name = f'{name}_{offset}'
        options[name] = opt
        offset += size
    if cks_value is None:
        raise MissingChecksum('no checksum option (tag 0xFFFF) before the end of the datagram')
    return Navdata(
        state=state,
        sequence=sequence,
        vision_flag=vision,
        options=options,
        checksum=cks_value,
        magic=magic,
        unknown_tags=tuple(unknown),
        size_mismatches=tuple(mismatched),
    )


def with_checksum(data: bytes | bytearray) -> bytes:
    """Rewrite the trailing checksum option's value to match the bytes before it (fuzzing, tests)."""
    packet = bytearray(data)
    if len(packet) >= HEADER.size + CHECKSUM.size and packet[-8:-4] == b'\xff\xff\x08\x00':
        struct.pack_into('<I', packet, len(packet) - 4, checksum(packet[:-8]))
    return bytes(packet)


def try_decode(data: bytes, verify_checksum: bool = True) -> tuple[Navdata | None, str | None]:
    """Like :func:`decode` but never raises: returns ``(navdata, None)`` or ``(None, error_kind)``."""
    try:
        return decode(data, verify_checksum=verify_checksum), None
    except NavdataError as exc:
        return None, exc.kind


OptionSpec = tuple  # (tag, fields dict) or (tag, raw bytes)


def encode(
    state: int, sequence: int, options: Iterable[OptionSpec] = (), vision_flag: int = 0, magic: int = NAVDATA_MAGIC
) -> bytes:
    """Build a datagram: header, the given options in order, then the checksum option.

    An option is ``(tag, fields)`` for a known tag (missing fields are 0) or ``(tag, raw_bytes)``
    for any tag (payload sent verbatim; its size may differ from the SDK struct).
    """
    parts = [HEADER.pack(magic, state & 0xFFFFFFFF, sequence & 0xFFFFFFFF, vision_flag & 0xFFFFFFFF)]
    for tag, content in options:
        if tag == CHECKSUM_TAG:
            raise ValueError('the checksum option is appended by encode()')
        if isinstance(content, (bytes, bytearray, memoryview)):
            payload = bytes(content)
        elif isinstance(content, Mapping):
            layout = LAYOUTS.get(tag)
            if layout is None:
                raise ValueError(f'no layout for tag {tag}; pass raw bytes')
            payload = pack_fields(layout, content)
        else:
            raise TypeError(f'option content for tag {tag} must be a dict or bytes')
        size = len(payload) + OPTION_HEADER.size
        if size > 0xFFFF:
            raise ValueError(f'option tag {tag} too large ({size} bytes)')
        parts.append(OPTION_HEADER.pack(tag, size) + payload)
    body = b''.join(parts)
    packet = body + CHECKSUM.pack(CHECKSUM_TAG, CHECKSUM.size, checksum(body))
    if len(packet) > MAX_NAVDATA_SIZE:
        raise ValueError(f'navdata datagram of {len(packet)} bytes exceeds {MAX_NAVDATA_SIZE}')
    return packet


def reencode(navdata: Navdata) -> bytes:
    """Re-encode a decoded datagram from its raw option payloads (byte-exact round trip)."""
    return encode(
        navdata.state,
        navdata.sequence,
        [(o.tag, o.raw) for o in navdata.options.values()],
        vision_flag=navdata.vision_flag,
        magic=navdata.magic,
    )


class SequenceFilter:
    """Drop stale and out-of-order navdata: accept only sequences greater than the last (§3.2).

    The drone restarts its counter on a new session; :meth:`reset` (called by the link on
    re-trigger, as the SDK does after a timeout or a com-watchdog) accepts any next value.
    A jump back of more than ``restart_gap`` is also taken as a drone restart.
    """

    def __init__(self, restart_gap: int = 1000):
        self.last: int | None = None
        self.restart_gap = restart_gap
        self.dropped = 0

    def reset(self) -> None:
        self.last = None

    def accept(self, sequence: int) -> bool:
        if self.last is None or sequence > self.last or self.last - sequence > self.restart_gap:
            self.last = sequence
            return True
        self.dropped += 1
        return False


def state_names(state: int) -> list[str]:
    """Names of the set state bits (for logs and diagnostics)."""
    return [str(bit.name) for bit in DroneState if state & bit]

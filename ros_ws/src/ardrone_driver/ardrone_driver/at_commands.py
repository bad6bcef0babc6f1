"""AT command layer of the AR.Drone 2.0 (docs/protocols/ardrone2.md §2).

Commands are ASCII ``AT*NAME=seq,arg,...\\r``; floats travel as the decimal text of their IEEE-754
single-precision bit pattern read as a signed int32 (§2.1); one sequence counter numbers every
command and ``1`` resets the drone's filter (§2.2); several commands share a datagram of at most
1024 bytes (§2.1). :func:`parse_datagram` is the drone's side (used by the emulator).
"""

from __future__ import annotations

import enum
import math
import struct
from dataclasses import dataclass
from typing import Any, Iterable, Sequence

MAX_DATAGRAM = 1024
TERMINATOR = b'\r'

# AT*REF bit field (§2.4): base bits 18, 20, 22, 24, 28 are always set by the driver.
REF_BASE = 0x11540000
REF_SELECT = 1 << 8  # emergency toggle
REF_START = 1 << 9  # take off / keep flying (level); 0 = land

# AT*PCMD flag bits (§2.5).
PCMD_PROGRESSIVE = 1 << 0
PCMD_COMBINED_YAW = 1 << 1
PCMD_ABSOLUTE = 1 << 2


class CtrlMode(enum.IntEnum):
    """``AT*CTRL`` modes (ardrone_api.h ``ARDRONE_CONTROL_MODE``)."""

    NO_CONTROL = 0
    CFG_GET = 4  # dump configuration on TCP 5559
    ACK = 5  # clear the ACK bit (state bit 6)
    CUSTOM_CFG_GET = 6  # list custom configuration ids


class CalibrationDevice(enum.IntEnum):
    MAGNETOMETER = 0


COMMAND_NAMES = ('REF', 'PCMD', 'PCMD_MAG', 'FTRIM', 'CONFIG', 'CONFIG_IDS', 'COMWDG', 'CALIB', 'CTRL')


class ATError(ValueError):
    """An argument that cannot be encoded (NaN, out-of-range integer, string with a quote)."""


def float_to_int(value: float) -> int:
    """The int32 whose bits are the IEEE-754 single of ``value`` (§2.1, table §6.1).

    -0.0 is normalised to 0 (the drone treats both alike; 0 is what a fresh client sends).
    Non-finite values raise :class:`ATError`: a NaN would reach the motors otherwise.
    """
    value = float(value)
    if not math.isfinite(value):
        raise ATError(f'float argument must be finite, got {value!r}')
    if value == 0.0:
        return 0
    try:
        return struct.unpack('<i', struct.pack('<f', value))[0]
    except OverflowError as exc:
        raise ATError(f'float argument {value!r} does not fit a single-precision float') from exc


def int_to_float(value: int) -> float:
    """Inverse of :func:`float_to_int` (the drone's decoding of a float argument)."""
    return struct.unpack('<f', struct.pack('<i', value))[0]


class Float(float):
    """Marks an argument to be sent in the float-as-int32 encoding."""


class Text(str):
    """Marks an argument to be sent as a double-quoted string."""


@dataclass(frozen=True)
class ATCommand:
    """One AT command without its sequence number."""

    name: str
    args: tuple = ()

    def encode(self, seq: int) -> bytes:
        parts = [f'AT*{self.name}={int(seq)}']
        for arg in self.args:
            parts.append(_encode_arg(arg))
        return (','.join(parts)).encode('ascii') + TERMINATOR


def _encode_arg(arg) -> str:
    if isinstance(arg, Float):
        return str(float_to_int(arg))
    if isinstance(arg, Text):
        if '"' in arg or '\r' in arg or '\n' in arg or not arg.isascii():
            raise ATError(
                f'string argument {arg!r} contains a quote, line break or non-ASCII character '
                '(AT strings have no escaping)'
            )
        return f'"{arg}"'
    if isinstance(arg, bool) or not isinstance(arg, int):
        raise ATError(f'unsupported AT argument {arg!r}')
    if not -(2**31) <= arg < 2**32:
        raise ATError(f'integer argument {arg} does not fit 32 bits')
    if arg >= 2**31:  # a bit field with bit 31 set travels as the negative int32
        arg -= 2**32
    return str(arg)


def _unit(name: str, value: float) -> Float:
    value = float(value)
    if not math.isfinite(value):
        raise ATError(f'{name} must be finite, got {value!r}')
    if not -1.0 <= value <= 1.0:
        raise ATError(f'{name} must lie in [-1, 1], got {value!r}')
    return Float(value)


# --- command constructors (argument order of at_msgs.h, §2.3) ----------------------------------


def ref(takeoff: bool = False, emergency: bool = False) -> ATCommand:
    """``AT*REF``: bit 9 = fly (level), bit 8 = emergency toggle, base bits always set (§2.4)."""
    value = REF_BASE | (REF_START if takeoff else 0) | (REF_SELECT if emergency else 0)
    return ATCommand('REF', (value,))


def pcmd(
    roll: float = 0.0,
    pitch: float = 0.0,
    gaz: float = 0.0,
    yaw: float = 0.0,
    progressive: bool = True,
    combined_yaw: bool = False,
) -> ATCommand:
    """``AT*PCMD``: flag, roll, pitch, gaz, yaw; values are fractions of the configured maxima.

    ``progressive=False`` (flag bit 0 clear) asks for auto-hover and the drone ignores the values.
    """
    flag = (PCMD_PROGRESSIVE if progressive else 0) | (PCMD_COMBINED_YAW if combined_yaw else 0)
    return ATCommand('PCMD', (flag, _unit('roll', roll), _unit('pitch', pitch), _unit('gaz', gaz), _unit('yaw', yaw)))


def hover() -> ATCommand:
    """Auto-hover: ``AT*PCMD=seq,0,0,0,0,0``."""
    return pcmd(progressive=False)


def pcmd_mag(psi: float = 0.0, psi_accuracy: float = 0.0, absolute: bool = False, **piloting: Any) -> ATCommand:
    """``AT*PCMD_MAG``: a :func:`pcmd` (``piloting`` are its keyword arguments) followed by the
    controller's heading ``psi`` and its accuracy (both in [-1, 1]); ``absolute`` sets flag bit 2.

    Raises :class:`ATError` for a value outside [-1, 1] or non-finite, TypeError for an unknown
    keyword.
    """
    flag, *values = pcmd(**piloting).args
    heading = (_unit('psi', psi), _unit('psi_accuracy', psi_accuracy))
    return ATCommand('PCMD_MAG', (flag | (PCMD_ABSOLUTE if absolute else 0), *values, *heading))


def ftrim() -> ATCommand:
    return ATCommand('FTRIM')


def config_value_text(value: object) -> str:
    """CONFIG values: booleans TRUE/FALSE, numbers as ordinary decimal text (§2.3)."""
    if isinstance(value, bool):
        return 'TRUE' if value else 'FALSE'
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ATError(f'configuration value must be finite, got {value!r}')
        return repr(value)
    return str(value)


def config(key: str, value: object) -> ATCommand:
    """``AT*CONFIG=seq,"section:key","value"``."""
    if ':' not in key:
        raise ATError(f'configuration key must be "section:key", got {key!r}')
    return ATCommand('CONFIG', (Text(key), Text(config_value_text(value))))


def config_ids(session: str, profile: str, application: str) -> ATCommand:
    """``AT*CONFIG_IDS``: three 8-hex-digit identifiers preceding a multi-configuration CONFIG."""
    ids = []
    for name, value in (('session', session), ('profile', profile), ('application', application)):
        if len(value) != 8 or any(c not in '0123456789abcdefABCDEF' for c in value):
            raise ATError(f'{name} id must be 8 hex digits, got {value!r}')
        ids.append(Text(value))
    return ATCommand('CONFIG_IDS', tuple(ids))


def comwdg() -> ATCommand:
    return ATCommand('COMWDG')


def calib(device: int = CalibrationDevice.MAGNETOMETER) -> ATCommand:
    return ATCommand('CALIB', (int(device),))


def ctrl(mode: int) -> ATCommand:
    return ATCommand('CTRL', (int(mode), 0))


# --- animations, camera, recording: CONFIG keys (AR.Drone 2.0; ardrone_autonomy's services) ------

# ardrone_autonomy's LedAnim.type 0-13 → the SDK's LED animation ids (led_animation.h order, where
# ids 11-17 are the missile / per-arm patterns ardrone_autonomy does not offer).
LED_ANIMATION_IDS = (0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 18, 19, 20)
# The SDK's default duration [ms] of each flight animation (MAYDAY_TIMEOUT), used for duration 0.
FLIGHT_ANIMATION_DEFAULT_MS = (
    1000,
    1000,
    1000,
    1000,
    1000,
    1000,
    5000,
    5000,
    2000,
    5000,
    5000,
    5000,
    5000,
    5000,
    5000,
    5000,
    15,
    15,
    15,
    15,
)
VIDEO_CHANNELS = (0, 1)  # AR.Drone 2.0: 0 front (horizontal), 1 bottom (vertical) camera
H264_360P_CODEC = 0x81  # the live stream's codec
MP4_360P_H264_720P_CODEC = 0x82  # live 360p + 720p recorded on the USB key
USERBOX_CMD_STOP = 0
USERBOX_CMD_START = 1


def led_animation_config(kind: int, frequency: float, duration: int) -> tuple[str, str]:
    """``leds:leds_anim`` = ``"id,frequency as float bits,duration s"`` for ardrone_autonomy's
    LedAnim request (type 0-13, frequency [Hz], duration [s]); raises ATError for a type outside
    0-13 or a non-finite frequency."""
    if not 0 <= int(kind) < len(LED_ANIMATION_IDS):
        raise ATError(f'LED animation type must be 0..{len(LED_ANIMATION_IDS) - 1}, got {kind}')
    value = f'{LED_ANIMATION_IDS[int(kind)]},{float_to_int(abs(float(frequency)))},{abs(int(duration))}'
    return 'leds:leds_anim', value


def flight_animation_config(kind: int, duration_ms: int = 0) -> tuple[str, str]:
    """``control:flight_anim`` = ``"id,duration ms"``; duration 0 = the SDK's default for the
    animation. Raises ATError for a type outside 0-19."""
    if not 0 <= int(kind) < len(FLIGHT_ANIMATION_DEFAULT_MS):
        raise ATError(f'flight animation type must be 0..{len(FLIGHT_ANIMATION_DEFAULT_MS) - 1}, got {kind}')
    duration = int(duration_ms) if int(duration_ms) > 0 else FLIGHT_ANIMATION_DEFAULT_MS[int(kind)]
    return 'control:flight_anim', f'{int(kind)},{duration}'


def video_channel_config(channel: int) -> tuple[str, str]:
    """``video:video_channel`` (0 front, 1 bottom); raises ATError for another channel."""
    if int(channel) not in VIDEO_CHANNELS:
        raise ATError(f'camera channel must be 0 (front) or 1 (bottom) on the AR.Drone 2.0, got {channel}')
    return 'video:video_channel', str(int(channel))


def record_configs(enable: bool, date: str) -> list[tuple[str, str]]:
    """The two CONFIGs of ardrone_autonomy's setrecord: the codec (720p recording or the live-only
    stream), then ``userbox:userbox_cmd`` start with the date (``%Y%m%d_%H%M%S``) or stop."""
    if enable:
        return [
            ('video:video_codec', str(MP4_360P_H264_720P_CODEC)),
            ('userbox:userbox_cmd', f'{USERBOX_CMD_START},{date}'),
        ]
    return [('video:video_codec', str(H264_360P_CODEC)), ('userbox:userbox_cmd', str(USERBOX_CMD_STOP))]


# --- sequencing and batching -------------------------------------------------------------------


class ATEncoder:
    """Numbers commands with one counter (first number 1, §2.2) and packs them into datagrams."""

    def __init__(self, max_datagram: int = MAX_DATAGRAM):
        if max_datagram < 64:
            raise ValueError('max_datagram must be at least 64 bytes')
        self.max_datagram = max_datagram
        self._last = 0

    @property
    def last_sequence(self) -> int:
        return self._last

    def reset(self) -> None:
        """Restart numbering: the next command carries 1, which resets the drone's filter."""
        self._last = 0

    def next_sequence(self) -> int:
        self._last += 1
        if self._last >= 2**31:  # int32 wrap: restart at 1, which the drone accepts as a reset
            self._last = 1
        return self._last

    def encode(self, command: ATCommand) -> bytes:
        return command.encode(self.next_sequence())

    def datagrams(self, commands: Iterable[ATCommand]) -> list[bytes]:
        """Encode and batch: commands are never split and no datagram exceeds ``max_datagram``."""
        out: list[bytes] = []
        current = b''
        for command in commands:
            encoded = self.encode(command)
            if len(encoded) > self.max_datagram:
                raise ATError(f'command {command.name} is {len(encoded)} bytes, more than a datagram')
            if len(current) + len(encoded) > self.max_datagram:
                out.append(current)
                current = b''
            current += encoded
        if current:
            out.append(current)
        return out


# --- the drone's side: parsing -----------------------------------------------------------------


@dataclass(frozen=True)
class ParsedCommand:
    name: str
    seq: int
    args: tuple  # ints and strs (quoted strings without their quotes)

    def float_arg(self, index: int) -> float:
        return int_to_float(int(self.args[index]))


def _split_args(text: str) -> list:
    """Split ``a,"b,c",d`` honouring double quotes; quoted items come back as str, others as int."""
    items: list = []
    i, n = 0, len(text)
    while i <= n:
        if i < n and text[i] == '"':
            end = text.find('"', i + 1)
            if end < 0:
                raise ValueError('unterminated string')
            items.append(text[i + 1 : end])
            i = end + 1
            if i < n and text[i] != ',':
                raise ValueError('junk after string')
            i += 1
        else:
            end = text.find(',', i)
            if end < 0:
                end = n
            token = text[i:end]
            if not token or not (token.isdigit() or (token[0] == '-' and token[1:].isdigit())):
                raise ValueError(f'bad integer {token!r}')
            value = int(token)
            if not -(2**31) <= value < 2**31:
                raise ValueError('integer out of int32 range')
            items.append(value)
            i = end + 1
    return items


ARG_COUNTS = {
    'REF': 1,
    'PCMD': 5,
    'PCMD_MAG': 7,
    'FTRIM': 0,
    'CONFIG': 2,
    'CONFIG_IDS': 3,
    'COMWDG': 0,
    'CALIB': 1,
    'CTRL': 2,
    'LED': 3,
    'ANIM': 2,
}


def parse_datagram(data: bytes) -> tuple[list[ParsedCommand], int]:
    """Parse an AT datagram as the drone does: returns the well-formed commands and the number of
    malformed ones (dropped, like the ATcodec's purge up to the next ``\\r``). Never raises."""
    commands: list[ParsedCommand] = []
    malformed = 0
    if len(data) > MAX_DATAGRAM:
        return commands, 1  # the drone rejects an over-long command line entirely
    for chunk in data.split(TERMINATOR):
        if not chunk:
            continue
        try:
            text = chunk.decode('ascii')
            if not text.startswith('AT*') or '=' not in text:
                raise ValueError('not an AT command')
            name, _, rest = text[3:].partition('=')
            items = _split_args(rest)
            seq = items[0]
            if not isinstance(seq, int):
                raise ValueError('sequence number must be an integer')
            args = tuple(items[1:])
            expected = ARG_COUNTS.get(name)
            if expected is None or len(args) != expected:
                raise ValueError(f'unknown command or wrong argument count: {name}')
            if name in ('CONFIG', 'CONFIG_IDS'):
                if not all(isinstance(a, str) for a in args):
                    raise ValueError('string arguments expected')
            elif not all(isinstance(a, int) for a in args):
                raise ValueError('integer arguments expected')
            commands.append(ParsedCommand(name, seq, args))
        except (ValueError, UnicodeDecodeError, IndexError):
            malformed += 1
    return commands, malformed


def encode_commands(commands: Sequence[ATCommand], first_seq: int) -> bytes:
    """Concatenate commands numbered from ``first_seq`` (test helper, no size check)."""
    return b''.join(c.encode(first_seq + i) for i, c in enumerate(commands))

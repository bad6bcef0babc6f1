"""Raw PMS5005 readings ↔ SI units (spec §5, §6), both directions (the emulator needs the inverse).

Ranges follow REP 117: ``+inf`` = no return / beyond max range, ``-inf`` = closer than min range,
``nan`` = invalid reading. Uncertain constants of the spec are keyword parameters whose defaults
are the spec's recommendations:

* IR (Sharp GP2Y0A21YK) ``d_cm = numerator / (ad · vref / full_scale − offset)`` with
  numerator 21.6, vref 3.0, full_scale 4096 (Dr Robot's Java demo uses 4028), offset 0.17 (§6.2).
* Motor supply scale 24 V (Jaguar boards: 34.498), board and servo 9 V, reference and pot 6 V.
* Encoder direction bit: set = positive (Dr Robot's reading, §5.1).
"""

from __future__ import annotations

import math
from collections.abc import Iterable

ADC_MAX = 4095

# §6.2 Sharp curve
IR_NUMERATOR_CM = 21.6
IR_VREF = 3.0
IR_FULL_SCALE = 4096.0
IR_OFFSET_V = 0.17

# §5.2 / §6.1 sonar
SONAR_NO_ECHO = 255  # ≥ 255 cm or no echo
SONAR_TOO_CLOSE = 4  # "0–4 cm"

CURRENT_AD_PER_AMP = 728.0  # §5.1: I = ad / 728

BOARD_VOLTAGE_SCALE = 9.0
MOTOR_VOLTAGE_SCALE = 24.0
SERVO_VOLTAGE_SCALE = 9.0
REFERENCE_VOLTAGE_SCALE = 6.0
POT_VOLTAGE_SCALE = 6.0
CUSTOM_AD_VREF = 3.0


# ----------------------------------------------------------------------------- range sensors


def ir_ad_to_range(
    ad: float,
    min_range: float = 0.10,
    max_range: float = 0.80,
    *,
    numerator_cm: float = IR_NUMERATOR_CM,
    vref: float = IR_VREF,
    full_scale: float = IR_FULL_SCALE,
    offset_v: float = IR_OFFSET_V,
) -> float:
    """IR A/D → metres (§6.2), clamped to REP 117 values instead of Dr Robot's fake 0.09/0.81 m.

    A/D outside 1…4095 is invalid (nan). Below the curve's offset voltage or beyond
    ``max_range`` there is no return (+inf); nearer than ``min_range`` → -inf.
    """
    try:
        ad = float(ad)
    except (TypeError, ValueError):
        return math.nan
    if not 0 < ad <= ADC_MAX:  # also false for nan
        return math.nan
    volts = ad * vref / full_scale - offset_v
    if volts <= 0.0:
        return math.inf
    distance = numerator_cm / volts / 100.0
    if distance > max_range:
        return math.inf
    if distance < min_range:
        return -math.inf
    return distance


def ir_range_to_ad(
    distance: float,
    *,
    numerator_cm: float = IR_NUMERATOR_CM,
    vref: float = IR_VREF,
    full_scale: float = IR_FULL_SCALE,
    offset_v: float = IR_OFFSET_V,
    no_return_ad: int = 400,
    too_close_ad: int = 3500,
) -> int:
    """Inverse of :func:`ir_ad_to_range` (emulator side).

    +inf → the sensor's far-field floor ``no_return_ad`` (≈ 0.3 V); -inf → ``too_close_ad``
    (the Sharp output peaks near 3 V below 8 cm); nan → 0 (no valid sample).
    """
    if math.isnan(distance):
        return 0
    if distance == math.inf:
        return no_return_ad
    if distance <= 0.0 or distance == -math.inf:
        return too_close_ad
    volts = numerator_cm / (distance * 100.0) + offset_v
    return int(min(ADC_MAX, max(1, round(volts * full_scale / vref))))


def sonar_cm_to_range(cm: float, min_range: float = 0.04, max_range: float = 2.55) -> float:
    """Sonar byte → metres (§5.2, §6.1): 255 = no echo (+inf), ≤ 4 = too close (-inf)."""
    try:
        cm = float(cm)
    except (TypeError, ValueError):
        return math.nan
    if not 0 <= cm <= 255:
        return math.nan
    if cm >= SONAR_NO_ECHO:
        return math.inf
    if cm <= SONAR_TOO_CLOSE:
        return -math.inf
    distance = cm / 100.0
    if distance > max_range:
        return math.inf
    if distance < min_range:
        return -math.inf
    return distance


def sonar_range_to_cm(distance: float) -> int:
    """Inverse of :func:`sonar_cm_to_range`; nan (invalid) is reported as no echo."""
    if math.isnan(distance) or distance == math.inf:
        return SONAR_NO_ECHO
    if distance == -math.inf:
        return SONAR_TOO_CLOSE
    return int(min(SONAR_NO_ECHO, max(SONAR_TOO_CLOSE, round(distance * 100.0))))


# ----------------------------------------------------------------------------- electrical


def ad_to_voltage(ad: int, scale: float) -> float:
    """Battery and supply monitors: V = ad / 4095 · scale (§5.2)."""
    return ad / ADC_MAX * scale


def voltage_to_ad(volts: float, scale: float) -> int:
    return int(min(ADC_MAX, max(0, round(volts / scale * ADC_MAX))))


def current_ad_to_amps(ad: int) -> float:
    """Motor current: I = ad / 728 A (§5.1)."""
    return ad / CURRENT_AD_PER_AMP


def amps_to_current_ad(amps: float) -> int:
    return int(min(ADC_MAX, max(0, round(abs(amps) * CURRENT_AD_PER_AMP))))


def overheat_ad_to_celsius(ad: int) -> float:
    """Motor-driver over-heat sensor: T = 100 − (ad − 980) / 11.6 (§5.2)."""
    return 100.0 - (ad - 980) / 11.6


def celsius_to_overheat_ad(celsius: float) -> int:
    return int(min(ADC_MAX, max(0, round(980 + (100.0 - celsius) * 11.6))))


def ambient_ad_to_celsius(ad: int) -> float:
    """Ambient temperature (DAT5280): T = (ad − 1256) / 34.8 (§5.2)."""
    return (ad - 1256) / 34.8


def celsius_to_ambient_ad(celsius: float) -> int:
    return int(min(ADC_MAX, max(0, round(celsius * 34.8 + 1256))))


def tilt_ad_to_angle(ad: int, zero_g: float = 2048.0, span: float = 1250.0) -> float:
    """Tilt (DTA5102): asin((ad − zeroG) / |ad90 − zeroG|), argument clamped to [−1, 1] (§5.2)."""
    return math.asin(max(-1.0, min(1.0, (ad - zero_g) / span)))


def pot_ad_to_degrees(ad: int, dual: bool = False) -> float:
    """Potentiometer angle (§5.1): single (ad−2048)/4095·333+180, dual (ad−2214)/2214·180+180."""
    if dual:
        return (ad - 2214) / 2214 * 180 + 180
    return (ad - 2048) / 4095 * 333 + 180


# ----------------------------------------------------------------------------- encoders and wheels


def encoder_delta(new: int, old: int, wrap: int = 32768) -> int:
    """Shortest signed difference of two wrapped counts: ((new − old + wrap/2) mod wrap) − wrap/2."""
    half = wrap // 2
    return (new - old + half) % wrap - half


class EncoderUnwrapper:
    """Turns the 15-bit wrapping pulse counter (§6.4) into a continuous count.

    The first sample sets the origin (count 0). Correct as long as the wheel turns less than half
    the wrap range between two received samples (16384 pulses ≈ 21 revolutions at 756/rev), so
    lost packets do not cause jumps.
    """

    def __init__(self, wrap: int = 32768):
        if wrap < 2:
            raise ValueError(f'encoder wrap must be ≥ 2, got {wrap}')
        self.wrap = int(wrap)
        self._last: int | None = None
        self.count = 0

    @property
    def initialised(self) -> bool:
        return self._last is not None

    def update(self, raw: int) -> int:
        raw = int(raw) % self.wrap
        if self._last is not None:
            self.count += encoder_delta(raw, self._last, self.wrap)
        self._last = raw
        return self.count

    def reset(self):
        self._last = None
        self.count = 0


def signed_encoder_speed(speed: int, direction_bits: int, encoder: int, set_bit_is_positive: bool = True) -> int:
    """|pulses/s| plus the direction bit of encoder 0 or 1 (§5.1) → signed pulses/s."""
    bit = (direction_bits >> encoder) & 1
    positive = bool(bit) == set_bit_is_positive
    return speed if positive else -speed


def direction_bits(speeds: Iterable[float], set_bit_is_positive: bool = True) -> int:
    """Inverse of :func:`signed_encoder_speed` for both encoders (zero speed → 'positive')."""
    bits = 0
    for i, s in enumerate(speeds):
        if (s >= 0) == set_bit_is_positive:
            bits |= 1 << i
    return bits


def counts_to_radians(counts: float, counts_per_rev: int) -> float:
    return counts * 2.0 * math.pi / counts_per_rev


def radians_to_counts(angle: float, counts_per_rev: int) -> float:
    return angle * counts_per_rev / (2.0 * math.pi)

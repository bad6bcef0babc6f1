"""Structured navdata for fuzzing the driver pipeline (test suite and ``benchmarks/fuzz_navdata.py``).

Byte-level mutation rarely produces a packet that passes the checksum *and* carries a NaN in the
right field; these generators build valid packets whose float fields are drawn from NaN, ±Inf,
±FLT_MAX, huge, subnormal and ordinary values, whose integer fields take their extremes, and whose
sequence numbers and state bits jump. :func:`sample_problems` lists what a driver must never
produce from them.
"""

from __future__ import annotations

import math
import random

from . import navdata as nd
from .driver import Sample, TelemetryLimits
from .navdata_options import LAYOUTS

FLT_MAX = 3.4028234663852886e38
SPECIAL_FLOATS = (math.nan, math.inf, -math.inf, FLT_MAX, -FLT_MAX, 1e30, -1e30, 1e-40, 0.0, -0.0)
FUZZED_TAGS = (0, 2, 3, 1, 10, 13)  # demo, raw_measures, phys_measures, time, altitude, vision_raw


def _float(rng: random.Random, typical: float) -> float:
    roll = rng.random()
    if roll < 0.25:
        return rng.choice(SPECIAL_FLOATS)
    if roll < 0.35:
        return rng.uniform(-1e6, 1e6)
    return rng.gauss(0.0, typical)


INT_RANGES = {
    'b': (-(2**7), 2**7 - 1),
    'B': (0, 2**8 - 1),
    'h': (-(2**15), 2**15 - 1),
    'H': (0, 2**16 - 1),
    'i': (-(2**31), 2**31 - 1),
    'I': (0, 2**32 - 1),
    'q': (-(2**63), 2**63 - 1),
    'Q': (0, 2**64 - 1),
}


def _value(rng: random.Random, name: str, code: str):
    if code in ('f', 'd'):
        return _float(rng, 1000.0)
    low, high = INT_RANGES.get(code, (0, 255))
    if name == 'ctrl_state':
        return (rng.randrange(12) << 16) | rng.randrange(16)
    if rng.random() < 0.3:
        return rng.choice((low, high, 0, 1, min(high, 100), min(high, 101), max(low, -5)))
    return rng.randint(max(low, 0), min(high, 5000))


def _fields(rng: random.Random, tag: int) -> dict:
    fields = {}
    for name, code, count in LAYOUTS[tag].fields:
        values = tuple(_value(rng, name, code) for _ in range(count))
        fields[name] = values if count > 1 else values[0]
    return fields


def structured_packet(rng: random.Random, sequence: int) -> bytes:
    """A checksum-valid navdata datagram with hostile field values (module docstring)."""
    state = rng.getrandbits(32) if rng.random() < 0.2 else int(nd.DroneState.FLY | nd.DroneState.NAVDATA_DEMO)
    tags = [t for t in FUZZED_TAGS if rng.random() < 0.7] or [0]
    return nd.encode(state, sequence, [(tag, _fields(rng, tag)) for tag in tags])


def next_sequence(rng: random.Random, sequence: int) -> int:
    """Mostly +1, sometimes a jump forward, back, to the top of the range or to 0."""
    roll = rng.random()
    if roll < 0.8:
        return (sequence + 1) & 0xFFFFFFFF
    if roll < 0.9:
        return (sequence + rng.randrange(2, 10**6)) & 0xFFFFFFFF
    return rng.choice((0, 1, 2**32 - 1, max(0, sequence - rng.randrange(1, 5000))))


def sample_problems(sample: Sample, limits: TelemetryLimits) -> list[str]:
    """What is wrong with a sample the driver produced (empty = only finite, plausible values)."""
    problems = []
    tel = sample.telemetry

    def check(name, values, bound):
        for v in values:
            if not (isinstance(v, float) or isinstance(v, int)) or not math.isfinite(v) or abs(v) > bound:
                problems.append(f'{name}={v!r}')

    if tel.roll is not None:
        check('attitude', (tel.roll, tel.pitch, tel.yaw), limits.max_angle)
    if tel.body_velocity is not None:
        check('velocity', tel.body_velocity, limits.max_speed)
    for name in ('altitude', 'sonar_altitude'):
        value = getattr(tel, name)
        if value is not None:
            check(name, (value,), limits.max_altitude)
            if value < 0:
                problems.append(f'{name}={value!r} < 0')
    if tel.angular_velocity is not None:
        check('angular_velocity', tel.angular_velocity, limits.max_angular_rate)
    if tel.linear_acceleration is not None:
        check('linear_acceleration', tel.linear_acceleration, limits.max_acceleration)
    if tel.battery_percent is not None:
        check('battery_percent', (tel.battery_percent,), 100.0)
    if tel.battery_voltage is not None:
        check('battery_voltage', (tel.battery_voltage,), 30.0)
    if sample.orientation is not None:
        check('orientation', sample.orientation, 1.0 + 1e-9)
    if sample.odometry_xy is not None:
        check('odometry_xy', sample.odometry_xy, 1e9)
    return problems

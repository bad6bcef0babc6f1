"""Fixtures shared by ardrone_driver's tests: navdata packets and option fields as a drone sends
them, and the emulator's port options."""

from __future__ import annotations

import random
import struct
from typing import Callable

import pytest

from ardrone_driver import navdata as nd
from ardrone_driver.navdata_options import LAYOUTS

#: A flying drone in demo mode (drone state word).
FLYING_STATE = int(nd.DroneState.FLY | nd.DroneState.NAVDATA_DEMO)
#: The emulator's four port options, in the order of a (at, navdata, video, control) tuple.
EMULATOR_PORT_OPTIONS = ('--at-port', '--navdata-port', '--video-port', '--control-port')


def _demo_packet(sequence: int, state: int = FLYING_STATE, **fields) -> bytes:
    """One navdata datagram with a demo option: flying, 80 % battery, level at 1 m, at rest;
    ``fields`` override demo fields (navdata units: mdeg, mm, mm/s)."""
    values = dict(
        ctrl_state=int(nd.ControlState.FLYING) << 16,
        vbat_flying_percentage=80,
        theta=0.0,
        phi=0.0,
        psi=0.0,
        altitude=1000,
        vx=0.0,
        vy=0.0,
        vz=0.0,
    )
    values.update(fields)
    return nd.encode(state, sequence, [(0, values)])


def _random_option_fields(tag: int, rng: random.Random, float_bound: float) -> dict:
    """Random values for every field of option ``tag``'s layout: floats uniform in ±``float_bound``
    (rounded to float32), integers uniform over their C type's whole range."""
    fields = {}
    for name, code, count in LAYOUTS[tag].fields:

        def one(code: str = code):
            if code == 'f':
                return struct.unpack('<f', struct.pack('<f', rng.uniform(-float_bound, float_bound)))[0]
            bits = struct.calcsize(code) * 8
            return rng.randrange(0, 2**bits) if code.isupper() else rng.randrange(-(2 ** (bits - 1)), 2 ** (bits - 1))

        fields[name] = tuple(one() for _ in range(count)) if count > 1 else one()
    return fields


def _emulator_port_args(ports) -> list[str]:
    """``--at-port A --navdata-port N --video-port V --control-port C`` for ``ports`` (0: any free port)."""
    return [arg for option, port in zip(EMULATOR_PORT_OPTIONS, ports, strict=True) for arg in (option, str(port))]


@pytest.fixture
def demo_packet() -> Callable[..., bytes]:
    """``demo_packet(sequence, state=FLYING_STATE, **fields)``: a demo navdata datagram."""
    return _demo_packet


@pytest.fixture
def random_option_fields() -> Callable[[int, random.Random, float], dict]:
    """``random_option_fields(tag, rng, float_bound)``: random values for one option's fields."""
    return _random_option_fields


@pytest.fixture
def emulator_port_args() -> Callable[..., list[str]]:
    """``emulator_port_args((at, navdata, video, control))``: the emulator's port options."""
    return _emulator_port_args

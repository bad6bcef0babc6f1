"""cmd_vel → PCMD mapping (ardrone_autonomy semantics) and navdata → ROS units/frames (REP 103)."""

import math
from pathlib import Path
from types import SimpleNamespace as V

import pytest

from ardrone_driver import navdata as nd
from ardrone_driver.conversions import (
    FLIGHT_STATES,
    FlightState,
    flight_state,
    navdata_message_fields,
    navdata_time,
    pcmd_to_physical,
    quaternion_from_euler,
    telemetry,
    twist_to_pcmd,
)
from robot_common.ardrone_interface import DroneLimits

LIMITS = DroneLimits(euler_angle_max=0.21, control_vz_max=0.7, control_yaw=1.75)

VECTORS = Path(__file__).parent / 'vectors'


def vec(x=0.0, y=0.0, z=0.0):
    return V(x=x, y=y, z=z)


def test_all_zero_is_hover_and_angular_xy_prevents_it():
    assert twist_to_pcmd(vec(), vec(), 'normalized', LIMITS).hover
    cmd = twist_to_pcmd(vec(), vec(x=1.0), 'normalized', LIMITS)
    assert not cmd.hover and (cmd.roll, cmd.pitch, cmd.gaz, cmd.yaw) == (0.0, 0.0, 0.0, 0.0)
    assert not cmd.clipped  # angular.x only disables hover: never clipped, never sent


def test_normalized_is_ardrone_autonomy_fractions_with_clipping_reported():
    cmd = twist_to_pcmd(vec(x=0.5, y=0.25, z=0.5), vec(z=0.5), 'normalized', LIMITS)
    # forward → pitch negative (nose down); left → roll negative; up → gaz positive; CCW → yaw negative
    assert (cmd.roll, cmd.pitch, cmd.gaz, cmd.yaw, cmd.clipped) == (-0.25, -0.5, 0.5, -0.5, ())
    cmd = twist_to_pcmd(vec(x=3.0, y=-2.0, z=-5.0), vec(z=-10.0), 'normalized', LIMITS)
    assert (cmd.roll, cmd.pitch, cmd.gaz, cmd.yaw) == (1.0, -1.0, -1.0, 1.0)
    assert cmd.clipped == ('linear.x', 'linear.y', 'linear.z', 'angular.z')
    with pytest.raises(ValueError):
        twist_to_pcmd(vec(x=math.nan), vec(), 'normalized', LIMITS)


def test_si_units_divide_by_the_limits_and_clip_beyond_them():
    cmd = twist_to_pcmd(vec(x=0.105, y=0.0525, z=0.35), vec(z=0.875), 'si', LIMITS)
    assert (cmd.roll, cmd.pitch, cmd.gaz, cmd.yaw) == (
        pytest.approx(-0.25),
        pytest.approx(-0.5),
        pytest.approx(0.5),
        pytest.approx(-0.5),
    )
    assert cmd.clipped == ()
    cmd = twist_to_pcmd(vec(z=1.0), vec(), 'si', LIMITS)  # 1 m/s > control_vz_max 0.7 m/s
    assert cmd.gaz == 1.0 and cmd.clipped == ('linear.z',)
    # the same motion in both modes: 0.35 m/s = half of 0.7 m/s
    assert twist_to_pcmd(vec(z=0.35), vec(), 'si', LIMITS).gaz == pytest.approx(
        twist_to_pcmd(vec(z=0.5), vec(), 'normalized', LIMITS).gaz
    )
    with pytest.raises(ValueError):
        twist_to_pcmd(vec(z=0.1), vec(), 'mm_per_s', LIMITS)
    # the drone's reading undoes the mapping
    forward, left, climb, yaw_rate = pcmd_to_physical(-0.25, -0.5, 0.5, -0.5, 0.21, 700, 1.75)
    assert (forward, left, climb, yaw_rate) == (pytest.approx(0.105), pytest.approx(0.0525), 0.35, 0.875)


def test_telemetry_of_the_demo_vector():
    tel = telemetry(nd.decode((VECTORS / 'navdata_demo_example.bin').read_bytes()))
    assert tel.flight_state == FlightState.HOVERING
    assert tel.roll == pytest.approx(math.radians(-2.0))
    assert tel.pitch == pytest.approx(math.radians(-1.0))  # theta +1° = nose up = ROS pitch -1°
    assert tel.yaw == pytest.approx(math.radians(-90.0))  # psi +90° clockwise = ROS yaw -90°
    assert tel.altitude == 1.2 and tel.sonar_altitude == 1.2
    assert tel.body_velocity == (0.01, 0.02, 0.0)  # vy -20 mm/s (right negative) → +0.02 left
    assert tel.battery_percent == 87.0 and tel.angular_velocity is None


def test_telemetry_of_the_real_full_capture():
    tel = telemetry(nd.decode((VECTORS / 'node_ar_drone_full_capture.bin').read_bytes()))
    assert tel.flight_state == FlightState.LANDED
    assert tel.linear_acceleration[2] == pytest.approx(942.5283203125 * 9.80665 / 1000)  # +g up at rest
    assert tel.battery_voltage == pytest.approx(11.686) and tel.sonar_altitude == 0.243
    assert tel.time == pytest.approx(362.979125) and tel.motors == (0, 0, 0, 0)


def test_flight_states():
    def packet(state, major):
        fields = {'ctrl_state': major << 16}
        return nd.decode(nd.encode(state, 1, [(0, fields)]))

    assert flight_state(packet(0, 6)) == FlightState.TAKING_OFF
    assert flight_state(packet(0, 8)) == FlightState.LANDING
    assert flight_state(packet(0, 7)) == FlightState.GOTO_FIX_POINT
    assert flight_state(packet(0, 9)) == FlightState.LOOPING
    assert flight_state(packet(nd.DroneState.EMERGENCY, 4)) == FlightState.EMERGENCY
    assert flight_state(packet(0, 99)) == FlightState.UNKNOWN
    assert flight_state(nd.decode(nd.encode(nd.DroneState.NAVDATA_BOOTSTRAP, 1))) == FlightState.UNKNOWN
    assert flight_state(None) == FlightState.UNKNOWN
    # one mapping: every control state is the flight state with the same number (= Navdata.state)
    assert all(int(fs) == int(cs) for cs, fs in FLIGHT_STATES.items()) and len(FLIGHT_STATES) == 10


def test_navdata_message_fields_in_ardrone_autonomy_units():
    fields = navdata_message_fields(nd.decode((VECTORS / 'navdata_demo_example.bin').read_bytes()))
    assert fields['state'] == 4 and fields['battery_percent'] == 87.0
    assert (fields['rot_x'], fields['rot_y'], fields['rot_z']) == (-2.0, -1.0, -90.0)  # degrees, REP 103 signs
    assert fields['altd'] == 1200  # mm
    assert (fields['vx'], fields['vy'], fields['vz']) == (10.0, 20.0, 0.0)  # mm/s, vy/vz negated
    full = navdata_message_fields(nd.decode((VECTORS / 'node_ar_drone_full_capture.bin').read_bytes()))
    assert full['state'] == 2 and full['az'] == pytest.approx(942.5283203125 / 1000)  # g, +1 g up at rest
    assert full['tm'] == 362979125.0 and (full['motor1'], full['motor4']) == (0, 0)  # us since boot
    assert isinstance(full['mag_x'], int) and isinstance(full['pressure'], int)


def test_quaternion_and_time_word():
    x, y, z, w = quaternion_from_euler(0.0, 0.0, math.pi / 2)
    assert (x, y, z, w) == (0.0, 0.0, pytest.approx(math.sqrt(0.5)), pytest.approx(math.sqrt(0.5)))
    x, y, z, w = quaternion_from_euler(0.3, -0.2, 1.0)
    assert x * x + y * y + z * z + w * w == pytest.approx(1.0)
    word = navdata_time(362.979125)
    assert word >> 21 == 362 and word & 0x1FFFFF == 979125

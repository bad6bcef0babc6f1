"""robot_common.ardrone_interface: the AR.Drone pair's table, FlightState = message constants,
the cmd_vel semantics of both modes, and ardrone_autonomy's parameter units."""

import math
from types import SimpleNamespace as V

import pytest

from robot_common import ardrone_interface as iface
from robot_common.ardrone_interface import DroneLimits, FlightState, command_from_twist, limit_in_si


def vec(x=0.0, y=0.0, z=0.0):
    return V(x=x, y=y, z=z)


def test_flight_state_enum_is_the_message_constants():
    from adaptive_nav_interfaces.msg import FlightState as Msg

    constants = {
        name: getattr(Msg, name) for name in dir(Msg) if name.isupper() and isinstance(getattr(Msg, name), int)
    }
    assert constants == {s.name: int(s) for s in FlightState}
    assert FlightState.TAKING_OFF.label == 'taking_off'
    assert FlightState.EMERGENCY.navdata_code() == 2 and FlightState.LOOPING.navdata_code() == 9
    assert {s for s in FlightState if s.airborne} == set(iface.AIRBORNE)


def test_normalized_mode_is_ardrone_autonomy():
    limits = DroneLimits(0.21, 0.7, 1.75)
    assert command_from_twist(vec(), vec(), 'normalized', limits).hover
    assert not command_from_twist(vec(), vec(y=0.5), 'normalized', limits).hover  # angular.y: no auto-hover
    cmd = command_from_twist(vec(0.5, -0.25, 0.5), vec(z=-1.0), 'normalized', limits)
    assert (cmd.forward, cmd.left, cmd.up, cmd.yaw, cmd.clipped) == (0.5, -0.25, 0.5, -1.0, ())
    assert cmd.physical(limits) == (pytest.approx(0.105), pytest.approx(-0.0525), 0.35, -1.75)
    clipped = command_from_twist(vec(z=1.5), vec(z=-2.0), 'normalized', limits)
    assert (clipped.up, clipped.yaw, clipped.clipped) == (1.0, -1.0, ('linear.z', 'angular.z'))


def test_si_mode_gives_the_same_motion_for_the_equivalent_command():
    limits = DroneLimits(0.21, 0.7, 1.75)
    si = command_from_twist(vec(0.105, 0.0, 0.35), vec(z=0.875), 'si', limits)
    normalized = command_from_twist(vec(0.5, 0.0, 0.5), vec(z=0.5), 'normalized', limits)
    assert si.physical(limits) == pytest.approx(normalized.physical(limits))
    beyond = command_from_twist(vec(z=1.0), vec(), 'si', limits)  # 1 m/s > 0.7 m/s
    assert beyond.up == 1.0 and beyond.clipped == ('linear.z',)
    with pytest.raises(ValueError, match='non-finite'):
        command_from_twist(vec(z=math.inf), vec(), 'si', limits)
    with pytest.raises(ValueError, match='cmd_vel_units'):
        command_from_twist(vec(z=0.1), vec(), 'SI', limits)


def test_ardrone_autonomy_limit_values_are_accepted_in_its_units():
    assert limit_in_si('control_vz_max', 0.7) == (0.7, '')
    value, note = limit_in_si('control_vz_max', 700)  # ardrone.launch: 700 mm/s
    assert value == 0.7 and 'mm/s' in note
    assert limit_in_si('altitude_max', 3000)[0] == 3.0  # mm
    assert limit_in_si('altitude_min', 50)[0] == 0.05
    with pytest.raises(ValueError) as err:
        limit_in_si('control_vz_max', 50.0)
    assert 'm/s in [0.2, 2]' in str(err.value) and 'mm/s in [200, 2000]' in str(err.value)
    assert iface.navdata_demo_flag(1) is True and iface.navdata_demo_flag(0) is False
    assert iface.navdata_demo_flag(True) is True
    with pytest.raises(ValueError, match='15 Hz'):
        iface.navdata_demo_flag(2)
    with pytest.raises(ValueError, match='below altitude_max'):
        iface.altitude_limits({'altitude_min': 3.0, 'altitude_max': 2000})


def test_the_table():
    names = [t.name for t in iface.TOPICS]
    assert len(names) == len(set(names))
    assert {t.name for t in iface.TOPICS if t.direction == 'sub'} == {'cmd_vel', 'takeoff', 'land', 'reset'}
    assert iface.topic('state').qos == 'state' and iface.topic('cmd_vel').qos == 'command'
    assert iface.FRAMES['sonar_height'] == 'sonar_link' and set(iface.FRAMES) <= set(names)
    assert {s.name for s in iface.SERVICES} >= {
        'flattrim',
        'setledanimation',
        'setflightanimation',
        'togglecam',
        'setcamchannel',
        'setrecord',
    }
    assert iface.shared_default('control_vz_max') == 0.7 and iface.shared_default('cmd_vel_units') == 'normalized'
    assert {p.name for p in iface.SHARED_PARAMETERS} >= {
        'cmd_vel_units',
        'euler_angle_max',
        'control_vz_max',
        'control_yaw',
        'altitude_max',
        'navdata_demo',
        'publish_tf',
    }


def test_navdata_fields_from_si():
    fields = iface.navdata_fields(
        87.4,
        FlightState.HOVERING,
        (math.radians(2.0), math.radians(-1.0), math.radians(90)),
        1.2,
        (0.01, 0.02, 0.0),
        -0.05,
        (0.0, 0.0, 9.80665),
        (0.0, 550.0, 1100.0, 2000.0),
        362.979125,
    )
    assert fields['state'] == 4 and fields['battery_percent'] == 87.4
    assert (fields['rot_x'], fields['rot_y'], fields['rot_z']) == (
        pytest.approx(2.0),
        pytest.approx(-1.0),
        pytest.approx(90.0),
    )
    assert fields['altd'] == 1200 and (fields['vx'], fields['vy'], fields['vz']) == (10.0, 20.0, -50.0)
    assert fields['az'] == 1.0 and (fields['motor1'], fields['motor2'], fields['motor3'], fields['motor4']) == (
        0,
        128,
        255,
        255,
    )
    assert fields['tm'] == 362979125.0

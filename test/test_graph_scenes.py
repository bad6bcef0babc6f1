"""Graph-level tests: every scene of `make demo` runs under the harness, records its bag, and the
bag (read back with the independent rosbags library) shows what the scene is meant to show."""

import math

import pytest

import demo
import ros_harness

# Real-time multi-process runs on a 2-core machine: one retry, like launch_testing's retry_on_failure.
pytestmark = [pytest.mark.ros, pytest.mark.slow, pytest.mark.flaky(reruns=1)]


def run(scene_cls, tmp_path, ros_env, ros_domain, monkeypatch):
    for key, value in ros_harness.discovery_env(ros_domain).items():  # the scene's probe is in this process
        monkeypatch.setenv(key, value)
    scene = scene_cls(tmp_path)
    assert demo.run_scene(scene, ros_env, ros_domain), f'scene {scene.name} failed (output above)'
    assert (scene.bag / 'metadata.yaml').is_file()
    return scene


def assert_frames_recorded(bag, robots):
    """/tf (odom -> base_link), /tf_static and <ns>/robot_description of every robot are in the bag
    and read back with rosbags; ``robots`` = {namespace: (frame prefix, static child frames)}."""
    topics = ['/tf', '/tf_static', *(f'{ns}/robot_description' for ns in robots)]
    data = demo.read_bag(bag, topics)
    dynamic = {(t.header.frame_id, t.child_frame_id) for _, m in data['/tf'] for t in m.transforms}
    static = {(t.header.frame_id, t.child_frame_id) for _, m in data['/tf_static'] for t in m.transforms}
    for ns, (prefix, children) in robots.items():
        assert (f'{prefix}odom', f'{prefix}base_link') in dynamic, (ns, dynamic)
        assert {(f'{prefix}base_link', prefix + c) for c in children} <= static, (ns, static)
        assert data[f'{ns}/robot_description'] and '<robot' in data[f'{ns}/robot_description'][-1][1].data


DRONE_FRAMES = ('sonar_link', 'front_camera_optical_frame', 'bottom_camera_optical_frame')
X80SV_FRAMES = tuple(f'ir_{i}_link' for i in range(7)) + tuple(f'sonar_{i}_link' for i in range(3))


def test_message_types_scene(tmp_path, ros_env, ros_domain, monkeypatch):
    scene = run(demo.PublisherScene, tmp_path, ros_env, ros_domain, monkeypatch)
    data = demo.read_bag(scene.bag, ['/odom', '/range', '/cmd_vel', '/imu', '/chatter', '/altitude', '/diagnostics'])
    assert {topic: len(msgs) for topic, msgs in data.items()} == {topic: 60 for topic in data}


def test_flight_scene(tmp_path, ros_env, ros_domain, monkeypatch):
    scene = run(demo.FlightScene, tmp_path, ros_env, ros_domain, monkeypatch)
    data = demo.read_bag(scene.bag, ['/ardrone/sonar_height', '/ardrone/state'])
    heights = [m.range for _, m in data['/ardrone/sonar_height']]
    sequence = [m.label for _, m in data['/ardrone/state']]
    states = set(sequence)
    # take-off to about 1 m, then 2 s at 0.5 m/s: close to 2 m before landing.
    assert 1.7 < max(heights) < 2.2
    assert heights[-1] < 0.05
    assert sequence[-1] == 'landed'
    assert {'taking_off', 'hovering', 'landing'} <= states
    assert_frames_recorded(scene.bag, {'/ardrone': ('', DRONE_FRAMES)})
    lines = scene.after()
    assert (tmp_path / 'flight.png').stat().st_size > 10_000 and 'max altitude' in lines[0]


def test_drive_scene(tmp_path, ros_env, ros_domain, monkeypatch):
    scene = run(demo.DriveScene, tmp_path, ros_env, ros_domain, monkeypatch)
    odom = demo.read_bag(scene.bag, ['/x80sv/odom'])['/x80sv/odom']
    first, last = odom[0][1].pose.pose.position, odom[-1][1].pose.pose.position
    assert math.isclose(first.x, 0.0, abs_tol=1e-3) and math.isclose(first.y, 0.0, abs_tol=1e-3)
    # 0.6 m straight, a 1.5 rad turn in place, then an arc: the robot ends up left of its start.
    assert 0.3 < math.hypot(last.x, last.y) < 1.5 and last.y > 0.3
    assert_frames_recorded(scene.bag, {'/x80sv': ('', X80SV_FRAMES)})


def test_navigation_scene(tmp_path, ros_env, ros_domain, monkeypatch):
    scene = run(demo.NavigationScene, tmp_path, ros_env, ros_domain, monkeypatch)
    data = demo.read_bag(scene.bag, ['/x80sv/odom', '/x80sv/nav_fsm/mode', '/x80sv/collision'])
    modes = [m.label for _, m in data['/x80sv/nav_fsm/mode']]
    assert modes[-1] == 'at_goal' and 'go_to_goal' in modes
    assert any(m.startswith('follow_wall') or m == 'avoid_obstacle' for m in modes)
    assert not any(m.data for _, m in data['/x80sv/collision'])
    final = data['/x80sv/odom'][-1][1].pose.pose.position
    assert math.hypot(final.x - scene.goal[0], final.y - scene.goal[1]) < 0.1
    assert_frames_recorded(scene.bag, {'/x80sv': ('', X80SV_FRAMES)})


def test_x80sv_emulated_scene(tmp_path, ros_env, ros_domain, monkeypatch):
    """nav_fsm → x80sv_driver_node → PMS5005 over UDP → x80sv_emulator, with 5 % datagram loss."""
    scene = run(demo.X80svEmulatedScene, tmp_path, ros_env, ros_domain, monkeypatch)
    data = demo.read_bag(scene.bag, ['/x80sv/odom', '/x80sv/nav_fsm/mode', '/x80sv/sonar_1', '/diagnostics'])
    modes = [m.label for _, m in data['/x80sv/nav_fsm/mode']]
    assert modes[-1] == 'at_goal' and 'go_to_goal' in modes
    final = data['/x80sv/odom'][-1][1].pose.pose.position
    assert math.hypot(final.x - scene.goal[0], final.y - scene.goal[1]) < 0.1
    # Odometry from encoders never jumps, whatever datagrams were lost: between two messages the
    # robot moves at most what 1 m/s allows in the time between their stamps, plus 2 cm (a loaded
    # machine may publish late, which spaces the messages but makes no jump).
    odom = [m for _, m in data['/x80sv/odom']]
    for a, b in zip(odom, odom[1:]):
        dt = (b.header.stamp.sec - a.header.stamp.sec) + (b.header.stamp.nanosec - a.header.stamp.nanosec) * 1e-9
        step = math.dist(
            (a.pose.pose.position.x, a.pose.pose.position.y), (b.pose.pose.position.x, b.pose.pose.position.y)
        )
        assert step < 0.02 + 1.0 * max(dt, 0.0), (step, dt)
    assert data['/x80sv/sonar_1'] and data['/diagnostics']
    assert_frames_recorded(scene.bag, {'/x80sv': ('', X80SV_FRAMES)})


def dwell_errors(state_msgs, mission_msgs, settle=3.0):
    """|setpoint − altitude| from the controller state, ``settle`` s after each setpoint change,
    until the mission hands over to the landing."""
    end = min((t for t, m in mission_msgs if m.data.split()[0] in ('done', 'failed', 'landing')), default=math.inf)
    errors, start, current = [], None, None
    for t, m in state_msgs:
        if t >= end:
            break
        setpoint, altitude = m.setpoint, m.altitude
        if math.isnan(setpoint):
            continue
        if setpoint != current:
            current, start = setpoint, t
        elif t - start > settle:
            errors.append(abs(setpoint - altitude))
    return errors


def test_altitude_mission_scene(tmp_path, ros_env, ros_domain, monkeypatch):
    """PV, PV-MRAC, PIV and L1 fly the dissertation's mission with the 0.37 s delay and a 100 g payload step."""
    scene = run(demo.AltitudeMissionScene, tmp_path, ros_env, ros_domain, monkeypatch)
    assert all(outcome.startswith('done') for outcome in scene.outcomes.values()), scene.outcomes
    for name in scene.controllers:
        data = demo.read_bag(
            scene.bag,
            [
                f'/{name}/altitude_controller/state',
                f'/{name}/cmd_vel',
                f'/{name}/sonar_height',
                f'/{name}/altitude_controller/mission',
            ],
        )
        setpoints = {
            round(m.setpoint, 3) for _, m in data[f'/{name}/altitude_controller/state'] if not math.isnan(m.setpoint)
        }
        assert {1.0, 2.0, 1.5} <= setpoints
        # The 100 g step leaves PV with a steady offset of about 0.15 m (0.149 m per 100 g in this
        # model), which the conclusion's slow adaptation (gamma = 0.01) does not remove in one dwell.
        assert (
            max(dwell_errors(data[f'/{name}/altitude_controller/state'], data[f'/{name}/altitude_controller/mission']))
            < 0.25
        )
        commands = [m for _, m in data[f'/{name}/cmd_vel']]
        controlled = [m for m in commands if m.angular.x != 0.0]
        assert controlled and all(abs(m.linear.z) <= 1.0 + 1e-9 for m in controlled)
        assert data[f'/{name}/sonar_height'][-1][1].range < 0.05  # landed at the end
    # after the 100 g step: PV keeps its offset at waypoints 3 and 4; PIV and L1 have nearly removed
    # it by the end of waypoint 3's 5 s dwell (the step comes during the saturated descent) and
    # hold waypoint 4
    errors = scene.payload_errors()
    print(errors)
    for name in ('piv', 'l1'):
        (_, e3), (_, e4) = errors[name]
        assert abs(e3) < 0.06 and abs(e4) < 0.01, (name, errors[name])
    assert all(e > 0.1 for _, e in errors['pv']), errors['pv']
    # four drones in one graph, one frame tree each (frame_prefix '<controller>/')
    assert_frames_recorded(scene.bag, {f'/{name}': (f'{name}/', DRONE_FRAMES) for name in scene.controllers})


def test_ardrone_emulated_scene(tmp_path, ros_env, ros_domain, monkeypatch):
    """altitude_controller → ardrone_driver_node → AT/navdata over UDP → ardrone_emulator (0.37 s)."""
    scene = run(demo.ArdroneEmulatedScene, tmp_path, ros_env, ros_domain, monkeypatch)
    assert scene.outcome.startswith('done'), scene.outcome
    data = demo.read_bag(
        scene.bag,
        [
            '/ardrone/altitude_controller/state',
            '/ardrone/sonar_height',
            '/ardrone/state',
            '/ardrone/altitude_controller/mission',
        ],
    )
    state = data['/ardrone/altitude_controller/state']
    assert max(dwell_errors(state, data['/ardrone/altitude_controller/mission'])) < 0.15
    sequence = [m.label for _, m in data['/ardrone/state']]
    assert sequence[-1] == 'landed' and 'hovering' in sequence
    setpoints = {round(m.setpoint, 3) for _, m in state if not math.isnan(m.setpoint)}
    assert setpoints == {1.0, 2.0, 1.5}  # the dissertation's mission
    assert_frames_recorded(scene.bag, {'/ardrone': ('', DRONE_FRAMES)})

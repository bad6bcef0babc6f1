"""quad_sim_node over ROS: interface (topics, types, units, frames), take-off/land, actuator delay
measured through the graph, and sim-time mode with a second node on use_sim_time."""

import time
from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import BatteryState, Imu, Range
from std_msgs.msg import Empty, Float64
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from adaptive_nav_interfaces.msg import FlightState

from ros_harness import Probe

pytestmark = [pytest.mark.ros]


def _twist(x=0.0, y=0.0, z=0.0, yaw=0.0):
    t = Twist()
    t.linear.x, t.linear.y, t.linear.z, t.angular.z = x, y, z, yaw
    return t


def _takeoff_and_hover(probe, states, timeout=15.0, sim_timeout=None):
    """Take off and wait for hovering: within ``timeout`` s of wall time, or ``sim_timeout`` s of
    simulated time (``/clock``) when given."""
    takeoff = probe.publisher(Empty, 'takeoff')
    probe.wait_for_subscribers(takeoff)
    takeoff.publish(Empty())
    states.wait(1, timeout, lambda m: m.label == 'hovering', sim_timeout=sim_timeout)


@pytest.mark.slow
def test_interface_takeoff_hover_land(launcher, probe):
    proc = launcher.run('quad_sim', 'quad_sim_node', params={'rate': 20.0})
    proc.wait_for_output('ready', timeout=20)
    states = probe.subscribe(FlightState, 'state')
    sonar = probe.subscribe(Range, 'sonar_height')
    odom = probe.subscribe(Odometry, 'odom')
    imu = probe.wait_for_topic(Imu, 'imu', count=2)[-1]
    battery = probe.wait_for_topic(BatteryState, 'battery')[-1]
    first = sonar.wait(2)[-1]
    assert first.radiation_type == Range.ULTRASOUND and first.header.frame_id == 'sonar_link'
    assert first.range == 0.0 and first.max_range > 3.0
    o = odom.wait(1)[-1]
    assert (o.header.frame_id, o.child_frame_id) == ('odom', 'base_link')
    assert imu.header.frame_id == 'base_link'
    assert imu.linear_acceleration.z == pytest.approx(9.81, abs=0.01)  # specific force at rest
    assert imu.orientation.w == pytest.approx(1.0)
    assert 0.99 < battery.percentage <= 1.0 and battery.present

    _takeoff_and_hover(probe, states)
    seen = [m.label for m in states.snapshot()]
    assert 'taking_off' in seen
    probe.wait_until(lambda: abs(sonar.snapshot()[-1].range - 1.0) < 0.05, 5.0, 'hover at 1 m')
    last = odom.snapshot()[-1]
    # 'hovering' is declared within 5 cm of 1 m; the last odom sample may lag the declaration
    assert last.pose.pose.position.z == pytest.approx(1.0, abs=0.08)

    cmd = probe.publisher(Twist, 'cmd_vel')
    probe.wait_for_subscribers(cmd)
    for _ in range(10):  # climb at 0.5 · control_vz_max = 0.35 m/s for ~1 s
        cmd.publish(_twist(z=0.5))
        time.sleep(0.1)
    states.wait(1, 5.0, lambda m: m.label == 'flying')
    assert odom.snapshot()[-1].pose.pose.position.z > 1.2
    cmd.publish(_twist())  # all-zero → hover
    states.wait(2, 5.0, lambda m: m.label == 'hovering')

    payload = probe.publisher(Float64, 'payload')
    probe.wait_for_subscribers(payload)
    payload.publish(Float64(data=0.05))
    proc.wait_for_output('payload now 0.050 kg', timeout=5)

    land = probe.publisher(Empty, 'land')
    probe.wait_for_subscribers(land)
    land.publish(Empty())
    states.wait(1, 10.0, lambda m: m.label == 'landed')
    probe.wait_until(lambda: sonar.snapshot()[-1].range == 0.0, 3.0, 'sonar on the ground')

    reset = probe.publisher(Empty, 'reset')  # reset toggles the emergency state
    probe.wait_for_subscribers(reset)
    reset.publish(Empty())
    states.wait(1, 5.0, lambda m: m.label == 'emergency')
    reset.publish(Empty())
    states.wait(2, 5.0, lambda m: m.label == 'landed')


def _set_parameter(probe, name, value):
    assert probe.set_parameter('quad_sim', name, float(value)).successful


def _stamp(msg) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def _steady_sample(probe, sonar, settle, span=0.5, tolerance=0.002) -> int:
    """Index (in ``sonar.messages``) of the newest sample once the altitude holds: after ``settle`` s
    of simulated time, the first moment the readings of the last ``span`` s (by stamp) vary by less
    than ``tolerance`` m. 'hovering' is declared within 5 cm of 1 m, so the drone may still be
    converging; a level read then would be crossed before any step."""
    probe.wait_sim_time(probe.sim_time() + settle)
    deadline = probe.sim_deadline(20.0)
    while True:
        deadline.check('the altitude did not settle before the step')
        msgs = sonar.snapshot()
        recent = [m.range for m in msgs if _stamp(m) >= _stamp(msgs[-1]) - span]
        if len(recent) >= 3 and max(recent) - min(recent) < tolerance:
            return len(msgs) - 1
        time.sleep(0.02)


def _onset_after_command(probe, cmd, sonar, settle=1.5):
    """Time from publishing a vz step to the altitude rising 5 mm above its steady level.

    Measured on the simulator's stamps (the crossing interpolated between two samples), with the
    command instant mapped onto them by the median receipt latency, so the sample-period grid
    and the transport latency drop out of the comparison. The step is streamed, as a client
    sends cmd_vel (one lost best-effort sample delays the onset by one 20 ms period instead of
    losing the step). Every wait is simulated time (the simulator's ``/clock``): a loaded
    machine that slows the simulator makes the wait longer, never failing it.
    """
    first = _steady_sample(probe, sonar, settle)
    with sonar._cond:
        level = sonar.messages[first].range
    deadline = probe.sim_deadline(5.0)
    step = _twist(z=0.5)
    start = time.monotonic()
    cmd.publish(step)
    while True:
        deadline.check('no altitude response')
        with sonar._cond:
            msgs, times = list(sonar.messages[first:]), list(sonar.times[first:])
        above = [i for i, m in enumerate(msgs) if m.range > level + 0.005]
        if above:  # msgs[0] is the level sample itself: above[0] > 0
            i = above[0]
            offset = sorted(t - _stamp(m) for t, m in zip(times, msgs))[len(msgs) // 2]
            r0, r1 = msgs[i - 1].range, msgs[i].range
            s0, s1 = _stamp(msgs[i - 1]), _stamp(msgs[i])
            crossing = s0 + (level + 0.005 - r0) / (r1 - r0) * (s1 - s0)
            return crossing - (start - offset)
        time.sleep(0.02)
        cmd.publish(step)


@pytest.mark.slow
def test_actuator_delay_is_measurable_through_ros(launcher, probe):
    """Same node, two vz steps: without delay, then with actuator_delay = 0.4 s set at run time.
    The response onset moves by Td within one sample period (1/rate = 65 ms). Real time, with
    ``/clock`` published (use_sim_time), so that every wait is on simulated time."""
    proc = launcher.run('quad_sim', 'quad_sim_node', params={'use_sim_time': True})  # default rate: 1/0.065 s
    proc.wait_for_output('ready', timeout=20)
    states = probe.subscribe(FlightState, 'state')
    sonar = probe.subscribe(Range, 'sonar_height')
    cmd = probe.publisher(Twist, 'cmd_vel')
    _takeoff_and_hover(probe, states, sim_timeout=15.0)
    probe.wait_for_subscribers(cmd)
    base = _onset_after_command(probe, cmd, sonar)
    cmd.publish(_twist())  # hover (holds the new altitude)
    _set_parameter(probe, 'actuator_delay', 0.4)
    proc.wait_for_output('actuator_delay set to 0.4', timeout=20)
    delayed = _onset_after_command(probe, cmd, sonar, settle=2.0)
    cmd.publish(_twist())
    print(f'response onset: {base:.3f} s without delay, {delayed:.3f} s with actuator_delay 0.4 s')
    assert delayed - base == pytest.approx(0.4, abs=0.065), (base, delayed)


@pytest.mark.slow
def test_sim_time_mode_drives_a_use_sim_time_node(launcher, ros_domain):
    """At real_time_factor 3 the simulator publishes /clock; a node on use_sim_time follows it and
    the sensor stamps advance three times faster than the wall clock."""
    sim_probe = Probe(ros_domain, name='sim_time_probe', use_sim_time=True)
    try:
        config = Path(__file__).resolve().parents[1] / 'config' / 'quad_sim.yaml'
        proc = launcher.run(
            'quad_sim',
            'quad_sim_node',
            ros_args=['--params-file', str(config)],
            params={
                'real_time_factor': 3.0,
                'use_sim_time': True,
                'payload_schedule': [1.0, 0.05],
                'hanging_payload': [0.1, 0.45],
            },
        )
        proc.wait_for_output('ready', timeout=20)
        diagnostics = sim_probe.subscribe(DiagnosticArray, '/diagnostics')
        clock = sim_probe.subscribe(Clock, '/clock', qos=10)
        sonar = sim_probe.subscribe(Range, 'sonar_height')
        clock.wait(10, 10.0)
        first = sonar.wait(1, 10.0)[-1]
        w0 = time.monotonic()
        time.sleep(2.0)
        last = sonar.snapshot()[-1]
        wall = time.monotonic() - w0
        stamp = lambda m: m.header.stamp.sec + m.header.stamp.nanosec * 1e-9  # noqa: E731
        ratio = (stamp(last) - stamp(first)) / wall
        assert 2.0 < ratio < 3.5
        now = sim_probe.node.get_clock().now().nanoseconds * 1e-9
        assert abs(now - stamp(sonar.snapshot()[-1])) < 0.5  # the use_sim_time node sees /clock time
        assert now - time.time() > 2.0  # sim time runs ahead of the wall clock at 3x
        values = {
            kv.key: kv.value
            for kv in diagnostics.wait(
                1, 5.0, lambda m: any(kv.key == 'payload_kg' and kv.value == '0.05' for kv in m.status[0].values)
            )[-1]
            .status[0]
            .values
        }
        assert float(values['sim_time']) > 1.0  # the scheduled payload step happened at t = 1 s
        # ... and was announced as an event on the latched payload_mass topic (a late subscriber sees it)
        latched = QoSProfile(
            depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
        )
        steps = sim_probe.subscribe(Float64, 'payload_mass', qos=latched)
        assert steps.wait(1, 10.0)[-1].data == 0.05
    finally:
        sim_probe.close()


def test_two_drones_broadcast_distinct_prefixed_frame_trees(launcher, probe):
    """quad_sim_node publishes odom → base_link on /tf with the odometry's stamp, its sonar and
    camera frames on /tf_static and its URDF; a second drone with frame_prefix has its own tree."""
    import xml.etree.ElementTree as ET
    from tf_probe import TfProbe, static_fields

    from robot_common.robot_description import ardrone_static_transforms

    frames = TfProbe(probe, '/b')
    odom_b = probe.subscribe(Odometry, '/b/odom')
    sonar_b = probe.subscribe(Range, '/b/sonar_height')
    launcher.run('quad_sim', 'quad_sim_node', ros_args=['-r', '__ns:=/a']).wait_for_output('ready', timeout=20)
    launcher.run(
        'quad_sim', 'quad_sim_node', ros_args=['-r', '__ns:=/b'], params={'frame_prefix': 'ardrone_b/'}
    ).wait_for_output('ready', timeout=20)
    frames.wait_dynamic('odom', 'base_link')
    frames.wait_dynamic('ardrone_b/odom', 'ardrone_b/base_link', count=2)
    odom = odom_b.wait(2, timeout=20)
    frames.tf.wait(1, 10, lambda m: any(t.header.stamp == odom[-1].header.stamp for t in m.transforms))
    sent = {
        (t.header.stamp.sec, t.header.stamp.nanosec)
        for m in frames.tf.snapshot()
        for t in m.transforms
        if t.child_frame_id == 'ardrone_b/base_link'
    }
    assert all((m.header.stamp.sec, m.header.stamp.nanosec) in sent for m in odom)
    assert odom[-1].child_frame_id == 'ardrone_b/base_link'
    assert sonar_b.wait(1, timeout=20)[-1].header.frame_id == 'ardrone_b/sonar_link'
    expected = {t.child for t in ardrone_static_transforms()}
    unprefixed = frames.wait_static(expected)
    prefixed = frames.wait_static({f'ardrone_b/{c}' for c in expected})
    for child in expected:
        a, b = static_fields(unprefixed[child]), static_fields(prefixed[f'ardrone_b/{child}'])
        assert (a[0], a[1]) == ('base_link', child) and (b[0], b[1]) == ('ardrone_b/base_link', f'ardrone_b/{child}')
        assert a[2:] == b[2:]
    hull = ET.fromstring(frames.wait_description()).find("link[@name='base_link']/visual/geometry/box")
    assert hull.get('size') == '0.515 0.515 0.12'


def test_publish_tf_false_leaves_odom_to_base_link_to_a_localisation_node(launcher, probe):
    from tf_probe import TfProbe

    frames = TfProbe(probe)
    odom = probe.subscribe(Odometry, 'odom')
    launcher.run('quad_sim', 'quad_sim_node', params={'publish_tf': False}).wait_for_output('ready', timeout=20)
    frames.wait_static({'sonar_link'})
    odom.wait(10, timeout=20)  # 10 odometry samples, and not one transform on /tf
    assert frames.tf.snapshot() == []
    assert probe.node.count_publishers('/tf') == 0

"""unicycle_sim_node over ROS: topics, frames, units, motion, watchdog, sim time, actuator delay."""

import math
import time
from pathlib import Path

import pytest
import yaml
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import BatteryState, JointState, Range
from std_msgs.msg import Bool

from robot_common.node_runtime import from_time_msg
from robot_common.robot_config import default_config_path

pytestmark = pytest.mark.ros

BOX = {'bounds': [-1.0, -0.8, 1.0, 0.8]}


def yaw_of(odom):
    q = odom.pose.pose.orientation
    return 2.0 * math.atan2(q.z, q.w)


def twist(v, omega):
    msg = Twist()
    msg.linear.x, msg.angular.z = float(v), float(omega)
    return msg


def sim_time_at(collector, t_mono, window=1.0):
    """A simulator's own time at the probe's monotonic time ``t_mono``, from its odom stamps received
    in the ``window`` s before: stamp + (t_mono − receipt) of the least-delayed message (the lower
    envelope of receipt − stamp), so one late delivery on a loaded machine does not shift it. A
    loaded simulator's clock may lag the wall clock; measuring against its own stamps cancels that."""
    with collector._cond:
        received = [
            (m, t) for m, t in zip(collector.messages, collector.times, strict=True) if t_mono - window <= t <= t_mono
        ]
    assert received, f'no {collector.topic} received in the {window} s before the instant asked for'
    offset = min(t - from_time_msg(m.header.stamp) for m, t in received)
    return t_mono - offset


def start_sim(launcher, tmp_path, world=None, params_file=None, **params):
    if world is not None:
        path = tmp_path / 'world.yaml'
        path.write_text(yaml.safe_dump(world))
        params['world'] = str(path)
    files = params_file if isinstance(params_file, (list, tuple)) else [params_file] if params_file else []
    ros_args = [arg for f in files for arg in ('--params-file', str(f))]
    proc = launcher.run('quad_sim', 'unicycle_sim_node', params=params, ros_args=ros_args)
    proc.wait_for_output('ready', timeout=20)
    return proc


def test_sensor_topics_frames_units_and_collision(launcher, probe, tmp_path):
    start_sim(launcher, tmp_path, BOX, params_file=default_config_path(), sensor_noise=False, sensor_rate=20.0)
    ranges = {f'ir_{i}': probe.subscribe(Range, f'ir_{i}') for i in range(7)}
    ranges.update({f'sonar_{i}': probe.subscribe(Range, f'sonar_{i}') for i in range(3)})
    joints = probe.subscribe(JointState, 'joint_states')
    odom = probe.subscribe(Odometry, 'odom')
    collision = probe.subscribe(Bool, 'collision')
    battery = probe.subscribe(BatteryState, 'battery')
    for collector in (*ranges.values(), joints, odom, collision):
        collector.wait(2, timeout=15)
    b = battery.wait(1, timeout=5)[0]
    assert b.voltage == 12.0 and b.design_capacity == pytest.approx(3.7)
    assert 0.99 < b.percentage <= 1.0 and b.current == pytest.approx(-3.7 / 3)
    for topic, collector in ranges.items():
        msg = collector.snapshot()[-1]
        assert msg.header.frame_id == f'{topic}_link'
        if topic.startswith('ir'):
            assert msg.radiation_type == Range.INFRARED
            assert (msg.min_range, msg.max_range) == pytest.approx((0.10, 0.80))
            assert msg.field_of_view == pytest.approx(0.0873, abs=1e-6)
        else:
            assert msg.radiation_type == Range.ULTRASOUND
            assert (msg.min_range, msg.max_range) == pytest.approx((0.04, 2.55))
            assert msg.field_of_view == pytest.approx(0.5236, abs=1e-6)
    # the robot at the centre of a 2 m x 1.6 m box: known ranges, REP 117 +inf beyond max_range
    assert ranges['sonar_1'].snapshot()[-1].range == pytest.approx(1.0 - 0.1915, abs=1e-5)
    assert ranges['ir_6'].snapshot()[-1].range == pytest.approx(0.8 - 0.15, abs=1e-5)
    assert ranges['ir_5'].snapshot()[-1].range == math.inf  # 0.83 m > 0.80 m
    j = joints.snapshot()[-1]
    assert list(j.name) == ['left_wheel_joint', 'right_wheel_joint']
    assert list(j.position) == [0.0, 0.0] and list(j.velocity) == [0.0, 0.0]
    o = odom.snapshot()[-1]
    assert (o.header.frame_id, o.child_frame_id) == ('odom', 'base_link')
    assert collision.snapshot()[-1].data is False
    names = probe.topic_names()
    assert names['/odom'] == ['nav_msgs/msg/Odometry'] and names['/cmd_vel'] == ['geometry_msgs/msg/Twist']

    # drive into the wall at x = 1: a collision event, and the robot stops touching it
    pub = probe.publisher(Twist, 'cmd_vel')
    probe.wait_for_subscribers(pub)
    deadline = time.monotonic() + 8.0
    while not any(m.data for m in collision.snapshot()) and time.monotonic() < deadline:
        pub.publish(twist(0.5, 0.0))
        time.sleep(0.05)
    assert any(m.data for m in collision.snapshot()), 'no collision reported'
    time.sleep(0.3)
    o = odom.snapshot()[-1]
    assert o.pose.pose.position.x == pytest.approx(1.0 - 0.195, abs=1e-4)  # footprint_radius
    assert o.twist.twist.linear.x == 0.0
    assert ranges['sonar_1'].wait(1, timeout=3, predicate=lambda m: m.range == -math.inf)  # pressed on the wall


def test_cmd_vel_moves_the_robot_and_the_watchdog_stops_it(launcher, probe, tmp_path):
    # the geometry comes from the parameter file: a copy of x80sv.yaml with 0.1 m wheels
    robot_file = yaml.safe_load(default_config_path().read_text())
    robot_file['/**']['ros__parameters']['robot']['wheel_radius'] = 0.1
    params_file = tmp_path / 'robot.yaml'
    params_file.write_text(yaml.safe_dump(robot_file))
    start_sim(launcher, tmp_path, None, params_file=params_file, odom_rate=50.0, cmd_vel_timeout=0.5)
    odom = probe.subscribe(Odometry, 'odom')
    joints = probe.subscribe(JointState, 'joint_states')
    pub = probe.publisher(Twist, 'cmd_vel')
    probe.wait_for_subscribers(pub)

    def drive(v, omega, seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            pub.publish(twist(v, omega))
            sent = time.monotonic()
            time.sleep(0.05)
        return sent

    drive(0.2, 0.0, 1.0)
    odom.clear()
    drive(0.2, 0.0, 0.6)
    steady = [m for m in odom.snapshot() if m.twist.twist.linear.x == pytest.approx(0.2)]
    assert len(steady) > 10
    a, b = steady[0], steady[-1]
    elapsed = from_time_msg(b.header.stamp) - from_time_msg(a.header.stamp)
    speed = (b.pose.pose.position.x - a.pose.pose.position.x) / elapsed
    assert speed == pytest.approx(0.2, rel=0.02)
    assert abs(b.pose.pose.position.y) < 1e-6
    wheel = joints.snapshot()[-1]
    assert wheel.velocity[0] == pytest.approx(0.2 / 0.1, rel=1e-3)  # v / R, rad/s

    drive(0.0, 0.5, 0.8)  # turn left (CCW)
    odom.clear()
    last = drive(0.0, 0.5, 0.6)
    turning = [m for m in odom.snapshot() if m.twist.twist.angular.z == pytest.approx(0.5)]
    a, b = turning[0], turning[-1]
    rate = (yaw_of(b) - yaw_of(a)) / (from_time_msg(b.header.stamp) - from_time_msg(a.header.stamp))
    assert rate == pytest.approx(0.5, rel=0.03)
    wheel = joints.snapshot()[-1]
    assert wheel.velocity[1] == pytest.approx(0.5 * 0.283 / (2 * 0.1), rel=1e-3)
    assert wheel.velocity[0] == pytest.approx(-0.5 * 0.283 / (2 * 0.1), rel=1e-3)

    # silence: the watchdog stops the robot cmd_vel_timeout after the last command
    last = sim_time_at(odom, last)
    stopped = odom.wait(
        1, timeout=5, predicate=lambda m: from_time_msg(m.header.stamp) > last and m.twist.twist.angular.z == 0.0
    )[0]
    # timeout, then the 0.07 s deceleration ramp; slack for delivery and the 10 ms tick
    assert 0.5 <= from_time_msg(stopped.header.stamp) - last <= 0.5 + 0.07 + 0.1


def test_sim_time_real_time_factor_2_publishes_clock(launcher, probe, tmp_path, ros_domain):
    from ros_harness import Probe

    # the shipped node parameter file (node-specific entries beat -p), with three values changed
    shipped = Path(__file__).resolve().parent.parent / 'config' / 'unicycle_sim.yaml'
    tree = yaml.safe_load(shipped.read_text())
    tree['unicycle_sim']['ros__parameters'].update(real_time_factor=2.0, stamped=True, odom_rate=20.0)
    node_file = tmp_path / 'unicycle_sim.yaml'
    node_file.write_text(yaml.safe_dump(tree))
    start_sim(launcher, tmp_path, None, params_file=[default_config_path(), node_file])
    sim_probe = Probe(ros_domain, name='sim_time_probe', use_sim_time=True)
    try:
        clock = sim_probe.subscribe(Clock, '/clock')
        clock.wait(5, timeout=15)
        assert sim_probe.node.get_clock().now().nanoseconds > 0
        wall0, sim0 = time.monotonic(), sim_probe.node.get_clock().now().nanoseconds * 1e-9
        pub = probe.publisher(TwistStamped, 'cmd_vel')
        probe.wait_for_subscribers(pub)
        odom = probe.subscribe(Odometry, 'odom')
        end = time.monotonic() + 1.5
        while time.monotonic() < end:
            msg = TwistStamped()
            msg.twist.linear.x = 0.3
            pub.publish(msg)
            time.sleep(0.05)
        wall1, sim1 = time.monotonic(), sim_probe.node.get_clock().now().nanoseconds * 1e-9
        assert (sim1 - sim0) / (wall1 - wall0) == pytest.approx(2.0, rel=0.2)
        # odom stamps are sim time, and the robot moved 0.3 m per simulated second
        msgs = [m for m in odom.snapshot() if m.twist.twist.linear.x == pytest.approx(0.3)]
        a, b = msgs[0], msgs[-1]
        dt_sim = from_time_msg(b.header.stamp) - from_time_msg(a.header.stamp)
        assert dt_sim > 1.5
        assert (b.pose.pose.position.x - a.pose.pose.position.x) / dt_sim == pytest.approx(0.3, rel=0.02)
        assert abs(from_time_msg(b.header.stamp) - sim1) < 0.5
    finally:
        sim_probe.close()


def test_actuator_delay_over_ros(launcher, probe, tmp_path):
    """With actuator_delay Td the odom response to a cmd_vel step starts Td later than without.
    The delayed simulator starts with 0.1 s and is set to Td at run time (ros2 param set)."""
    delay, odom_rate = 0.3, 50.0
    for ns, td in (('direct', 0.0), ('delayed', 0.1)):
        proc = launcher.run(
            'quad_sim',
            'unicycle_sim_node',
            params={'actuator_delay': td, 'odom_rate': odom_rate, 'sim_tick': 0.002},
            ros_args=['-r', f'__ns:=/{ns}'],
            label=ns,
        )
    for proc in launcher.processes:
        proc.wait_for_output('ready', timeout=20)
    pubs = {ns: probe.publisher(Twist, f'/{ns}/cmd_vel') for ns in ('direct', 'delayed')}
    odoms = {ns: probe.subscribe(Odometry, f'/{ns}/odom') for ns in ('direct', 'delayed')}
    for ns in pubs:
        probe.wait_for_subscribers(pubs[ns])
        odoms[ns].wait(5, timeout=10)
    assert probe.set_parameter('/delayed/unicycle_sim', 'actuator_delay', delay).successful
    launcher.processes[1].wait_for_output('delays now: actuator 0.3 s', timeout=5)
    t_step = time.monotonic()
    sim_at_step = {ns: sim_time_at(collector, t_step) for ns, collector in odoms.items()}
    end = time.monotonic() + 1.0
    while time.monotonic() < end:
        for pub in pubs.values():
            pub.publish(twist(0.2, 0.0))
        time.sleep(0.05)
    onset = {}
    for ns, collector in odoms.items():
        first = collector.wait(1, timeout=5, predicate=lambda m: m.twist.twist.linear.x > 0.0)[0]
        onset[ns] = from_time_msg(first.header.stamp) - sim_at_step[ns]
    measured = onset['delayed'] - onset['direct']
    assert measured == pytest.approx(delay, abs=1.0 / odom_rate), onset


def test_bad_world_file_is_a_clear_startup_error(launcher, tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('bounds: [0, 0, 4, 4]\nwalls: []\n')
    proc = launcher.run('quad_sim', 'unicycle_sim_node', params={'world': str(bad)})
    proc.allowed_exit_codes = {2}  # a configuration error (node_runtime's exit-code convention)
    assert proc.wait_for_exit(timeout=20) == 2
    assert "unknown key(s) ['walls']" in proc.output
    assert 'unicycle_sim_node: error: ' in proc.output and 'Traceback' not in proc.output


def test_tf_frames_of_every_sensor_and_the_urdf_with_a_frame_prefix(launcher, probe, tmp_path):
    """unicycle_sim_node: odom → base_link on /tf with the odometry's stamp; /tf_static carries
    every range sensor of x80sv.yaml at its pose; Range frame ids are the TF frames; the URDF's
    wheel joints are joint_states' names."""
    import xml.etree.ElementTree as ET
    from tf_probe import TfProbe

    from robot_common.robot_config import load_robot_config

    config = load_robot_config()
    frames = TfProbe(probe)
    odom = probe.subscribe(Odometry, 'odom')
    joints = probe.subscribe(JointState, 'joint_states')
    ranges = probe.subscribe(Range, 'sonar_2')
    start_sim(launcher, tmp_path, BOX, frame_prefix='x80sv/')
    frames.wait_dynamic('x80sv/odom', 'x80sv/base_link', count=5)
    received = odom.wait(5)
    frames.tf.wait(1, 10, lambda m: any(t.header.stamp == received[-1].header.stamp for t in m.transforms))
    sent = {(t.header.stamp.sec, t.header.stamp.nanosec): t for m in frames.tf.snapshot() for t in m.transforms}
    for m in received:
        t = sent[(m.header.stamp.sec, m.header.stamp.nanosec)]
        assert t.transform.translation.x == m.pose.pose.position.x
    assert ranges.wait(1)[-1].header.frame_id == 'x80sv/sonar_2_link'
    static = frames.wait_static({f'x80sv/{s.frame_id}' for s in config.sensors})
    for spec in config.sensors:
        tr = static[f'x80sv/{spec.frame_id}'].transform.translation
        assert (tr.x, tr.y, tr.z) == pytest.approx((spec.x, spec.y, 0.0))
    urdf = ET.fromstring(frames.wait_description())
    wheels = {j.get('name') for j in urdf.findall('joint') if j.get('type') == 'continuous'}
    assert wheels == set(joints.wait(1)[-1].name)


def test_world_markers_reach_a_late_subscriber_and_odometry_has_the_drivers_covariance(launcher, probe, tmp_path):
    """#14 §2: the world drawn for rviz/Foxglove: bounds and every obstacle as a MarkerArray on
    ``world_markers`` (transient local: a subscriber that joins after start-up still gets it), in
    the prefixed odom frame. #11 §2: odometry carries the driver's covariance, not zeros."""
    from visualization_msgs.msg import Marker, MarkerArray

    from robot_common.qos import STATE
    from robot_common.x80sv_interface import ODOM_POSE_VARIANCES, ODOM_TWIST_VARIANCES

    concave = [[1.0, 1.0], [2.0, 1.0], [2.0, 2.0], [1.5, 1.2], [1.0, 2.0]]  # a "V" notch: one reflex corner
    world = {'bounds': [-1.0, -0.8, 3.0, 2.5], 'obstacles': [concave, [[-0.5, 1.5], [0.0, 1.5], [0.0, 2.0]]]}
    start_sim(launcher, tmp_path, world, frame_prefix='x80sv/')
    odom = probe.subscribe(Odometry, 'odom').wait(1)[-1]
    assert [odom.pose.covariance[i * 7] for i in range(6)] == list(ODOM_POSE_VARIANCES)
    assert [odom.twist.covariance[i * 7] for i in range(6)] == list(ODOM_TWIST_VARIANCES)
    assert sum(odom.pose.covariance) == pytest.approx(sum(ODOM_POSE_VARIANCES))  # off-diagonal zero

    array = probe.wait_for_topic(MarkerArray, 'world_markers', qos=STATE, timeout=20)[-1]  # joined late
    by_key = {(m.ns, m.id): m for m in array.markers}
    assert set(by_key) == {
        ('bounds', 0),
        ('obstacles', 0),
        ('obstacles', 1),
        ('obstacle_fill', 0),
        ('obstacle_fill', 1),
    }
    assert {m.header.frame_id for m in array.markers} == {'x80sv/odom'}
    bounds = by_key['bounds', 0]
    assert bounds.type == Marker.LINE_STRIP and bounds.scale.x > 0 and bounds.color.a > 0
    assert [(p.x, p.y) for p in bounds.points] == [(-1.0, -0.8), (3.0, -0.8), (3.0, 2.5), (-1.0, 2.5), (-1.0, -0.8)]
    outline = by_key['obstacles', 0]
    assert outline.type == Marker.LINE_STRIP
    assert [[p.x, p.y] for p in outline.points] == concave + concave[:1]
    fill = by_key['obstacle_fill', 0]
    assert fill.type == Marker.TRIANGLE_LIST and len(fill.points) == 3 * (len(concave) - 2)
    triangles = [fill.points[i : i + 3] for i in range(0, len(fill.points), 3)]
    area = sum(abs((b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x)) / 2 for a, b, c in triangles)
    assert area == pytest.approx(1.0 - 0.5 * 1.0 * 0.8)  # unit square less the notch triangle
    assert len(by_key['obstacle_fill', 1].points) == 3


def test_run_time_parameter_changes_apply_or_are_refused_with_a_reason(launcher, probe, tmp_path):
    """cmd_vel_timeout applies at run time (as in the driver); a read-only parameter, whose change
    would silently not apply, and an out-of-range watchdog are refused with the reason."""
    proc = start_sim(launcher, tmp_path)

    def set_parameter(name, value):
        return probe.set_parameter('/unicycle_sim', name, value)

    assert set_parameter('cmd_vel_timeout', 1.5).successful
    refused = set_parameter('sensor_rate', 20.0)
    assert not refused.successful and 'read-only' in refused.reason
    refused = set_parameter('cmd_vel_timeout', 0.0)
    assert not refused.successful and '0.05' in refused.reason  # the range is named
    pub = probe.publisher(Twist, 'cmd_vel')
    probe.wait_for_subscribers(pub)
    pub.publish(twist(0.1, 0.0))
    proc.wait_for_output(r'no cmd_vel for 1\.5 s: stopping', timeout=20)

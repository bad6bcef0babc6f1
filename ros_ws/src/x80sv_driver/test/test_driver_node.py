"""x80sv_driver_node ⇄ x80sv_emulator over loopback UDP in the launch harness (docs/architecture.md §5)."""

import math
import re
import time
from pathlib import Path

import pytest
import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import BatteryState, JointState, Range

from robot_common.robot_config import default_config_path, load_robot_config
from quad_sim.unicycle import integrate_unicycle
from ros_harness import stamp_key, transforms_by_stamp

WORLD = str(Path(__file__).resolve().parents[1] / 'worlds' / 'box_arena.yaml')
CONFIG = load_robot_config()


def start_emulator(launcher, *args, port=0):
    proc = launcher.run('x80sv_driver', 'x80sv_emulator', '--port', str(port), *args)
    match = proc.wait_for_output(r'ready on 127\.0\.0\.1:(\d+)', timeout=20)
    return proc, int(match.group(1))


CONFIG_DIR = Path(__file__).resolve().parents[1] / 'config'


def start_driver(launcher, port, **params):
    proc = launcher.run(
        'x80sv_driver', 'x80sv_driver_node', params={'robot_ip': '127.0.0.1', 'robot_port': port, **params}
    )
    proc.wait_for_output('ready', timeout=20)
    return proc


def yaw_of(msg):
    q = msg.pose.pose.orientation
    return 2.0 * math.atan2(q.z, q.w)


def publish_for(pub, msg, duration, period=0.1):
    """Publish ``msg`` every ``period`` for ``duration`` s; returns (first, last) publish times."""
    first = time.monotonic()
    last = first
    while time.monotonic() - first < duration:
        pub.publish(msg)
        last = time.monotonic()
        time.sleep(period)
    return first, last


@pytest.mark.ros
def test_twist_drives_the_emulated_robot_with_20_percent_loss(launcher, probe):
    # start at (0.3, 0) facing the obstacle face at x = 1.0; 20 % of robot→host datagrams lost
    emulator, port = start_emulator(
        launcher, '--world', WORLD, '--start', '0.3,0,0', '--loss', '0.2', '--seed', '3', '--no-sensor-noise'
    )
    driver = start_driver(launcher, port)
    odom = probe.subscribe(Odometry, 'odom')
    joints = probe.subscribe(JointState, 'joint_states')
    sonar = probe.subscribe(Range, 'sonar_1')
    ir_front = probe.subscribe(Range, 'ir_1')
    ir_rear = probe.subscribe(Range, 'ir_5')
    battery = probe.subscribe(BatteryState, 'battery')
    at_rest = odom.wait(3, timeout=10)

    # range topics reflect the world before moving: sonar_1 sits 0.1915 m ahead of the centre
    sonar_msg = sonar.wait(1, timeout=5)[-1]
    assert sonar_msg.radiation_type == Range.ULTRASOUND and sonar_msg.header.frame_id == 'sonar_1_link'
    assert sonar_msg.range == pytest.approx(1.0 - 0.3 - 0.1915, abs=0.006)
    assert 0.5 < ir_front.wait(1, timeout=5)[-1].range < 0.55
    assert ir_rear.wait(1, timeout=5)[-1].range == math.inf  # REP 117: nothing within 0.8 m
    assert battery.wait(1, timeout=5)[-1].voltage == pytest.approx(20.0, abs=0.01)

    pub = probe.publisher(Twist, 'cmd_vel')
    probe.wait_for_subscribers(pub)
    v, omega = 0.2, 0.5
    cmd = Twist()
    cmd.linear.x, cmd.angular.z = v, omega
    odom.clear()
    first, last = publish_for(pub, cmd, 2.0)
    # cmd_vel stops: the watchdog stops the wheels cmd_vel_timeout after the last command
    odom.wait(1, timeout=3, predicate=lambda m: time.monotonic() - last > 0.9)
    msgs = odom.snapshot()
    times = odom.times[: len(msgs)]
    moving = [m for m, t in zip(msgs, times, strict=True) if first + 0.4 < t < last]
    assert moving and all(m.twist.twist.linear.x == pytest.approx(v, abs=0.01) for m in moving), [
        m.twist.twist.linear.x for m in moving
    ]
    assert all(m.twist.twist.angular.z == pytest.approx(omega, abs=0.03) for m in moving)
    stopped = [t for m, t in zip(msgs, times, strict=True) if t > last and abs(m.twist.twist.linear.x) < 1e-6]
    assert stopped and stopped[0] - last < 0.5 + 0.15 + 0.3, stopped[:1]  # timeout + braking + scheduling
    # no jumps under packet loss: each step at most v_max·Δt, Δt between the driver's stamps
    # (receipt times in this process can bunch up on a loaded machine)
    stamps = [m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in msgs]
    for a, b, ta, tb in zip(msgs, msgs[1:], stamps, stamps[1:], strict=False):
        step = math.hypot(
            b.pose.pose.position.x - a.pose.pose.position.x, b.pose.pose.position.y - a.pose.pose.position.y
        )
        assert step <= 0.5 * (tb - ta) + 0.01, (step, tb - ta)
    # odometry starts at the origin of odom (not at the emulator's world pose): a sample before the
    # first command (the first one after clear() may already be under way on a loaded machine)
    assert at_rest[-1].pose.pose.position.x == pytest.approx(0.0, abs=0.01)
    end = msgs[-1]
    ideal = integrate_unicycle((0.0, 0.0, 0.0), v, omega, (last - first) + 0.5)
    assert end.pose.pose.position.x == pytest.approx(ideal[0], abs=0.04)
    assert end.pose.pose.position.y == pytest.approx(ideal[1], abs=0.04)
    assert yaw_of(end) == pytest.approx(ideal[2], abs=0.1)
    # wheel motion: (3.3)
    wheel = [j for j, t in zip(joints.snapshot(), joints.times, strict=False) if first + 0.4 < t < last]
    assert wheel and wheel[-1].name == ['left_wheel_joint', 'right_wheel_joint']
    r, L = CONFIG.wheel_radius, CONFIG.wheel_separation
    assert wheel[-1].velocity[0] == pytest.approx((v - omega * L / 2) / r, rel=0.05)
    assert wheel[-1].velocity[1] == pytest.approx((v + omega * L / 2) / r, rel=0.05)

    # shutdown while driving: the on_shutdown hook stops the wheels, suspends them, stops streams
    pub.publish(cmd)
    time.sleep(0.2)
    driver.send_signal(2)
    assert driver.wait_for_exit(10) == 0
    emulator.wait_for_output('wheels commanded to stop', timeout=3)
    emulator.wait_for_output('motor channel 1 suspended', timeout=3)
    emulator.wait_for_output('stream motor_sensor: stopped', timeout=3)


def _values(status):
    return {kv.key: kv.value for kv in status.values}


def _link_status(probe, level, timeout, condition=lambda values: True):
    def match(msg):
        return any(
            s.name.endswith('x80sv_driver: link') and s.level == level and condition(_values(s)) for s in msg.status
        )

    msgs = probe.wait_for_topic(DiagnosticArray, '/diagnostics', timeout=timeout, predicate=match)
    return _values(msgs[-1].status[0])


@pytest.mark.ros
def test_link_loss_is_reported_and_the_driver_reconnects(launcher, probe, tmp_path):
    emulator, port = start_emulator(launcher)
    # the shipped parameter files; node-specific keys beat -p (a '/**' rule), so the test's
    # address and options go into a copy of x80sv_driver.yaml
    driver_params = yaml.safe_load((CONFIG_DIR / 'x80sv_driver.yaml').read_text())
    driver_params['x80sv_driver']['ros__parameters'].update(
        robot_ip='127.0.0.1', robot_port=port, stamped=True, diagnostics_period=0.2
    )
    params_file = tmp_path / 'x80sv_driver.yaml'
    params_file.write_text(yaml.safe_dump(driver_params))
    proc = launcher.run(
        'x80sv_driver',
        'x80sv_driver_node',
        ros_args=['--params-file', str(default_config_path()), '--params-file', str(params_file)],
    )
    proc.wait_for_output(f'ready: robot 127.0.0.1:{port}, cmd_vel TwistStamped', timeout=20)
    driver = proc
    # hardware constants are read-only; protocol settings are not
    results = probe.set_parameters('x80sv_driver', {'robot.wheel_radius': 0.1, 'robot_port': 1, 'cmd_vel_timeout': 0.6})
    assert [r.successful for r in results] == [False, False, True]

    ok = _link_status(probe, DiagnosticStatus.OK, timeout=10, condition=lambda v: float(v['motor_rate_hz']) > 0)
    # the robot's 20 Hz; the emulator sends missed periods after a stall, so a short window can read high
    assert ok['link_state'] == 'up' and 15 < float(ok['motor_rate_hz']) < 30
    assert ok['crc_errors'] == '0' and ok['watchdog_trips'] == '0'
    assert ok['cmd_vel_timeout_s'] == '0.6'  # applied at run time

    # TwistStamped input (stamped:=true) reaches the wheels
    odom = probe.subscribe(Odometry, 'odom')
    pub = probe.publisher(TwistStamped, 'cmd_vel')
    probe.wait_for_subscribers(pub)
    cmd = TwistStamped()
    cmd.twist.linear.x = 0.1
    publish_for(pub, cmd, 0.6)
    assert odom.wait(1, timeout=3, predicate=lambda m: m.twist.twist.linear.x > 0.09)

    emulator.send_signal(2)
    assert emulator.wait_for_exit(10) == 0
    killed = time.monotonic()
    driver.wait_for_output('link to 127.0.0.1 lost', timeout=4)
    assert time.monotonic() - killed < 2.0 + 0.5
    down = _link_status(probe, DiagnosticStatus.ERROR, timeout=3)
    assert down['link_state'] == 'down' and int(down['link_losses']) == 1

    start_emulator(launcher, port=port)
    back = _link_status(probe, DiagnosticStatus.OK, timeout=5)
    assert back['link_state'] == 'up' and int(back['watchdog_trips']) == 1
    assert int(back['handshakes']) >= 2  # reconnection attempts were made
    assert re.search(r'link to the robot is up', driver.output)


@pytest.mark.ros
def test_driver_broadcasts_odom_tf_every_sensor_frame_and_the_urdf(launcher, probe):
    """An independent tf2-style listener sees odom → base_link stamped like odom, every IR and sonar
    frame of x80sv.yaml on /tf_static at its pose, and a URDF whose wheel joints are joint_states'."""
    import xml.etree.ElementTree as ET
    from tf_probe import TfProbe

    _emulator, port = start_emulator(launcher, '--world', WORLD, '--no-sensor-noise')
    frames = TfProbe(probe)
    odom = probe.subscribe(Odometry, 'odom')
    joints = probe.subscribe(JointState, 'joint_states')
    ranges = probe.subscribe(Range, 'ir_4')
    start_driver(launcher, port, frame_prefix='x80sv/')
    frames.wait_dynamic('x80sv/odom', 'x80sv/base_link', count=3)
    received = odom.wait(3, timeout=10)
    by_stamp = transforms_by_stamp(frames.tf, 'x80sv/odom', 'x80sv/base_link', received[-1].header.stamp)
    for msg in received:
        assert (msg.header.frame_id, msg.child_frame_id) == ('x80sv/odom', 'x80sv/base_link')
        t = by_stamp[stamp_key(msg.header.stamp)]
        assert (t.transform.translation.x, t.transform.rotation.z) == (
            msg.pose.pose.position.x,
            msg.pose.pose.orientation.z,
        )
    assert ranges.wait(1, timeout=10)[-1].header.frame_id == 'x80sv/ir_4_link'
    static = frames.wait_static({f'x80sv/{s.frame_id}' for s in CONFIG.sensors})
    assert len(static) == 10
    for spec in CONFIG.sensors:
        t = static[f'x80sv/{spec.frame_id}']
        assert t.header.frame_id == 'x80sv/base_link'
        tr, q = t.transform.translation, t.transform.rotation
        assert (tr.x, tr.y, tr.z) == pytest.approx((spec.x, spec.y, 0.0))
        assert 2.0 * math.atan2(q.z, q.w) == pytest.approx(spec.yaw)
    urdf = ET.fromstring(frames.wait_description())
    wheel_joints = {j.get('name') for j in urdf.findall('joint') if j.get('type') == 'continuous'}
    assert wheel_joints == set(joints.wait(1, timeout=10)[-1].name) == {'left_wheel_joint', 'right_wheel_joint'}

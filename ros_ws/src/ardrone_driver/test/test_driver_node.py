"""Driver node ⇄ emulator process in the launch harness (loopback, per-test ports)."""

import math
import signal
import socket
import time
from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from sensor_msgs.msg import BatteryState, Imu, Range
from std_msgs.msg import Empty
from std_srvs.srv import Trigger

from adaptive_nav_interfaces.msg import FlightState
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from ros_harness import stamp_key, transforms_by_stamp

# state is latched: a subscriber that joins late still receives the current state
LATCHED = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)

pytestmark = [pytest.mark.ros]


def free_ports(n=4):
    socks, ports = [], []
    for _ in range(n):
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.bind(('127.0.0.1', 0))
        t = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        try:
            t.bind(('127.0.0.1', s.getsockname()[1]))  # free for UDP and TCP alike
        except OSError:
            s.close()
            t.close()
            continue
        socks += [s, t]
        ports.append(s.getsockname()[1])
    for s in socks:
        s.close()
    return ports


def start_emulator(launcher, ports, *extra):
    at, nav, video, control = ports
    proc = launcher.run(
        'ardrone_driver',
        'ardrone_emulator',
        '--at-port',
        str(at),
        '--navdata-port',
        str(nav),
        '--video-port',
        str(video),
        '--control-port',
        str(control),
        *extra,
    )
    proc.wait_for_output('ready', timeout=20)
    return proc


CONFIG = Path(__file__).resolve().parent.parent / 'config' / 'ardrone_driver.yaml'


def start_driver(launcher, ports, params_file=False, **params):
    base = {'drone_ip': '127.0.0.1', 'at_port': ports[0], 'navdata_port': ports[1], 'cmd_vel_timeout': 0.4}
    base.update(params)
    ros_args = ['--params-file', str(CONFIG)] if params_file else []
    proc = launcher.run('ardrone_driver', 'ardrone_driver_node', params=base, ros_args=ros_args)
    proc.wait_for_output('ready', timeout=30)
    return proc


def last_state(states):
    snap = states.snapshot()
    return snap[-1].label if snap else None


def test_driver_publishes_the_drone_topics(launcher, probe):
    ports = free_ports()
    start_emulator(launcher, ports, '--full-rate', '50')
    state = probe.subscribe(FlightState, 'state', qos=LATCHED)
    sonar = probe.subscribe(Range, 'sonar_height')
    imu = probe.subscribe(Imu, 'imu')
    odom = probe.subscribe(Odometry, 'odom')
    battery = probe.subscribe(BatteryState, 'battery')
    start_driver(launcher, ports, navdata_demo=False)
    state.wait(1, timeout=20, predicate=lambda m: m.label == 'landed')  # after 'unknown' (bootstrap)
    rng = sonar.wait(1, timeout=10)[-1]
    assert rng.radiation_type == Range.ULTRASOUND and rng.range == 0.0 and rng.max_range == 6.0
    assert rng.header.frame_id == 'sonar_link'
    m = imu.wait(1, timeout=10, predicate=lambda m: m.linear_acceleration.z > 9.0)[-1]
    assert m.orientation.w == pytest.approx(1.0) and m.header.frame_id == 'base_link'
    assert m.linear_acceleration.z == pytest.approx(9.81, abs=0.2)  # full navdata: phys_measures
    o = odom.wait(1, timeout=10)[-1]
    assert (o.header.frame_id, o.child_frame_id) == ('odom', 'base_link') and o.pose.pose.position.z == 0.0
    b = battery.wait(1, timeout=10)[-1]
    assert b.percentage == pytest.approx(1.0) and b.present and b.voltage > 10.0


def test_driver_broadcasts_tf_static_frames_and_robot_description_with_a_frame_prefix(launcher, probe):
    import xml.etree.ElementTree as ET
    from tf_probe import TfProbe, is_unit

    ports = free_ports()
    start_emulator(launcher, ports)
    frames = TfProbe(probe)
    odom = probe.subscribe(Odometry, 'odom')
    sonar = probe.subscribe(Range, 'sonar_height')
    imu = probe.subscribe(Imu, 'imu')
    start_driver(launcher, ports, frame_prefix='ardrone_a/')
    dynamic = frames.wait_dynamic('ardrone_a/odom', 'ardrone_a/base_link', count=3)
    o = odom.wait(3, timeout=10)
    # stamped with the odometry's stamp: every odom stamp has its transform, same pose
    stamps = transforms_by_stamp(frames.tf, 'ardrone_a/odom', 'ardrone_a/base_link', o[-1].header.stamp)
    for msg in o:
        assert (msg.header.frame_id, msg.child_frame_id) == ('ardrone_a/odom', 'ardrone_a/base_link')
        t = stamps[stamp_key(msg.header.stamp)]
        assert t.transform.translation.z == msg.pose.pose.position.z
        assert t.transform.rotation.w == msg.pose.pose.orientation.w
    assert all(is_unit(t) for t in dynamic)
    assert sonar.wait(1, timeout=10)[-1].header.frame_id == 'ardrone_a/sonar_link'
    assert imu.wait(1, timeout=10)[-1].header.frame_id == 'ardrone_a/base_link'
    static = frames.wait_static(
        {'ardrone_a/sonar_link', 'ardrone_a/front_camera_optical_frame', 'ardrone_a/bottom_camera_optical_frame'}
    )
    assert {t.header.frame_id for t in static.values()} == {'ardrone_a/base_link'}
    front = static['ardrone_a/front_camera_optical_frame'].transform
    assert (front.translation.x, front.translation.y, front.translation.z) == (0.21, 0.0, 0.0)
    # ardrone_autonomy's RPY (-90°, 0, -90°) as a quaternion (x, y, z, w)
    q = front.rotation
    assert (q.x, q.y, q.z, q.w) == pytest.approx((-0.5, 0.5, -0.5, 0.5))
    urdf = ET.fromstring(frames.wait_description())
    # the URDF's links are unprefixed (robot_state_publisher prefixes them), the same tree
    assert {link.get('name') for link in urdf.findall('link')} == {
        'base_link',
        'sonar_link',
        'front_camera_optical_frame',
        'bottom_camera_optical_frame',
    }


@pytest.mark.slow
def test_flight_hover_on_stale_command_emergency_and_land_on_shutdown(launcher, probe):
    ports = free_ports()
    emulator = start_emulator(launcher, ports)
    states = probe.subscribe(FlightState, 'state', qos=LATCHED)
    sonar = probe.subscribe(Range, 'sonar_height')
    driver = start_driver(launcher, ports)
    states.wait(1, timeout=20, predicate=lambda m: m.label == 'landed')
    takeoff = probe.publisher(Empty, 'takeoff')
    land = probe.publisher(Empty, 'land')
    reset = probe.publisher(Empty, 'reset')
    cmd = probe.publisher(Twist, 'cmd_vel')
    probe.wait_for_subscribers(takeoff)
    probe.wait_for_subscribers(cmd)
    takeoff.publish(Empty())
    states.wait(1, timeout=10, predicate=lambda m: m.label == 'taking_off')
    states.wait(1, timeout=15, predicate=lambda m: m.label == 'hovering')
    hover_alt = sonar.snapshot()[-1].range
    assert hover_alt == pytest.approx(1.0, abs=0.15)

    climb = Twist()
    climb.linear.z = 0.5  # ardrone_autonomy: half of control_vz_max 0.7 m/s = 0.35 m/s
    end = time.monotonic() + 2.0
    while time.monotonic() < end:
        cmd.publish(climb)
        time.sleep(0.05)
    last_cmd = time.monotonic()
    assert sonar.snapshot()[-1].range > hover_alt + 0.4  # ≈ 0.35 m/s for 2 s
    assert 'flying' in [m.label for m in states.snapshot()]
    # No more cmd_vel: the driver's timeout (0.4 s) turns the stale climb into hover.
    states.clear()
    states.wait(1, timeout=5, predicate=lambda m: m.label == 'hovering')
    assert time.monotonic() - last_cmd < 2.0
    held = sonar.snapshot()[-1].range
    time.sleep(1.0)
    assert abs(sonar.snapshot()[-1].range - held) < 0.1

    land.publish(Empty())
    states.wait(1, timeout=10, predicate=lambda m: m.label == 'landing')
    states.wait(1, timeout=15, predicate=lambda m: m.label == 'landed')
    assert sonar.snapshot()[-1].range < 0.05

    takeoff.publish(Empty())
    states.wait(1, timeout=10, predicate=lambda m: m.label == 'taking_off')
    reset.publish(Empty())
    states.wait(1, timeout=5, predicate=lambda m: m.label == 'emergency')
    states.clear()
    reset.publish(Empty())
    states.wait(1, timeout=5, predicate=lambda m: m.label == 'landed')

    takeoff.publish(Empty())
    states.wait(1, timeout=10, predicate=lambda m: m.label in ('taking_off', 'hovering'))
    assert driver.shutdown() == 0
    emulator.wait_for_output('landing', timeout=5)  # on_shutdown lands a flying drone


@pytest.mark.slow
def test_navdata_loss_is_reported_and_recovered(launcher, probe):
    ports = free_ports()
    emulator = start_emulator(launcher, ports)
    diags = probe.subscribe(DiagnosticArray, '/diagnostics')
    start_driver(launcher, ports, params_file=True, navdata_timeout=0.3, diagnostics_period=0.25)

    def level(expected):
        def check(msg):
            return any(s.name.endswith('ardrone_driver: link') and s.level == expected for s in msg.status)

        return check

    diags.wait(1, timeout=20, predicate=level(DiagnosticStatus.OK))
    client = probe.node.create_client(Trigger, 'flattrim_trigger')
    assert client.wait_for_service(timeout_sec=10)
    future = client.call_async(Trigger.Request())
    probe.wait_until(future.done, timeout=10, what='flattrim response')
    assert future.result().success
    emulator.wait_for_output('flat trim', timeout=5)
    assert probe.set_parameter('ardrone_driver', 'control_vz_max', 1.2).successful
    emulator.wait_for_output(r'config control:control_vz_max = 1200', timeout=5)  # sent as mm/s
    assert not probe.set_parameter('ardrone_driver', 'altitude_min', 5.0).successful  # above altitude_max 3.0
    # ardrone_autonomy's unit: 700 mm/s is accepted as 0.7 m/s; a value in neither unit names both
    assert probe.set_parameter('ardrone_driver', 'control_vz_max', 700.0).successful
    emulator.wait_for_output(r'config control:control_vz_max = 700\b', timeout=5)
    result = probe.set_parameter('ardrone_driver', 'control_vz_max', 50.0)
    assert not result.successful and 'mm/s in [200, 2000]' in result.reason and 'm/s in [0.2, 2]' in result.reason
    assert emulator.shutdown() == 0
    diags.clear()
    lost = diags.wait(1, timeout=10, predicate=level(DiagnosticStatus.ERROR))[-1]
    values = {kv.key: kv.value for kv in lost.status[0].values}
    assert lost.status[0].message == 'navdata lost' and values['link'] == 'lost'
    assert int(values['link_losses']) == 1
    start_emulator(launcher, ports)
    diags.clear()
    back = diags.wait(1, timeout=20, predicate=level(DiagnosticStatus.OK))[-1]
    values = {kv.key: kv.value for kv in back.status[0].values}
    assert values['link'] == 'up' and values['phase'] == 'running' and int(values['retriggers']) >= 1


def values_of(msg):
    return {kv.key: kv.value for s in msg.status if s.name.endswith('ardrone_driver: link') for kv in s.values}


def test_non_finite_navdata_is_dropped_counted_and_the_node_survives(launcher, probe, demo_packet):
    """Issue 16 §1: a θ = +Inf demo packet ended the node (math domain error in the poll timer); one
    vx = NaN made every later odometry x, y NaN. A scripted drone sends both between good packets."""

    ports = free_ports(2)
    nav = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    nav.bind(('127.0.0.1', ports[1]))
    at_sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    at_sock.bind(('127.0.0.1', ports[0]))
    odom = probe.subscribe(Odometry, 'odom')
    diags = probe.subscribe(DiagnosticArray, '/diagnostics')
    driver = start_driver(launcher, ports, diagnostics_period=0.2)
    try:
        nav.settimeout(10.0)
        _, client = nav.recvfrom(64)  # the driver's wake-up

        def packet(seq, **fields):  # a drone flying forward at 1 m/s
            return demo_packet(seq, **{'vx': 1000.0, **fields})

        seq = 0
        deadline = time.monotonic() + 20
        while not odom.snapshot():  # good packets until the probe hears odometry
            assert time.monotonic() < deadline, 'no odometry from good navdata'
            seq += 1
            nav.sendto(packet(seq), client)
            time.sleep(0.03)
        odom.clear()
        hostile = [dict(theta=float('inf')), dict(vx=float('nan')), dict(vy=float('-inf')), dict(psi=float('nan'))]
        sequence = [packet(seq + 1 + i, **fields) for i, fields in enumerate(hostile)]
        sequence += [packet(seq + 5 + i) for i in range(40)]
        for data in sequence:
            nav.sendto(data, client)
            time.sleep(0.03)
        diag = diags.wait(1, timeout=10, predicate=lambda m: int(values_of(m).get('rejected_packets', 0)) >= 4)[-1]
        values = values_of(diag)
        assert int(values['rejected_attitude']) == 2 and int(values['rejected_velocity']) == 2
        assert values['callback_errors'] == '0'
        assert driver.returncode is None  # still running
        msgs = odom.wait(30, timeout=10)
        for m in msgs:
            p, q = m.pose.pose.position, m.pose.pose.orientation
            assert all(math.isfinite(v) for v in (p.x, p.y, p.z, q.x, q.y, q.z, q.w, m.twist.twist.linear.x))
        assert msgs[-1].pose.pose.position.x > 0.5  # 1 m/s for > 0.5 s of good packets
    finally:
        nav.close()
        at_sock.close()
    assert driver.shutdown() == 0


@pytest.mark.slow
def test_emulator_restart_mid_flight_never_takes_off_without_a_new_request(launcher, probe):
    """Issue 16 §2 (a): the drone reboots mid-flight (emulator killed and restarted on the same
    ports). Before: the driver's take-off flag survived and the fresh drone took off by itself."""
    ports = free_ports()
    emulator = start_emulator(launcher, ports)
    states = probe.subscribe(FlightState, 'state', qos=LATCHED)
    diags = probe.subscribe(DiagnosticArray, '/diagnostics')
    start_driver(launcher, ports, navdata_timeout=0.3, diagnostics_period=0.25)
    states.wait(1, timeout=20, predicate=lambda m: m.label == 'landed')
    takeoff = probe.publisher(Empty, 'takeoff')
    probe.wait_for_subscribers(takeoff)
    takeoff.publish(Empty())
    states.wait(1, timeout=15, predicate=lambda m: m.label == 'hovering')
    emulator.allowed_exit_codes = (-signal.SIGKILL,)  # killed on purpose
    emulator.send_signal(signal.SIGKILL)
    emulator.wait_for_exit(timeout=10)
    diags.clear()
    diags.wait(1, timeout=10, predicate=lambda m: values_of(m).get('link') == 'lost')
    reborn = start_emulator(launcher, ports)
    diags.clear()
    diag = diags.wait(
        1,
        timeout=20,
        predicate=lambda m: (
            values_of(m).get('phase') == 'running' and int(values_of(m).get('flight_reconciliations', 0)) >= 1
        ),
    )[-1]
    assert values_of(diag)['takeoff_commanded'] == 'False'
    time.sleep(3.0)  # time for an unrequested take-off to show
    assert 'taking off' not in reborn.output
    states.clear()
    takeoff.publish(Empty())  # a new request after the reboot flies
    states.wait(1, timeout=15, predicate=lambda m: m.label in ('taking_off', 'hovering'))
    reborn.wait_for_output('taking off', timeout=5)


@pytest.mark.parametrize('ids', ['zz000000,00000000,00000000', '0000000,00000000,00000000', 'abcd1234,00000000'])
def test_bad_config_ids_are_rejected_at_start_up_with_one_line(launcher, ids):
    """Issue 16 §9: non-hex config_ids printed 'ready' and killed the node when the drone answered."""
    proc = launcher.run(
        'ardrone_driver',
        'ardrone_driver_node',
        params={'drone_ip': '127.0.0.1', 'at_port': 9, 'navdata_port': 9, 'config_ids': ids},
    )
    proc.allowed_exit_codes = {2}
    assert proc.wait_for_exit(timeout=30) == 2  # a configuration error (node_runtime's convention)
    errors = [line for line in proc.output.splitlines() if 'error' in line.lower()]
    assert len(errors) == 1 and 'config_ids' in errors[0], proc.output
    assert 'ready' not in proc.output and 'Traceback' not in proc.output


def test_an_exception_in_a_callback_is_counted_not_fatal():
    from ardrone_driver.nodes.ardrone_driver_node import guarded

    class Logger:
        def __init__(self):
            self.lines = []

        def error(self, text, **_):
            self.lines.append(text)

    class Host:
        callback_errors = 0
        logger = Logger()

        def get_logger(self):
            return self.logger

        @guarded
        def _poll(self):
            raise ValueError('math domain error')

    host = Host()
    assert host._poll() is None and host._poll() is None
    assert host.callback_errors == 2 and 'ValueError: math domain error' in host.logger.lines[0]


def test_looprate_limits_the_publication_when_realtime_navdata_is_off(launcher, probe):
    """ardrone_autonomy's realtime_navdata: false publishes the latest navdata at looprate (here
    4 Hz, against the emulator's 15 Hz demo navdata); the count can only be lower on a slow machine."""
    from adaptive_nav_interfaces.msg import Navdata

    ports = free_ports()
    start_emulator(launcher, ports)
    navdata = probe.subscribe(Navdata, 'navdata')
    start_driver(launcher, ports, realtime_navdata=False, looprate=4.0)
    navdata.wait(1, timeout=20)
    navdata.clear()
    start = time.monotonic()
    time.sleep(3.0)
    count, elapsed = len(navdata.snapshot()), time.monotonic() - start
    assert 1 <= count <= 4.0 * elapsed + 2, (count, elapsed)  # 15 Hz would give about 45
    assert navdata.snapshot()[-1].state == FlightState.LANDED and navdata.snapshot()[-1].battery_percent > 90

"""Issue 12 §4 acceptance: an ardrone_autonomy-style client (normalized Twist, ``flattrim`` as
std_srvs/Empty, ``setledanimation``) drives the emulated drone through the driver under
ardrone_autonomy's names (namespace ``/ardrone``), and the emulator shows the effects; the SI mode
gives the same motion for the equivalent command (measured vertical speed). The same client then
flies quad_sim_node, the drop-in."""

import statistics
import time

import pytest
from geometry_msgs.msg import Twist
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Empty
from std_srvs.srv import Empty as EmptySrv

from adaptive_nav_interfaces.msg import FlightState, Navdata
from adaptive_nav_interfaces.srv import CamSelect, FlightAnim, LedAnim
from diagnostic_msgs.msg import DiagnosticArray

pytestmark = [pytest.mark.ros, pytest.mark.slow]

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
NS = '/ardrone'


def call(probe, srv_type, name, request, timeout=10.0):
    client = probe.node.create_client(srv_type, name)
    assert client.wait_for_service(timeout_sec=timeout), name
    future = client.call_async(request)
    probe.wait_until(future.done, timeout=timeout, what=f'{name} response')
    return future.result()


def climb_rate(probe, navdata, cmd, twist, seconds=2.0):
    """Publish ``twist`` for ``seconds`` (20 Hz) and return the median navdata vz [mm/s] of its
    second half (the onboard vertical-speed loop has settled by then)."""
    navdata.clear()
    start = time.monotonic()
    while time.monotonic() - start < seconds:
        cmd.publish(twist)
        time.sleep(0.05)
    samples = [m.vz for m in navdata.snapshot()]
    assert len(samples) >= 10, 'navdata while climbing'
    return statistics.median(samples[len(samples) // 2 :])


def fly_like_ardrone_autonomy(probe, node_name):
    """Take-off with receipt, the climb in both modes; returns (normalized vz, SI vz) [mm/s]."""
    states = probe.subscribe(FlightState, f'{NS}/state', qos=LATCHED)
    navdata = probe.subscribe(Navdata, f'{NS}/navdata')
    states.wait(1, timeout=30, predicate=lambda m: m.state == FlightState.LANDED)
    takeoff = probe.publisher(Empty, f'{NS}/takeoff')
    cmd = probe.publisher(Twist, f'{NS}/cmd_vel')
    probe.wait_for_subscribers(takeoff)
    probe.wait_for_subscribers(cmd)
    takeoff.publish(Empty())
    receipt = states.wait(1, timeout=10, predicate=lambda m: m.commands_received >= 1)[-1]
    assert receipt.last_command == 'takeoff'
    states.wait(1, timeout=20, predicate=lambda m: m.state == FlightState.HOVERING)
    up = Twist()
    up.linear.z = 0.5  # ardrone_autonomy: half of control_vz_max (0.7 m/s)
    normalized = climb_rate(probe, navdata, cmd, up)
    assert probe.set_parameter(f'{NS}/{node_name}', 'cmd_vel_units', 'si').successful
    up.linear.z = 0.35  # the same climb in m/s
    si = climb_rate(probe, navdata, cmd, up)
    return normalized, si


def test_an_ardrone_autonomy_client_drives_the_emulated_drone(launcher, probe, emulator_port_args):
    emulator = launcher.run('ardrone_driver', 'ardrone_emulator', *emulator_port_args((0, 0, 0, 0)))  # any free ports
    ports = emulator.wait_for_output(r'at=(\d+) navdata=(\d+)', timeout=30)
    driver = launcher.run(
        'ardrone_driver',
        'ardrone_driver_node',
        ros_args=['-r', f'__ns:={NS}'],
        params={'drone_ip': '127.0.0.1', 'at_port': int(ports.group(1)), 'navdata_port': int(ports.group(2))},
    )
    driver.wait_for_output('ready', timeout=30)
    states = probe.subscribe(FlightState, f'{NS}/state', qos=LATCHED)
    states.wait(1, timeout=30, predicate=lambda m: m.state == FlightState.LANDED)

    call(probe, EmptySrv, f'{NS}/flattrim', EmptySrv.Request())  # std_srvs/Empty, as ardrone_autonomy
    emulator.wait_for_output('flat trim', timeout=10)
    response = call(
        probe, LedAnim, f'{NS}/setledanimation', LedAnim.Request(type=LedAnim.Request.BLINK_GREEN, freq=4.0, duration=5)
    )
    assert response.result
    emulator.wait_for_output(r'config leds:leds_anim = 1,\d+,5', timeout=10)  # the real CONFIG on the wire
    emulator.wait_for_output('led animation 1 at 4 Hz for 5 s', timeout=10)  # the drone acted on it
    assert call(probe, CamSelect, f'{NS}/setcamchannel', CamSelect.Request(channel=CamSelect.Request.BOTTOM)).result
    emulator.wait_for_output('video channel 1', timeout=10)

    normalized, si = fly_like_ardrone_autonomy(probe, 'ardrone_driver')
    print(f'driver + emulator: climb {normalized:.0f} mm/s (normalized 0.5), {si:.0f} mm/s (si 0.35 m/s)')
    assert normalized == pytest.approx(350.0, abs=80.0)  # mm/s: 0.5 · 700 mm/s
    assert si == pytest.approx(normalized, abs=60.0)  # the same motion in SI
    call(probe, EmptySrv, f'{NS}/flattrim', EmptySrv.Request())  # refused while flying
    driver.wait_for_output('flattrim refused: flat trim only on the ground', timeout=10)
    assert emulator.output.count('flat trim') == 1
    response = call(
        probe, FlightAnim, f'{NS}/setflightanimation', FlightAnim.Request(type=FlightAnim.Request.YAW_SHAKE, duration=0)
    )
    assert response.result
    emulator.wait_for_output(r'flight animation 8 for 2000 ms', timeout=10)  # the SDK's default duration
    states.wait(1, timeout=10, predicate=lambda m: m.state == FlightState.LOOPING)


def test_the_same_client_flies_quad_sim_node(launcher, probe):
    launcher.run('quad_sim', 'quad_sim_node', ros_args=['-r', f'__ns:={NS}']).wait_for_output('ready', timeout=30)
    diagnostics = probe.subscribe(DiagnosticArray, '/diagnostics')
    call(probe, EmptySrv, f'{NS}/flattrim', EmptySrv.Request())
    assert call(
        probe, LedAnim, f'{NS}/setledanimation', LedAnim.Request(type=LedAnim.Request.FIRE, freq=2.0, duration=3)
    ).result
    call(probe, EmptySrv, f'{NS}/togglecam', EmptySrv.Request())
    normalized, si = fly_like_ardrone_autonomy(probe, 'quad_sim')
    print(f'quad_sim_node: climb {normalized:.0f} mm/s (normalized 0.5), {si:.0f} mm/s (si 0.35 m/s)')
    assert normalized == pytest.approx(350.0, abs=80.0)
    assert si == pytest.approx(normalized, abs=60.0)

    def values(msg):
        return {kv.key: kv.value for s in msg.status if s.name.endswith('simulated AR.Drone 2.0') for kv in s.values}

    last = diagnostics.wait(1, timeout=10, predicate=lambda m: values(m).get('cmd_vel_units') == 'si')[-1]
    shown = values(last)
    assert shown['flat_trims'] == '1' and shown['camera_channel'] == '1'
    assert shown['led_animation'] == '5 at 2 Hz for 3 s' and shown['commands_received'] == '1'

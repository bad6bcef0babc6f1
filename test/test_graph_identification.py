"""Graph-level identification: the analysis tools applied to bags recorded over ROS from the
simulated AR.Drone, whose true parameters are known (§3.2.4.2, §3.2.6).

* three flights of quad_sim_node's reduced model K_g/(τs²+s) excited by vertical-speed commands,
  recorded by mcap_bag; `altitude_analyze sysid` must find the true K_g = 0.9451, τ = 0.1304;
* a P loop (altitude_controller, K_P = 1.31, ±1 m/s) around the first-order plant with a known
  actuator delay, recorded; `altitude_analyze delay fit` must recover the delay.
"""

import json
import math
import subprocess
import time

import pytest
from geometry_msgs.msg import Twist
from std_msgs.msg import Empty, Float64

from ros_harness import ROOT, ready_line
from adaptive_nav_interfaces.msg import FlightState

# Real-time multi-process runs on a 2-core machine: one retry, like launch_testing's retry_on_failure.
pytestmark = [pytest.mark.ros, pytest.mark.slow, pytest.mark.flaky(reruns=1)]
RUN = str(ROOT / 'run')
TRUE_KG, TRUE_TAU = 0.9451, 0.1304


def analyze(env, *args):
    out = subprocess.run(
        [RUN, 'altitude_control', 'altitude_analyze', *args, '--json'],
        env=env,
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def record(launcher, bag, namespace):
    recorder = launcher.run(
        'mcap_bag', 'record', '-o', str(bag), '--regex', f'^{namespace}/', label=f'recorder{namespace}'
    )
    recorder.wait_for_output('ready|Recording', timeout=30)
    return recorder


def wait_recorded(probe, topics, timeout=30):
    def recorded(topic):
        return any(i.node_name == 'mcap_bag_recorder' for i in probe.node.get_subscriptions_info_by_topic(topic))

    probe.wait_until(lambda: all(recorded(t) for t in topics), timeout, f'the recorder on {topics}')


def hover(probe, namespace):
    state = probe.subscribe(FlightState, f'{namespace}/state')
    takeoff = probe.publisher(Empty, f'{namespace}/takeoff')
    probe.wait_for_subscriber_node(f'{namespace}/takeoff', 'quad_sim')
    takeoff.publish(Empty())
    state.wait(1, timeout=30, predicate=lambda m: m.label == 'hovering')


def test_sysid_identifies_the_reduced_model_from_recorded_flights(launcher, probe, tmp_path, ros_env):
    """Three flights in a row (one simulator, one recording each, different excitations)."""
    launcher.run(
        'quad_sim',
        'quad_sim_node',
        ros_args=['-r', '__ns:=/drone'],
        params={
            'model': 'reduced2',
            'noise_std': 0.01,  # sonar noise ~1 cm
            'cmd_vel_units': 'si',
        },
    ).wait_for_output('ready', 30)  # the flights command m/s
    hover(probe, '/drone')
    command = probe.publisher(Twist, '/drone/cmd_vel')
    probe.wait_for_subscriber_node('/drone/cmd_vel', 'quad_sim')
    bags = []
    for flight in range(3):
        bag = tmp_path / f'flight{flight}'
        recorder = record(launcher, bag, '/drone')
        wait_recorded(probe, ['/drone/cmd_vel', '/drone/sonar_height'])
        # A square wave of vertical speed, with the non-hover flag; half period per flight.
        half_period = 10 + 4 * flight
        for k in range(int(10.0 / 0.065)):
            msg = Twist()
            msg.angular.x = 0.01
            msg.linear.z = 0.4 if (k // half_period) % 2 == 0 else -0.4
            command.publish(msg)
            time.sleep(0.065)
        time.sleep(0.3)
        assert recorder.shutdown() == 0
        bags.append(bag)
    result = analyze(ros_env, 'sysid', *map(str, bags))
    assert len(result['flights']) == 3
    for flight in result['flights']:
        assert flight['reduced']['Kg'] == pytest.approx(TRUE_KG, rel=0.1)
        assert flight['reduced']['tau'] == pytest.approx(TRUE_TAU, rel=0.1)
        assert flight['arx']['fit_percent'] > 70  # one-step prediction on 1 cm sonar noise
    summary = result['summary']
    # The mean over flights is within 5 % of the truth. Whether the truth also lies inside the
    # Student-t interval is checked without ROS in test_analysis_sysid (simulated flights); over
    # ROS the recorded receive times carry a few ms of transport and scheduling jitter, a small
    # systematic error that three near-identical simulated flights do not average out.
    assert summary['Kg']['mean'] == pytest.approx(TRUE_KG, rel=0.05), summary['Kg']
    assert summary['tau']['mean'] == pytest.approx(TRUE_TAU, rel=0.05), summary['tau']
    assert summary['Kg']['interval'][0] < summary['Kg']['mean'] < summary['Kg']['interval'][1]


def test_delay_fit_recovers_the_injected_delay(launcher, probe, tmp_path, ros_env):
    injected = 0.3
    graph = launcher.launch(
        'adaptive_nav_bringup',
        'drone_sim.launch.yaml',
        'namespace:=p',
        'controller:=p',
        'model:=first_order',
        f'delay:={injected}',
        'noise:=0.002',
    )
    for label in ('quad_sim_node-1', 'altitude_controller-1'):
        graph.wait_for_output(ready_line(label), timeout=60)
    hover(probe, '/p')
    bag = tmp_path / 'p_loop'
    recorder = record(launcher, bag, '/p')
    setpoint = probe.publisher(Float64, '/p/altitude_setpoint')
    probe.wait_for_subscriber_node('/p/altitude_setpoint', 'altitude_controller')
    wait_recorded(probe, ['/p/altitude_setpoint', '/p/sonar_height', '/p/cmd_vel'])
    for target in (1.0, 1.6, 1.0):
        setpoint.publish(Float64(data=target))
        time.sleep(6.0)
    assert recorder.shutdown() == 0
    result = analyze(ros_env, 'delay', 'fit', str(bag), '--kp', '1.31')
    delay = result['delay']
    # The whole loop delay: the injected delay plus part of a 65 ms sample (sonar age, hold).
    assert injected - 0.02 <= delay <= injected + 0.1, result
    assert not math.isnan(result.get('gain', result.get('Kg', 1.0)))

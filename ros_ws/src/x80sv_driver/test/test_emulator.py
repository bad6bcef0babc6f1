"""The emulated PMS5005 (channel modes, timed commands, encoders, watchdog option) and its CLI."""

import math
import queue
import re
import signal
import socket
import subprocess
import sys
import threading
import time

import pytest

from quad_sim.ground_sim import GroundRobotSim
from quad_sim.robot_config import load_robot_config
from x80sv_driver import protocol as p
from x80sv_driver.conversions import signed_encoder_speed
from x80sv_driver.framing import StreamDecoder
from x80sv_driver.robot_emulator import EmulatedPMS5005
from x80sv_driver.sensor_packets import MotorSensorData, parse_robot_packet

CONFIG = load_robot_config()
N = CONFIG.encoder_counts_per_rev


def make(**kwargs):
    return EmulatedPMS5005(GroundRobotSim(config=CONFIG, sensor_noise=False, step=0.002), **kwargs)


def motor(robot) -> MotorSensorData:
    return parse_robot_packet(StreamDecoder().feed(robot.motor_packet())[0])


def test_velocity_command_turns_wheels_in_encoder_pulses_per_second():
    robot = make()
    robot.receive(p.motor_command_all('velocity', [378, -378]))      # half a revolution per second
    robot.step(1.0)
    left, right = robot.sim.wheel_speeds
    assert left == pytest.approx(math.pi, rel=1e-3) and right == pytest.approx(math.pi, rel=1e-3)
    m = motor(robot)
    assert signed_encoder_speed(m.encoder_speed[0], m.direction, 0) == 378
    assert signed_encoder_speed(m.encoder_speed[1], m.direction, 1) == -378
    # registers in the motor sense: left counts up, right counts down from 0 (wraps to 32767…)
    assert 0 < m.encoder_position[0] < 378
    assert 32768 - 378 < m.encoder_position[1] < 32768


def test_timed_velocity_ramps_linearly():
    robot = make()
    robot.receive(p.motor_command('velocity', 0, 300, time_ms=1000))
    robot.step(0.5)
    assert robot._motor_pulses_per_second(0, robot.now) == pytest.approx(150, abs=3)
    robot.step(0.6)
    assert robot._motor_pulses_per_second(0, robot.now) == 300


def test_position_mode_reaches_the_absolute_count_in_the_time_given():
    robot = make()
    robot.receive(p.set_control_mode(0, p.ControlMode.POSITION))
    robot.receive(p.motor_command('position', 0, 500, time_ms=2000))
    robot.step(1.0)
    assert robot._motor_pulses_per_second(0, robot.now) == pytest.approx(250, rel=0.1)
    robot.step(2.0)
    assert motor(robot).encoder_position[0] == pytest.approx(500, abs=3)


def test_pwm_mode_is_open_loop_around_neutral():
    robot = make()
    robot.receive(p.motor_command_all('pwm', [16383, 16383]))
    robot.step(0.2)
    assert robot.sim.wheel_speeds == (0.0, 0.0)
    robot.receive(p.motor_command_all('pwm', [16383 + 8192, None]))
    robot.step(1.0)
    assert robot.sim.wheel_speeds[0] == pytest.approx(0.5 * CONFIG.max_wheel_angular_speed, rel=1e-3)


def test_strict_modes_refuse_commands_that_do_not_match_the_mode():
    robot = make(strict_modes=True)
    robot.receive(p.motor_command_all('velocity', [300, -300]))      # boot default: PWM, single pot
    robot.step(0.3)
    assert robot.sim.wheel_speeds == (0.0, 0.0)
    assert robot.protocol_errors['velocity_command_in_pwm_mode'] == 2


def test_suspend_stops_and_polarity_inverts():
    robot = make()
    robot.receive(p.set_polarity(0, -1))
    robot.receive(p.motor_command_all('velocity', [378, -378]))
    robot.step(1.0)
    assert robot.sim.wheel_speeds[0] == pytest.approx(-math.pi, rel=1e-3)
    robot.receive(p.enable_channel(0, False))
    robot.step(1.0)
    assert robot.sim.wheel_speeds[0] == 0.0


def test_optional_command_timeout_stops_the_wheels():
    robot = make(command_timeout=0.3)
    robot.receive(p.motor_command_all('velocity', [378, -378]))
    robot.step(0.2)
    assert robot.sim.wheel_speeds[0] > 0
    robot.step(1.0)
    assert robot.watchdog_stops == 1 and robot.sim.wheel_speeds == (0.0, 0.0)


def read_until(lines: queue.Queue, text, timeout=5.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            line = lines.get(timeout=max(0.01, deadline - time.monotonic()))
        except queue.Empty:
            break
        if text in line:
            return line
    raise AssertionError(f'no output line with {text!r} within {timeout} s')


def test_cli_serves_udp_and_exits_0_on_sigterm():
    proc = subprocess.Popen([sys.executable, '-m', 'x80sv_driver.emulator', '--port', '0', '--rate', '50'],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        lines = queue.Queue()
        threading.Thread(target=lambda: [lines.put(x) for x in proc.stdout], daemon=True).start()
        port = int(re.search(r'ready on 127\.0\.0\.1:(\d+)', read_until(lines, 'ready')).group(1))
        host = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        host.settimeout(5.0)
        host.sendto(p.ping(), ('127.0.0.1', port))
        decoder = StreamDecoder(accept_rids={p.RID_HOST})
        seen = set()
        while not {p.DID.SYSTEM, p.DID.MOTOR_SENSOR, p.DID.STANDARD_SENSOR, p.DID.CUSTOM_SENSOR} <= seen:
            data, addr = host.recvfrom(4096)
            packets = decoder.feed(data)
            assert len(packets) == 1                     # one whole packet per datagram
            seen.add(packets[0].did)
        # protocol errors it receives are logged
        host.sendto(b'junk' + p.encode_frame(p.DID.MOTOR_VELOCITY_ALL, bytes(5)), ('127.0.0.1', port))
        assert 'malformed_did_27' in read_until(lines, 'protocol errors received')
        host.close()
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(10) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_cli_rejects_bad_arguments():
    bad = subprocess.run([sys.executable, '-m', 'x80sv_driver.emulator', '--loss', '1.5'],
                         capture_output=True, text=True, timeout=30)
    assert bad.returncode == 2 and 'probability' in bad.stderr
    missing = subprocess.run([sys.executable, '-m', 'x80sv_driver.emulator', '--port', '0', '--world',
                              '/nonexistent.yaml'], capture_output=True, text=True, timeout=30)
    assert missing.returncode == 1 and 'world file not found' in missing.stderr

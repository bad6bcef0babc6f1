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
from robot_common.robot_config import load_robot_config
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
    robot.receive(p.motor_command_all('velocity', [378, -378]))  # half a revolution per second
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
    robot.receive(p.motor_command_all('velocity', [300, -300]))  # boot default: PWM, single pot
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
    proc = subprocess.Popen(
        [sys.executable, '-m', 'x80sv_driver.emulator', '--port', '0', '--rate', '50'],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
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
            assert len(packets) == 1  # one whole packet per datagram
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


def test_cli_rejects_bad_arguments(tmp_path):
    bad = subprocess.run(
        [sys.executable, '-m', 'x80sv_driver.emulator', '--loss', '1.5'], capture_output=True, text=True, timeout=30
    )
    assert bad.returncode == 2 and 'probability' in bad.stderr
    missing = subprocess.run(
        [sys.executable, '-m', 'x80sv_driver.emulator', '--port', '0', '--world', '/nonexistent.yaml'],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert missing.returncode == 2 and 'world file not found' in missing.stderr  # a usage error, as run_node's
    corrupt = tmp_path / 'corrupt.yaml'
    corrupt.write_text('robot: [\n')
    broken = subprocess.run(
        [sys.executable, '-m', 'x80sv_driver.emulator', '--port', '0', '--config', str(corrupt)],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert broken.returncode == 2 and broken.stderr.startswith('x80sv_emulator: error:')
    assert 'not valid YAML' in broken.stderr
    assert 'Traceback' not in broken.stderr


# ---------------------------------------------------------------- one session (issue 16, item 3)
def _server(*argv):
    from x80sv_driver.emulator import EmulatorServer, build_parser

    return EmulatorServer(build_parser().parse_args(['--port', '0', '--rate', '50', *argv]))


def _udp(address='127.0.0.1'):
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind((address, 0))
    sock.setblocking(False)
    return sock


def _drain(sock) -> int:
    n = 0
    while True:
        try:
            sock.recvfrom(4096)
        except BlockingIOError:
            return n
        n += 1


def _run(server, start, duration, dt=0.01):
    t = start
    while t < start + duration - 1e-9:
        t += dt
        server.service(t)
    return t


def test_a_stranger_can_neither_drive_the_robot_nor_steal_its_stream():
    server = _server()
    host, stranger = _udp(), _udp('127.0.0.9')
    try:
        server.start_clock(0.0)
        host.sendto(p.motor_command_all('velocity', [0, 0]), server.address)
        t = _run(server, 0.0, 0.2)
        assert server.peer == host.getsockname() and _drain(host) > 0
        for _ in range(50):  # a stranger commands full speed and pings, interleaved with the host
            stranger.sendto(p.motor_command_all('velocity', [300, -300]), server.address)
            stranger.sendto(p.ping(), server.address)
            host.sendto(p.ack(), server.address)
            t = _run(server, t, 0.02)
        t = _run(server, t, 0.5)
        assert server.robot.sim.wheel_speeds == (0.0, 0.0) and server.robot.sim.pose[:2] == (0.0, 0.0)
        assert server.peer == host.getsockname()
        assert _drain(stranger) == 0 and _drain(host) > 0
        assert server.robot.commands['MotionCommandAll'] == 1 and 'SystemCommand' in server.robot.commands
    finally:
        host.close(), stranger.close(), server.sock.close()


def test_with_peer_only_that_host_is_served_and_other_senders_are_counted():
    host = _udp()
    server = _server('--peer', '%s:%d' % host.getsockname())
    stranger = _udp('127.0.0.9')
    try:
        server.start_clock(0.0)
        stranger.sendto(p.motor_command_all('velocity', [300, -300]), server.address)
        t = _run(server, 0.0, 0.3)
        assert server.peer is None and server.foreign_datagrams == 1 and _drain(stranger) == 0
        assert server.robot.commands == {}
        host.sendto(p.ping(), server.address)
        _run(server, t, 0.3)
        assert server.peer == host.getsockname() and _drain(host) > 0
        assert server.sock.getpeername() == host.getsockname()  # the kernel filters from now on
    finally:
        host.close(), stranger.close(), server.sock.close()


def test_a_silent_session_times_out_and_the_next_host_takes_over():
    server = _server('--session-timeout', '1.0')
    first, second = _udp(), _udp('127.0.0.2')
    try:
        server.start_clock(0.0)
        first.sendto(p.ack(), server.address)
        t = _run(server, 0.0, 0.1)
        second.sendto(p.motor_command_all('velocity', [300, -300]), server.address)
        t = _run(server, t, 0.5)  # within the timeout: ignored
        assert server.peer == first.getsockname() and server.robot.commands['MotionCommandAll'] == 0
        t = _run(server, t, 0.6)  # first silent for 1.1 s: session over
        second.sendto(p.ping(), server.address)
        _run(server, t, 0.2)
        assert server.peer == second.getsockname() and _drain(second) > 0
    finally:
        first.close(), second.close(), server.sock.close()


@pytest.mark.parametrize(
    'argv, code, text',
    [
        (['--port', '70000'], 2, 'outside 0…65535'),
        (['--command-timeout', '-1'], 2, 'positive, finite'),
        (['--command-timeout', 'nan'], 2, 'positive, finite'),
        (['--peer', 'nohostport'], 2, 'HOST:PORT'),
        (['--config', '/nonexistent/x80sv.yaml'], 2, 'not found'),
        (['--config', 'NOT_YAML'], 2, 'not valid YAML'),
        (['--config', 'LIST'], 2, 'not a robot parameter file'),
        (['--config', 'SHAPE'], 2, 'not a robot parameter file'),
        (['--config', 'BINARY'], 2, 'not a text'),
    ],
)
def test_cli_bad_arguments_and_config_files_give_one_line(tmp_path, argv, code, text):
    files = {'NOT_YAML': 'robot: [1,\n', 'LIST': '- 1\n- 2\n', 'SHAPE': 'x:\n  ros__parameters: [1]\n'}
    argv = list(argv)
    if argv[-1] in files or argv[-1] == 'BINARY':
        path = tmp_path / 'config.yaml'
        path.write_bytes(b'\xff\xfe\x00robot' if argv[-1] == 'BINARY' else files[argv[-1]].encode())
        argv[-1] = str(path)
    run = subprocess.run(
        [sys.executable, '-m', 'x80sv_driver.emulator', '--port', '0', *argv],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert run.returncode == code, run.stderr
    errors = [line for line in run.stderr.splitlines() if 'error' in line]
    assert len(errors) == 1 and text in errors[0] and 'Traceback' not in run.stderr


def test_impairment_options_are_the_shared_ones():
    """The same option names and meanings as ardrone_emulator (robot_common.impairment)."""
    from robot_common.impairment import OPTION_NAMES, Impairment, impairments_from_args
    from x80sv_driver.emulator import build_parser

    parser = build_parser()
    for option in OPTION_NAMES:
        parser.parse_args([option, '0.01' if 'delay' in option or 'jitter' in option else '0.5'])
    commands, stream = impairments_from_args(
        parser.parse_args(['--loss', '0.2', '--delay', '0.02', '--rx-loss', '0.1', '--command-delay', '0.05'])
    )
    assert stream == Impairment(loss=0.2, delay=0.02) and commands == Impairment(loss=0.1, delay=0.05)

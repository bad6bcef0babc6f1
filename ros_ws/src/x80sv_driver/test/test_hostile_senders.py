"""Hostile senders on loopback (issue 16, items 3 and 4): a stranger at 127.0.0.9 floods the driver's
link socket, then the emulator's port, at up to 10⁵ datagrams/s for 5 s while the emulator streams
to the driver. The driver's rate of decoded motor packets during the flood must stay ≥ 90 % of its
undisturbed rate measured just before in the same test, and no foreign datagram may have any
effect: not on odometry, not on the wheels, not on where the emulator streams.

Real time, real sockets: the emulator runs as its own process, the flood comes from another one
(bounded in count and time), the driver core is polled here at 100 Hz.
"""

import math
import re
import subprocess
import sys
import textwrap
import time

import pytest

from robot_common.robot_config import load_robot_config
from x80sv_driver import protocol as p
from x80sv_driver.driver import DriverSettings, X80Driver
from x80sv_driver.link import RobotLink
from x80sv_driver.sensor_packets import MotorSensorData

pytestmark = pytest.mark.slow

STRANGER = '127.0.0.9'
FLOOD_SECONDS = 5.0
FLOOD_RATE = 100_000  # datagrams/s at most
BASELINE_SECONDS = 3.0

# the flooder: a bounded loop, paced to FLOOD_RATE, reports how many datagrams it sent and how
# many it received back (a hijacked emulator would stream to it)
FLOODER = textwrap.dedent('''
    import socket, sys, time
    target = (sys.argv[1], int(sys.argv[2])); seconds = float(sys.argv[3]); rate = float(sys.argv[4])
    payloads = [bytes.fromhex(h) for h in sys.argv[5:]]
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(('{stranger}', 0)); sock.setblocking(False)
    print('flooding', flush=True)
    start = time.monotonic(); sent = received = errors = 0; k = len(payloads)
    while True:
        now = time.monotonic()
        if now - start >= seconds or sent >= rate * seconds:
            break
        if sent > (now - start) * rate:
            time.sleep(0.001); continue
        for i in range(200):
            try:
                sock.sendto(payloads[(sent + i) % k], target)
            except OSError:
                errors += 1
        sent += 200
        try:
            while True:
                sock.recvfrom(4096); received += 1
        except OSError:
            pass
    elapsed = time.monotonic() - start
    print(f'sent {{sent}} in {{elapsed:.3f}} s received {{received}} errors {{errors}}', flush=True)
''').format(stranger=STRANGER)


@pytest.fixture
def robot_and_driver():
    emulator = subprocess.Popen(
        [sys.executable, '-m', 'x80sv_driver.emulator', '--port', '0', '--rate', '20', '--no-sensor-noise'],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        line = emulator.stdout.readline()
        port = int(re.search(r'ready on 127\.0\.0\.1:(\d+)', line).group(1))
        link = RobotLink('127.0.0.1', port)
        driver = X80Driver(load_robot_config(), link, DriverSettings())
        yield emulator, port, driver
        driver.shutdown()
    finally:
        emulator.terminate()
        emulator.wait(10)


def pump(driver, seconds: float, poses: list) -> int:
    """Poll the driver at 100 Hz for ``seconds``; returns the motor packets decoded meanwhile."""
    before = driver.stats['motor_packets']
    end = time.monotonic() + seconds
    while (now := time.monotonic()) < end:
        update = driver.update(now)
        if update.odometry is not None:
            poses.append(update.odometry)
        time.sleep(max(0.0, 0.01 - (time.monotonic() - now)))
    return driver.stats['motor_packets'] - before


def flood_and_measure(driver, target_port: int, payloads, poses) -> tuple:
    """(undisturbed motor rate, rate during the flood, flooder report)."""
    deadline = time.monotonic() + 10
    while not driver.link.up:
        assert time.monotonic() < deadline, 'link did not come up'
        pump(driver, 0.1, poses)
    pump(driver, 0.5, poses)
    baseline = pump(driver, BASELINE_SECONDS, poses) / BASELINE_SECONDS
    flooder = subprocess.Popen(
        [
            sys.executable,
            '-c',
            FLOODER,
            '127.0.0.1',
            str(target_port),
            str(FLOOD_SECONDS),
            str(FLOOD_RATE),
            *[x.hex() for x in payloads],
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    assert flooder.stdout.readline().strip() == 'flooding'
    started = time.monotonic()
    count = pump(driver, FLOOD_SECONDS, poses)
    during = count / (time.monotonic() - started)
    report = flooder.communicate(timeout=30)[0]
    match = re.search(r'sent (\d+) in ([\d.]+) s received (\d+)', report)
    assert match, report
    sent, elapsed, received = int(match.group(1)), float(match.group(2)), int(match.group(3))
    print(
        f'motor packets: undisturbed {baseline:.1f}/s, during a flood of {sent / elapsed:.0f} datagrams/s '
        f'{during:.1f}/s ({during / baseline:.1%})'
    )
    # meaningful only if the flood dwarfs the robot's 60 datagrams/s; the floor is far below what
    # even a loaded machine sends (37,000-65,000/s measured on 2 busy cores), not a speed test
    assert sent >= 50_000, f'the flood sent only {sent} datagrams'
    return baseline, during, sent / elapsed, received


def assert_never_moved(poses):
    assert poses, 'no odometry at all'
    for odom in poses:
        assert all(math.isfinite(v) for v in (odom.x, odom.y, odom.yaw, odom.v, odom.omega))
        assert math.hypot(odom.x, odom.y) < 1e-9 and odom.v == 0.0


def fake_robot_packets() -> list:
    """CRC-valid robot packets a stranger could forge: wild encoder jumps, an ACK request."""
    return [
        MotorSensorData(encoder_position=(16000, 9000), encoder_speed=(900, 900)).encode(),
        MotorSensorData(encoder_position=(123, 32000), encoder_speed=(65535, 1)).encode(),
        p.system_packet(p.SystemCode.PING, rid=p.RID_HOST),
        b'\x5e\x02' * 200,
    ]


def test_a_flood_at_the_driver_neither_starves_nor_moves_it(robot_and_driver):
    emulator, port, driver = robot_and_driver
    poses = []
    driver.link.poll(time.monotonic())  # open the link socket: its port is the target
    target = driver.link.sock.getsockname()[1]
    baseline, during, rate, _ = flood_and_measure(driver, target, fake_robot_packets(), poses)
    assert baseline > 10
    assert during >= 0.9 * baseline
    assert_never_moved(poses)
    stats, decoder = driver.link.stats, driver.link.decoder
    assert driver.link.sock.getsockname()[1] == target  # no reconnection happened
    assert stats['link_lost'] == 0 and stats['foreign_datagrams'] == 0
    assert decoder.counters['garbage_bytes'] == 0 and driver.odometry.rejected == 0
    assert driver.system_packets[p.SystemCode.PING] == 0  # the forged pings never arrived


def test_a_flood_at_the_emulator_neither_drives_it_nor_steals_its_stream(robot_and_driver):
    emulator, port, driver = robot_and_driver
    poses = []
    hostile = [
        p.motor_command_all('velocity', [300, -300]),
        p.ping(),
        p.stream_request(127, 0),
        p.enable_channel(0, True),
        p.motor_command_all('pwm', [32767, 0]),
        b'\x5e\x02\x01' * 300,
    ]
    baseline, during, rate, received = flood_and_measure(driver, port, hostile, poses)
    assert during >= 0.9 * baseline
    assert received == 0  # no stream went to the stranger
    assert_never_moved(poses)  # the wheels never turned
    assert driver.link.stats['link_lost'] == 0
    emulator.terminate()
    output = emulator.communicate(timeout=10)[0]
    assert f'host {STRANGER}' not in output

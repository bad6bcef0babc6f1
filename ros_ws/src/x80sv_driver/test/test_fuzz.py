"""Seeded fuzzing in CI, bounded to a few seconds (issue 16, "defences that stay"); the million-input
run is ``benchmarks/fuzz_codec.py``.

* the PMS5005 framer and typed decoders: mutated frame streams (benchmarks/fuzz_codec.py's
  generator) give only frames that re-verify with the shift-register CRC oracle;
* the driver pipeline (framer → typed decoders → odometry, ranges, power): structured robot
  packets whose encoder counters jump and whose speeds are wild, CRC-valid packets with mutated
  DATA/DID, junk. Only finite, physically plausible values may come out, and nothing raises.
"""

import importlib.util
import math
import random
import time
from pathlib import Path

from robot_common.robot_config import load_robot_config
from x80sv_driver import protocol as p
from x80sv_driver.driver import DriverSettings, X80Driver
from x80sv_driver.link import RobotLink
from x80sv_driver.odometry import JUMP_GRACE, QUANTISATION, SPEED_MARGIN
from x80sv_driver.robot_emulator import EmulatedPMS5005
from x80sv_driver.sensor_packets import MotorSensorData

BENCHMARKS = Path(__file__).resolve().parents[1] / 'benchmarks'
BUDGET_S = 2.0


def _fuzz_codec():
    spec = importlib.util.spec_from_file_location('fuzz_codec', BENCHMARKS / 'fuzz_codec.py')
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_framer_and_decoders_fuzz(capsys):
    fuzz = _fuzz_codec()
    assert fuzz.main(['--inputs', '4000', '--seed', '16']) == 0
    out = capsys.readouterr().out
    assert 'findings: 0' in out


class FeedLink(RobotLink):
    """A RobotLink whose datagrams come from the test, not from a socket (nothing is sent)."""

    def __init__(self, clock):
        super().__init__('127.0.0.1', 9, clock=clock)
        self.inbox = []

    def open(self, now=None):
        self.sock = object()  # never used: _read and send are replaced
        self.decoder.reset()
        self.stats.count('handshakes')

    def _close_socket(self):
        self.sock = None

    def send(self, frame, now=None):
        self.stats.count('datagrams_out')
        self.last_tx = self.clock() if now is None else now
        return True

    def _read(self, now):
        packets = []
        for datagram in self.inbox:
            self.stats.count('datagrams_in')
            packets += self.decoder.feed(datagram)
        self.inbox.clear()
        return packets


def _mutated(rng: random.Random, frame: bytes) -> bytes:
    data = bytearray(frame[6:-3])
    for _ in range(rng.randint(1, 4)):
        if data:
            data[rng.randrange(len(data))] = rng.randrange(256)
    if rng.random() < 0.2:
        data = data[: rng.randrange(len(data) + 1)]
    did = frame[4] if rng.random() < 0.8 else rng.choice((123, 124, 125, 255, rng.randrange(256)))
    return p.encode_frame(did, bytes(data), rid=p.RID_HOST)


def test_driver_pipeline_fuzz_gives_only_finite_plausible_values():
    config = load_robot_config()
    rng = random.Random(1616)
    clock = [0.0]
    link = FeedLink(lambda: clock[0])
    driver = X80Driver(config, link, DriverSettings(send_setup=False))
    from quad_sim.ground_sim import GroundRobotSim

    robot = EmulatedPMS5005(GroundRobotSim(config=config, sensor_noise=True, seed=3, step=0.002))
    robot.receive(p.motor_command_all('velocity', [400, -300]))
    max_counts = config.max_wheel_angular_speed * config.encoder_counts_per_rev / (2 * math.pi)
    max_v = SPEED_MARGIN * config.max_wheel_speed + 1e-6
    specs = {s.frame_id: s for s in config.sensors}
    last = None
    inputs = odometry_out = 0
    start = time.perf_counter()
    while time.perf_counter() - start < BUDGET_S or inputs < 500:
        inputs += 1
        dt = rng.choice((0.05, 0.05, 0.05, 0.0, 0.001, 0.3))  # bunched and late datagrams too
        robot.step(dt)
        clock[0] += dt
        frames = robot.stream_packets()
        roll = rng.random()
        if roll < 0.15:  # a counter jump, CRC-valid
            frames.append(
                MotorSensorData(
                    encoder_position=(rng.randrange(32768), rng.randrange(32768)),
                    encoder_speed=(rng.randrange(65536), rng.randrange(65536)),
                    direction=rng.randrange(256),
                ).encode()
            )
        elif roll < 0.35:  # mutated DATA / DID, CRC-valid
            frames = [_mutated(rng, f) for f in frames]
        elif roll < 0.40:
            frames.append(bytes(rng.randrange(256) for _ in range(rng.randint(1, 80))))
        rng.shuffle(frames)
        link.inbox += frames
        update = driver.update(clock[0])
        odom = update.odometry
        if odom is not None:
            odometry_out += 1
            values = (odom.x, odom.y, odom.yaw, odom.v, odom.omega, *odom.wheel_angles, *odom.wheel_speeds)
            assert all(math.isfinite(v) for v in values), odom
            assert abs(odom.v) <= max_v and -math.pi <= odom.yaw < math.pi + 1e-12
            if last is not None:
                t0, previous = last
                travel = (
                    config.max_wheel_speed * (clock[0] - t0 + JUMP_GRACE)
                    + QUANTISATION * 2 * math.pi * config.wheel_radius / config.encoder_counts_per_rev
                )
                assert math.hypot(odom.x - previous.x, odom.y - previous.y) <= travel + 1e-9
            last = (clock[0], odom)
        for reading in update.ranges:
            # REP 117: a value in [min, max], +inf (no return), -inf (too close) or nan (invalid A/D)
            spec = specs[reading.frame_id]
            r = reading.range
            assert math.isinf(r) or math.isnan(r) or spec.min_range <= r <= spec.max_range, reading
        if update.power is not None:
            pw = update.power
            assert all(
                math.isfinite(v)
                for v in (
                    pw.motor_voltage,
                    pw.board_voltage,
                    pw.servo_voltage,
                    pw.ambient_temperature,
                    *pw.motor_currents,
                    *pw.driver_temperatures,
                )
            )
    diag = driver.diagnostics(clock[0])[2]
    assert diag['encoder_jumps_rejected'] > 0 and diag['undecodable_packets'] > 0
    assert odometry_out > inputs / 3 and max_counts > 0
    # the pose is still the robot's: the rejected jumps left no trace
    true_x, true_y, _ = robot.sim.pose
    assert math.hypot(last[1].x - true_x, last[1].y - true_y) < 0.5

"""Driver core ⇄ emulator over loopback UDP in simulated time (no ROS): motion, odometry, ranges,
link loss and reconnection, watchdog, packet loss, corrupted bytes."""

import math
from pathlib import Path

import pytest

from quad_sim.unicycle import integrate_unicycle
from x80sv_driver import protocol as p
from x80sv_driver.loopback import LockstepRig

WORLD = str(Path(__file__).resolve().parents[1] / 'worlds' / 'box_arena.yaml')


@pytest.fixture
def rig_factory():
    rigs = []

    def make(*emulator_args, **kwargs):
        rig = LockstepRig(emulator_args, **kwargs)
        rigs.append(rig)
        return rig

    yield make
    for rig in rigs:
        rig.close()


def drive(rig, v, omega, duration, period=0.1, truth=None):
    """Publish-like: a fresh twist every ``period`` for ``duration`` s; returns all updates.

    ``truth``: a list that receives (t, true pose) of every step."""
    out = []
    for _ in range(int(round(duration / period))):
        rig.driver.handle_twist(v, omega, rig.t)
        for _ in range(int(round(period / 0.01))):
            out += rig.run(0.01)
            if truth is not None:
                truth.append((rig.t, rig.robot.sim.pose))
    return out


def last_odometry(updates):
    return [u.odometry for _, u in updates if u.odometry is not None][-1]


def test_link_comes_up_and_setup_configures_wheel_channels(rig_factory):
    rig = rig_factory('--strict-modes')
    rig.run(0.3)
    assert rig.link.up
    robot = rig.robot
    for ch in (0, 1):
        assert robot.channels[ch].mode == p.ControlMode.VELOCITY
        assert robot.channels[ch].usage == p.SensorUsage.ENCODER
        assert robot.channels[ch].pid['velocity'] == {1: 15, 2: 0, 3: 0}
        assert robot.channels[ch].enabled
    assert robot.protocol_errors == {}


def test_straight_drive_matches_commanded_speed_and_odometry(rig_factory):
    rig = rig_factory('--strict-modes', '--no-sensor-noise')
    rig.run(0.3)
    assert rig.driver.handle_twist(0.2, 0.0, rig.t)
    # the spec's example (§6.4): 0.2 m/s → ±283 pulses/s, opposite signs on the mirrored motors
    assert rig.driver.target == (283, -283)
    updates = drive(rig, 0.2, 0.0, 3.0)
    odom = last_odometry(updates)
    x, y, yaw = rig.robot.sim.pose
    assert x == pytest.approx(0.2 * 3.0 - 0.2**2 / (2 * rig.config.max_wheel_acceleration), abs=0.03)
    assert (odom.x, odom.y, odom.yaw) == pytest.approx((x, y, yaw), abs=0.01)
    assert odom.v == pytest.approx(0.2, abs=0.01) and odom.omega == pytest.approx(0.0, abs=0.02)
    assert odom.wheel_speeds[0] == pytest.approx(0.2 / rig.config.wheel_radius, rel=0.03)


def test_arc_follows_the_unicycle_model(rig_factory):
    rig = rig_factory('--no-sensor-noise')
    rig.run(0.3)
    v, omega = 0.15, 0.6
    t0 = rig.t
    drive(rig, v, omega, 4.0)
    rig.driver.handle_twist(v, omega, rig.t)
    odom = last_odometry(rig.run(0.05))
    # ideal unicycle over the same time, minus the acceleration transient (~0.1 s)
    ideal = integrate_unicycle((0.0, 0.0, 0.0), v, omega, rig.t - t0 - 0.1)
    assert odom.x == pytest.approx(ideal[0], abs=0.05)
    assert odom.y == pytest.approx(ideal[1], abs=0.05)
    assert odom.yaw == pytest.approx(ideal[2], abs=0.06)
    assert odom.omega == pytest.approx(omega, abs=0.05)


def test_limits_clamp_commands(rig_factory):
    rig = rig_factory()
    drv = rig.driver
    assert drv.wheel_pulses(10.0, 0.0) == drv.wheel_pulses(0.5, 0.0) == (708, -708)  # max_linear_speed
    assert drv.wheel_pulses(0.0, -9.0) == drv.wheel_pulses(0.0, -2.5)  # max_angular_speed
    left, right = drv.wheel_pulses(0.0, 1.0)  # turning left in place: both motors reverse
    assert left == right < 0
    assert not drv.handle_twist(math.nan, 0.0, 0.0) and drv.stats['invalid_commands'] == 1


def collect_ranges(updates):
    ranges = {}
    for _, u in updates:
        ranges.update({r.frame_id: r for r in u.ranges})
    return ranges


def test_ranges_reflect_the_world(rig_factory):
    # facing +x from (0.3, 0): the obstacle face at x = 1.0 is ahead, walls at ±2 m
    rig = rig_factory('--world', WORLD, '--start', '0.3,0,0', '--no-sensor-noise')
    ranges = collect_ranges(rig.run(0.5))
    assert set(ranges) == {f'ir_{i}_link' for i in range(7)} | {f'sonar_{i}_link' for i in range(3)}
    truth = rig.robot.sim.range_readings()
    for frame, reading in ranges.items():
        tol = 0.006 if reading.radiation_type == 'ultrasound' else 0.003
        if math.isinf(truth[frame]):
            assert reading.range == truth[frame], frame
        else:
            assert reading.range == pytest.approx(truth[frame], abs=tol), frame
    sonar_1 = rig.config.sensor('sonar_1_link')
    assert ranges['sonar_1_link'].range == pytest.approx(1.0 - 0.3 - sonar_1.x, abs=0.006)
    assert 0.5 < ranges['ir_1_link'].range < 0.55  # front IR sees the obstacle
    assert ranges['ir_5_link'].range == math.inf  # rear IR: wall 2.1 m away > 0.8 m
    assert ranges['ir_1_link'].radiation_type == 'infrared'


def test_battery_and_temperatures(rig_factory):
    rig = rig_factory()
    power = [u.power for _, u in rig.run(0.3) if u.power is not None][-1]
    assert power.motor_voltage == pytest.approx(20.0, abs=0.01)
    assert power.board_voltage == pytest.approx(8.0, abs=0.01)
    assert power.ambient_temperature == pytest.approx(21.4, abs=0.05)
    assert power.driver_temperatures[0] == pytest.approx(55.0, abs=0.1)
    diag = rig.driver.diagnostics()[2]
    assert diag['board_voltage_v'] == 8.0 and diag['driver_temperature_c'] == '55.0,55.0'
    assert diag['motor_current_a'] == '0.10,0.10'  # the emulator's idle current


def test_watchdog_stops_the_wheels_when_commands_go_stale(rig_factory):
    rig = rig_factory('--no-sensor-noise')
    rig.run(0.3)
    rig.driver.handle_twist(0.3, 0.0, rig.t)
    t_cmd = rig.t
    updates = rig.run(1.5)
    assert rig.driver.stats['watchdog_trips'] == 1 and rig.driver.target == (0, 0)
    stopped = [t for t, u in updates if u.odometry is not None and abs(u.odometry.v) < 1e-6 and t > t_cmd + 0.1]
    # the stop command leaves at cmd_vel_timeout; the wheels need v/a_max = 0.15 s to stop
    assert stopped and stopped[0] - t_cmd < 0.5 + 0.15 + 0.1
    assert rig.robot.sim.wheel_speeds == (0.0, 0.0)


def test_link_loss_is_detected_and_the_driver_reconnects(rig_factory):
    rig = rig_factory()
    rig.run(0.5)
    assert rig.link.up
    rig.kill_emulator()
    t_kill = rig.t
    downs = []
    for t, u in rig.run(3.0):
        if 'down' in u.events:
            downs.append(t)
    assert downs and downs[0] - t_kill <= 2.0 + 0.1  # 2 s link timeout
    assert rig.driver.diagnostics()[0] == 'ERROR'
    handshakes = rig.link.stats['handshakes']
    rig.run(2.0)
    assert rig.link.stats['handshakes'] > handshakes  # reconnection attempts with back-off
    rig.restart_emulator()
    t_back = rig.t
    ups = [t for t, u in rig.run(1.0) if 'up' in u.events]
    assert ups and ups[0] - t_back < 0.3
    assert rig.link.up and rig.driver.diagnostics()[0] == 'OK'
    # the restarted robot's encoders start at 0 again: odometry must not jump
    before = rig.driver.odometry.pose
    rig.run(0.5)
    assert rig.driver.odometry.pose == pytest.approx(before, abs=1e-9)


def test_reconnection_backs_off_exponentially(rig_factory):
    rig = rig_factory(link_kwargs={'backoff_initial': 0.5, 'backoff_max': 4.0})
    rig.run(0.3)
    rig.kill_emulator()
    attempts = []
    last = rig.link.stats['handshakes']
    for _ in range(1200):
        rig.run(0.01)
        if rig.link.stats['handshakes'] != last:
            attempts.append(rig.t)
            last = rig.link.stats['handshakes']
    assert attempts[0] == pytest.approx(0.3 + 2.0, abs=0.02)  # first attempt at link loss
    gaps = [b - a for a, b in zip(attempts, attempts[1:])]
    assert gaps[:4] == pytest.approx([0.5, 1.0, 2.0, 4.0], abs=0.011)
    assert all(g == pytest.approx(4.0, abs=0.011) for g in gaps[4:])


def test_twenty_percent_loss_keeps_odometry_consistent(rig_factory):
    rig = rig_factory('--loss', '0.2', '--seed', '5', '--no-sensor-noise')
    rig.run(0.5)
    poses = []
    # 6 s at 0.45 m/s: 30 wheel revolutions, so the 15-bit registers wrap (32768 / 756 = 43 rev)
    # only with the robot's motor sign applied to a register starting at 0 → wraps at once
    truth = []
    updates = drive(rig, 0.45, 0.4, 6.0, truth=truth)
    poses = [(t, u.odometry) for t, u in updates if u.odometry is not None]
    true_at = dict(truth)
    lost = rig.server.out.stats.lost
    assert lost > 0.15 * rig.server.out.stats.submitted
    # no jumps: between received motor packets the pose moves at most v_max · Δt (+ quantisation)
    for (t0, a), (t1, b) in zip(poses, poses[1:]):
        assert math.hypot(b.x - a.x, b.y - a.y) <= 0.5 * (t1 - t0) + 0.005
    assert rig.robot.encoder_registers()[1] > 16384  # the right register wrapped below 0
    # and the pose agrees with the robot's true pose at every received packet
    for t, odom in poses:
        x, y, yaw = true_at[t]
        assert math.hypot(odom.x - x, odom.y - y) < 0.01, t
        assert abs(math.remainder(odom.yaw - yaw, 2 * math.pi)) < 0.02, t
    assert len(poses) < 0.85 * 6.0 * 20  # packets really were lost


def test_corrupted_datagrams_are_counted_not_fatal(rig_factory):
    rig = rig_factory('--corrupt', '0.3', '--seed', '2')
    rig.run(2.0)
    diag = rig.driver.diagnostics()[2]
    assert rig.link.up
    assert diag['crc_errors'] + diag['etx_errors'] + diag['length_errors'] > 0
    assert diag['packets_ok'] > 80


def test_duplicates_and_reordering_do_not_break_the_link(rig_factory):
    rig = rig_factory('--duplicate', '0.2', '--reorder', '0.2', '--delay', '0.02', '--jitter', '0.01')
    rig.run(0.3)
    odom = last_odometry(drive(rig, 0.2, 0.0, 0.8))
    assert rig.link.up and odom.x == pytest.approx(rig.robot.sim.pose[0], abs=0.03)


def test_emulator_answers_ping_and_ignores_ack():
    from quad_sim.ground_sim import GroundRobotSim
    from x80sv_driver.robot_emulator import EmulatedPMS5005

    robot = EmulatedPMS5005(GroundRobotSim())
    assert robot.receive(p.ping()) == [p.ack(rid=p.RID_HOST)]
    assert robot.receive(p.ack()) == []
    robot.receive(p.stream_request(p.DID.ALL_SENSOR, 2))
    assert len(robot.stream_packets()) == 3 and len(robot.stream_packets()) == 3
    assert robot.stream_packets() == []
    robot.receive(p.stream_request(p.DID.MOTOR_SENSOR))
    assert [f[4] for f in robot.stream_packets()] == [p.DID.MOTOR_SENSOR]
    robot.receive(b'junk' + p.encode_frame(p.DID.MOTOR_VELOCITY_ALL, bytes(3)))
    assert robot.protocol_errors == {'garbage_bytes': 4, 'malformed_did_27': 1}


def test_shutdown_stops_wheels_suspends_channels_and_streams(rig_factory):
    rig = rig_factory('--no-sensor-noise')
    rig.run(0.3)
    rig.driver.handle_twist(0.3, 0.0, rig.t)
    rig.run(0.2)
    rig.driver.shutdown()
    rig.server.service(rig.t + 0.01)
    robot = rig.robot
    assert [robot.channels[c].target for c in (0, 1)] == [0, 0]
    assert not robot.channels[0].enabled and not robot.channels[1].enabled
    assert all(s.remaining == 0 for s in robot.streams.values())
    assert robot.protocol_errors == {}


# ---------------------------------------------------------------- data integrity (issue 16, items 5 and 6)
def _inject(rig, frame: bytes):
    """A datagram from the robot's address (the emulator's own, connected socket)."""
    rig.server.sock.send(frame)


def _motor_frame_like(rig, jump=(0, 0), speeds=None):
    """The robot's current motor packet with ``jump`` counts added to the left/right registers."""
    from x80sv_driver.sensor_packets import MotorSensorData
    from x80sv_driver.framing import StreamDecoder

    packet = MotorSensorData.parse(StreamDecoder().feed(rig.robot.motor_packet())[0].data)
    registers = list(packet.encoder_position)
    for channel, d in zip((rig.config.left_motor_channel, rig.config.right_motor_channel), jump):
        registers[channel] = (registers[channel] + d) % rig.config.encoder_wrap
    fields = dict(
        potentiometer=packet.potentiometer,
        current=packet.current,
        encoder_position=tuple(registers),
        encoder_speed=speeds or packet.encoder_speed,
        direction=packet.direction,
    )
    return MotorSensorData(**fields).encode()


def test_a_crc_valid_encoder_jump_is_rejected_and_odometry_resynchronises(rig_factory):
    """Before: one +16,000-count packet (11 m in 50 ms) moved the pose for ever."""
    rig = rig_factory('--no-sensor-noise')
    rig.run(0.3)
    drive(rig, 0.3, 0.0, 1.0)
    _inject(rig, _motor_frame_like(rig, jump=(16000, -16000)))
    _inject(rig, _motor_frame_like(rig, speeds=(60000, 60000)))  # impossible speed
    updates = drive(rig, 0.3, 0.0, 1.0)
    poses = [u.odometry for _, u in updates if u.odometry is not None]
    for a, b in zip(poses, poses[1:]):
        assert math.hypot(b.x - a.x, b.y - a.y) < 0.05 and abs(b.v) < 1.0
    x, y, yaw = rig.robot.sim.pose
    assert (poses[-1].x, poses[-1].y) == pytest.approx((x, y), abs=0.02)  # < one stream period of travel
    diag = rig.driver.diagnostics()[2]
    assert diag['encoder_jumps_rejected'] == 2 and diag['odometry_resyncs'] == 0


def test_registers_that_really_moved_are_re_anchored_without_moving_the_pose():
    from robot_common.robot_config import load_robot_config
    from x80sv_driver.odometry import WheelOdometry
    from x80sv_driver.sensor_packets import MotorSensorData

    config = load_robot_config()
    odom = WheelOdometry(config)

    def at(left, right):
        return MotorSensorData(encoder_position=(left % 32768, right % 32768))

    assert odom.update(at(0, 0), 0.0) is not None
    assert odom.update(at(50, -50), 0.05).x > 0  # 50 counts in 50 ms: plausible
    x = odom.pose[0]
    assert odom.update(at(9000, -9000), 0.10) is None  # the board reset to another count
    state = odom.update(at(9040, -9040), 0.15)  # consistent with the new count
    assert state is not None and odom.resyncs == 1 and odom.rejected == 1
    assert state.x == pytest.approx(x + 40 * 2 * math.pi / config.encoder_counts_per_rev * config.wheel_radius)
    # a long gap allows proportionally more travel: 1400 counts in 1 s at 1415 counts/s top speed
    assert odom.update(at(10440, -10440), 1.15) is not None and odom.rejected == 1


def test_crc_valid_undecodable_packets_have_their_own_counter(rig_factory):
    """Before: a motor-DID frame of the wrong length was in no counter and inflated motor_packets."""
    rig = rig_factory()
    rig.run(0.5)
    before = rig.driver.diagnostics()[2]
    for _ in range(5):
        _inject(rig, p.encode_frame(p.DID.MOTOR_SENSOR, bytes(7), rid=p.RID_HOST))
        _inject(rig, p.encode_frame(0x99, bytes(3), rid=p.RID_HOST))
    rig.run(0.01)
    after = rig.driver.diagnostics()[2]
    assert after['undecodable_packets'] - before['undecodable_packets'] == 10
    assert after['motor_packets'] - before['motor_packets'] <= 1  # only the robot's own, if one was due
    assert rig.driver.undecodable_dids == {p.DID.MOTOR_SENSOR: 5, 0x99: 5}  # tallied by DID
    assert rig.link.up


def test_diagnostics_show_every_driver_decoder_and_link_counter(rig_factory):
    from x80sv_driver.driver import DECODER_DIAGNOSTICS, LINK_DIAGNOSTICS

    rig = rig_factory()
    rig.run(0.3)
    diag = rig.driver.diagnostics()[2]
    assert diag | rig.driver.stats.snapshot() == diag  # every counter, with its value
    assert all(diag[key] == rig.link.decoder.counters[reason] for key, reason in DECODER_DIAGNOSTICS.items())
    assert all(diag[key] == rig.link.stats[name] for key, name in LINK_DIAGNOSTICS.items())
    assert diag['handshakes'] >= 1 and diag['motor_packets'] > 0 and diag['crc_errors'] == 0
    assert set(DECODER_DIAGNOSTICS) == {'crc_errors', 'etx_errors', 'length_errors', 'rid_errors', 'garbage_bytes'}


def test_a_driver_reconnecting_from_a_new_port_is_served_once_the_old_session_is_silent(rig_factory):
    """One session at a time: the emulator ignores the driver's new socket until the old one has
    been silent for --session-timeout, then serves it (the link recovers by itself)."""
    rig = rig_factory('--session-timeout', '1.0')
    rig.run(0.5)
    old = rig.link.sock.getsockname()
    rig.link.state = rig.link.state.__class__.DOWN
    rig.link.open(rig.t)  # what the link does after a link loss
    assert rig.link.sock.getsockname() != old
    rig.run(0.8)
    assert rig.server.peer == old  # still the old session
    rig.run(2.0)
    assert rig.server.peer == rig.link.sock.getsockname() and rig.link.up
    assert rig.link.stats['link_up'] >= 2


@pytest.mark.parametrize('argv,lag', [((), 0.0), (('--command-delay', '0.25'), 0.25), (('--rx-loss', '1'), None)])
def test_the_command_direction_has_its_own_impairment(rig_factory, argv, lag):
    """The host→robot datagrams go through the emulator's command queue (the same options as
    ardrone_emulator): a 0.25 s command delay makes the wheel target arrive 0.25 s after the
    twist; with total command loss (``--rx-loss``, the old name of ``--command-loss``) no
    command reaches the wheels."""
    rig = rig_factory(*argv)
    rig.run(1.0)
    t0 = rig.t
    rig.driver.handle_twist(0.2, 0.0, rig.t)
    while rig.robot.channels[0].target != 283 * rig.config.left_motor_sign and rig.t < t0 + 1.0:
        rig.run(0.01)
    if lag is None:
        assert rig.t >= t0 + 1.0 and rig.robot.sim.pose == (0.0, 0.0, 0.0)
        assert rig.server.inbound.stats.lost == rig.server.inbound.stats.submitted > 10
        return
    assert rig.link.up and rig.t - t0 == pytest.approx(lag + 0.01, abs=0.011)

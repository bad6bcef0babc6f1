"""The emulated PMS5005 wheel loop: DC-motor model, velocity/position PID with the host's gains,
saturation and anti-windup, PWM mode, suspend/resume, board rate (x80sv_driver.wheel_servo)."""

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from quad_sim.ground_sim import GroundRobotSim
from robot_common.robot_config import load_robot_config
from quad_sim.world import World
from x80sv_driver import protocol as p
from x80sv_driver import wheel_servo as ws
from x80sv_driver.driver import DriverSettings
from x80sv_driver.loopback import LockstepRig
from x80sv_driver.robot_emulator import EmulatedPMS5005
from x80sv_driver.servo_response import make_robot, record, velocity_step

CONFIG = load_robot_config()
N = CONFIG.encoder_counts_per_rev
NO_LOAD_PULSES = CONFIG.max_wheel_angular_speed * N / (2 * math.pi)  # 1415 pulses/s
PULSES = N / (2 * math.pi)


def left_pulses(robot) -> float:
    return robot.sim.wheel_speeds[0] * PULSES * CONFIG.left_motor_sign


# ---------------------------------------------------------------- motor model
def test_motor_is_first_order_with_no_load_speed_from_the_robot_config():
    motor = ws.MotorModel(no_load_speed=CONFIG.max_wheel_angular_speed)
    assert motor.steady_speed(1.0) == pytest.approx(CONFIG.max_wheel_speed / CONFIG.wheel_radius)
    speed, h = 0.0, 0.001
    for _ in range(int(round(ws.MOTOR_TIME_CONSTANT / h))):
        speed = motor.next_speed(speed, 0.5, h)
    assert speed == pytest.approx(0.5 * motor.no_load_speed * (1 - math.exp(-1)), rel=1e-9)


def test_current_limit_bounds_the_acceleration_and_stiction_holds_a_wheel_at_rest():
    motor = ws.MotorModel(
        no_load_speed=CONFIG.max_wheel_angular_speed, max_acceleration=CONFIG.max_wheel_angular_acceleration
    )
    h = 0.002
    assert motor.next_speed(0.0, 1.0, h) <= CONFIG.max_wheel_angular_acceleration * h + 1e-12
    assert motor.next_speed(0.0, 0.9 * ws.BREAKAWAY_DUTY, h) == 0.0
    assert motor.next_speed(0.0, 2 * ws.BREAKAWAY_DUTY, h) > 0.0
    with pytest.raises(ValueError):
        ws.MotorModel(no_load_speed=0.0)


# ---------------------------------------------------------------- velocity mode, default gains
def test_boot_velocity_gains_are_what_the_driver_sends():
    driver_yaml = Path(__file__).resolve().parents[1] / 'config' / 'x80sv_driver.yaml'
    sent = yaml.safe_load(driver_yaml.read_text())['x80sv_driver']['ros__parameters']['velocity_pid']
    assert tuple(sent) == DriverSettings().velocity_pid == ws.DEFAULT_VELOCITY_PID
    robot = make_robot()
    assert robot.channels[0].pid['velocity'] == {1: 15, 2: 0, 3: 0}
    assert robot.channels[0].pid['position'] == {1: 50, 2: 5, 3: 0}  # the manual's factory gains


def test_step_response_with_default_gains_settles_on_the_commanded_pulses_per_second():
    step = velocity_step(378, duration=1.0)  # 0.5 rev/s; 0.2 m/s at the tyre is 283
    info = step.info()
    # the acceleration (current) limit alone needs 378 / 2828 pulses/s² = 0.13 s from 0 to 378
    assert 0.08 < info['RiseTime'] < 0.15
    assert info['Overshoot'] < 5.0
    assert info['SettlingTime'] < 0.3
    assert step.settled_within(0.001) < 0.5
    assert step.speed[-1] == pytest.approx(378, rel=1e-4)
    # encoder registers: 378 pulses in the last second of a 3 s run
    robot = step.robot
    before = robot.encoder_registers()[0]
    robot.step(1.0)
    assert (robot.encoder_registers()[0] - before) % CONFIG.encoder_wrap == pytest.approx(378, abs=1)


def test_large_step_reaches_speed_at_the_acceleration_limit_without_windup_overshoot():
    step = velocity_step(1000, duration=1.0)  # 0.71 m/s: 0.35 s at 2 m/s²
    info = step.info()
    accel_time = 1000 / (CONFIG.max_wheel_angular_acceleration * PULSES)
    assert accel_time * 0.8 < info['RiseTime'] < accel_time
    assert info['Overshoot'] < 3.0 and info['SettlingTime'] < accel_time + 0.15
    slope = np.diff(step.speed) / np.diff(step.time)
    assert slope.max() <= CONFIG.max_wheel_angular_acceleration * PULSES * 1.001


# ---------------------------------------------------------------- gains sent over the protocol
def test_lower_kp_gives_a_slower_rise_and_kd_damps_the_overshoot():
    default = velocity_step(378, duration=1.0).info()
    soft = velocity_step(378, gains=(5, 0, 0), duration=1.0).info()
    damped = velocity_step(378, gains=(15, 20, 0), duration=1.0).info()
    assert soft['RiseTime'] > 1.5 * default['RiseTime'] and soft['Overshoot'] < 0.5
    assert damped['Overshoot'] < 0.5 * default['Overshoot']


def test_single_term_pid_frames_change_the_loop_too():
    robot = make_robot()
    for term, value in ((1, 5), (2, 0), (3, 0)):  # DrRobotSDK: one pair per packet
        robot.receive(p.set_pid_term('velocity', 0, term, value))
    robot.receive(p.motor_command_all('velocity', [378, -378]))
    robot.step(0.15)
    # left (Kp 5) lags the right wheel (boot gains 15)
    assert abs(robot.sim.wheel_speeds[0]) < 0.8 * abs(robot.sim.wheel_speeds[1])


def test_zero_gains_mean_no_motion_in_velocity_mode():
    step = velocity_step(378, gains=(0, 0, 0), duration=1.0)
    assert np.all(step.speed == 0.0) and np.all(step.pwm == ws.PWM_NEUTRAL)
    assert step.robot.encoder_registers() == (0, 0)


def test_integral_gain_uses_the_ki_x100_scale():
    gains = ws.Gains.from_terms({1: 15, 2: 0, 3: 250})
    assert gains.ki == pytest.approx(2.5)
    with_ki = velocity_step(378, gains=(15, 0, 250), duration=1.0)
    without = velocity_step(378, duration=1.0)
    assert with_ki.robot.wheel_loops[0].integral > 0
    assert with_ki.info()['Overshoot'] > without.info()['Overshoot']


# ---------------------------------------------------------------- saturation and anti-windup
def test_command_above_the_no_load_speed_saturates_the_pwm_without_winding_up():
    step = velocity_step(3000, duration=2.0)
    assert step.pwm.max() == pytest.approx(ws.PWM_NEUTRAL + ws.OUTPUT_LIMIT)
    assert step.speed[-1] == pytest.approx(NO_LOAD_PULSES, rel=0.01)
    # E stops where S·Kp·E reaches the limit: no stored catch-up of (3000 − 1415) pulses/s · 2 s
    assert step.following_error.max() <= ws.OUTPUT_LIMIT / (ws.PWM_PER_COUNT * 15) + 1.0
    robot = step.robot
    robot.receive(p.motor_command_all('velocity', [300, -300]))
    after = record(robot, 1.0, 300)
    assert after.settled_within(0.02) < 0.65  # (1415 − 300) / 2828 = 0.39 s deceleration
    assert after.speed.min() > 300 * 0.95


def test_integral_does_not_wind_up_while_saturated():
    step = velocity_step(3000, gains=(15, 0, 1000), duration=2.0)
    saturated_integral = step.robot.wheel_loops[0].integral
    assert step.robot.wheel_loops[0].saturated
    # clipped from the first tick (current limit, then full PWM): ∫E never grew, where an
    # unprotected integrator would hold ∫E dt ≈ 96 pulse·s and drive the wheel past 300 for seconds
    unprotected = np.sum(step.following_error) * 0.002
    assert unprotected > 50 and saturated_integral == 0.0
    robot = step.robot
    robot.receive(p.motor_command_all('velocity', [300, -300]))
    assert record(robot, 1.0, 300).speed.min() > 300 * 0.9


def test_wheels_stalled_at_a_wall_do_not_store_a_catch_up():
    world = World.load(Path(__file__).resolve().parents[1] / 'worlds' / 'box_arena.yaml')
    robot = EmulatedPMS5005(GroundRobotSim(world, CONFIG, start=(0.3, 0.0, 0.0), sensor_noise=False, step=0.002))
    robot.receive(p.motor_command_all('velocity', [378, -378]))  # 0.27 m/s towards the obstacle face
    robot.step(3.0)  # contact after ~1.9 s
    assert robot.sim.collided and robot.sim.wheel_speeds == (0.0, 0.0)
    # the loop output is clipped at the current limit; E stays at the running lag it had at the
    # contact, 378 / (S·Kp·ω₀/16384) pulses, instead of growing by 378 pulses/s · 1.1 s = 416
    assert robot.wheel_loops[0].saturated
    running_lag = 378 / (ws.PWM_PER_COUNT * 15 * NO_LOAD_PULSES / 16384)
    assert robot.wheel_loops[0].following_error == pytest.approx(running_lag, abs=1.0)
    robot.receive(p.motor_command_all('velocity', [-378, 378]))  # back off
    back = record(robot, 1.0, -378)
    assert back.speed.max() <= 0.0  # no forward lurch
    assert back.settled_within(0.02) < 0.3 and back.speed.min() > -378 * 1.05


def test_resume_at_boot_and_watchdog_in_pwm_mode_mean_neutral():
    robot = make_robot(command_timeout=0.3)
    robot.receive(p.enable_channel(0, True))  # boot: PWM mode, no command yet
    robot.step(0.5)
    assert robot.pwm_outputs()[0] == ws.PWM_NEUTRAL and robot.sim.wheel_speeds[0] == 0.0
    robot.receive(p.motor_command_all('pwm', [ws.PWM_NEUTRAL + 8192, None]))
    robot.step(0.2)
    assert robot.sim.wheel_speeds[0] > 0
    robot.step(1.0)  # stale: the watchdog stops it
    assert robot.watchdog_stops == 1 and robot.pwm_outputs()[0] == ws.PWM_NEUTRAL
    assert robot.sim.wheel_speeds[0] == 0.0


# ---------------------------------------------------------------- PWM mode, suspend, board rate
def test_pwm_mode_is_direct_and_ignores_the_gains():
    robot = make_robot()
    robot.receive(p.set_pid('velocity', 0, 0, 0, 0))
    robot.receive(p.motor_command_all('pwm', [ws.PWM_NEUTRAL + 4096, ws.PWM_NEUTRAL - 4096]))
    run = record(robot, 1.0, 0.25 * NO_LOAD_PULSES)
    assert np.all(run.pwm == ws.PWM_NEUTRAL + 4096)
    assert run.speed[-1] == pytest.approx(0.25 * NO_LOAD_PULSES, rel=1e-4)
    # a small PWM step (inside the current limit) shows the motor's time constant
    robot.receive(p.motor_command_all('pwm', [ws.PWM_NEUTRAL + 4096 + 328, None]))
    tau = record(robot, ws.MOTOR_TIME_CONSTANT, 0.0, dt=0.001)
    rise = (tau.speed[-1] - run.speed[-1]) / (328 / 16384 * NO_LOAD_PULSES)
    assert rise == pytest.approx(1 - math.exp(-1), abs=0.02)


def test_suspend_drives_zero_and_the_wheel_comes_to_rest_resume_keeps_it_there():
    robot = make_robot()
    robot.receive(p.motor_command_all('velocity', [600, -600]))
    robot.step(1.0)
    robot.receive(p.enable_channel(0, False))
    robot.step(0.5)
    assert robot.pwm_outputs()[0] == ws.PWM_NEUTRAL and robot.sim.wheel_speeds[0] == 0.0
    assert abs(robot.sim.wheel_speeds[1]) > 0
    robot.receive(p.enable_channel(0, True))  # resume: target dropped at suspend
    robot.step(0.5)
    assert robot.sim.wheel_speeds[0] == 0.0
    robot.receive(p.motor_command('velocity', 0, 300))
    robot.step(0.5)
    assert left_pulses(robot) == pytest.approx(300, rel=0.01)


def test_untimed_position_step_reaches_the_count_with_the_position_gains():
    robot = make_robot()
    robot.receive(p.set_control_mode(0, p.ControlMode.POSITION))
    robot.receive(p.motor_command('position', 0, 300))
    run = record(robot, 1.5, 300)
    position = robot.encoder_registers()[0]
    assert position == pytest.approx(300, abs=1)
    assert robot.sim.wheel_speeds[0] == 0.0  # held by stiction, not creeping
    assert max(abs(run.speed)) <= NO_LOAD_PULSES * 1.001
    soft = make_robot()
    soft.receive(p.set_pid('position', 0, 5, 0, 0))
    soft.receive(p.set_control_mode(0, p.ControlMode.POSITION))
    soft.receive(p.motor_command('position', 0, 300))
    soft.step(0.3)
    robot_at_03 = make_robot()
    robot_at_03.receive(p.set_control_mode(0, p.ControlMode.POSITION))
    robot_at_03.receive(p.motor_command('position', 0, 300))
    robot_at_03.step(0.3)
    assert soft.encoder_registers()[0] < robot_at_03.encoder_registers()[0]


def test_pid_output_changes_only_at_the_board_rate():
    robot = make_robot(sim_step=0.0005)
    robot.receive(p.motor_command_all('velocity', [378, -378]))
    times, outputs = [], []
    for _ in range(200):
        robot.step(0.0005)
        times.append(robot.now)
        outputs.append(robot.pwm_outputs()[0])
    changes = np.nonzero(np.diff(outputs))[0]
    gaps = np.diff(np.array(times)[changes])
    assert len(changes) > 10 and gaps == pytest.approx(ws.BOARD_PERIOD, abs=1e-6)


def test_whole_count_encoder_option_limit_cycles_by_about_one_count():
    robot = make_robot(interpolate_encoder=False)
    step = velocity_step(378, duration=1.5, robot=robot)
    tail = step.speed[step.time > 1.0]
    assert tail.mean() == pytest.approx(378, rel=0.005)
    assert 0.003 * 378 < tail.max() - tail.min() < 0.03 * 378


def test_driver_velocity_pid_setting_reaches_the_emulated_loop():
    """Driver core ⇄ emulator over loopback UDP: the gains of ``DriverSettings.velocity_pid`` are
    sent at connect (§8) and shape the wheel response."""
    speeds = {}
    for gains in ((15, 0, 0), (5, 0, 0)):
        rig = LockstepRig(('--no-sensor-noise',), settings=DriverSettings(velocity_pid=gains))
        try:
            rig.run(0.3)
            assert rig.robot.channels[0].pid['velocity'] == {1: gains[0], 2: gains[1], 3: gains[2]}
            for k in range(10):  # cmd_vel at 10 Hz for 1 s
                rig.driver.handle_twist(0.2, 0.0, rig.t)
                rig.run(0.1)
                if k == 0:
                    speeds[gains] = rig.robot.sim.wheel_speeds[0] * CONFIG.wheel_radius
            assert rig.robot.sim.wheel_speeds[0] * CONFIG.wheel_radius == pytest.approx(0.2, rel=0.01)
        finally:
            rig.close()
    assert speeds[(5, 0, 0)] < 0.8 * speeds[(15, 0, 0)]

"""Onboard flight controller: the PD laws of §3.2.1.2 and an AR.Drone-like command mode.

* Attitude PD (3.60)-(3.62): τ = K_P (angle* - angle) - K_D rate (desired rates ignored, as the
  dissertation does, except the yaw-rate reference in the AR.Drone mode).
* Altitude PD with gravity feed-forward (3.63)/(3.64): T = K_Pz (z* - z) - K_Dz ż + m g, or in
  the rotor-speed domain ω = ω_o + K_Pz (z* - z) - K_Dz ż, the wiring of the Simulink model
  behind Tables 7.1/7.2 (:func:`table_7_altitude_response` reproduces both tables).
* Position PD (3.71)-(3.74): desired tilt from the yaw-rotated position error and velocity.
* AR.Drone mode: tilt fractions of ``euler_angle_max``, vertical-speed reference [m/s], yaw rate
  [rad/s]; all-zero = hover holding position. The inner vertical-speed loop
  a* = (Kg vz_ref - vz) / τ makes vz-command → altitude behave as the identified
  Kg / (τ s² + s) (3.116), thrust T = m (g + a*) / (cos φ cos θ).

All angles FLU (z up): +pitch is nose down (accelerates +x), +roll is right side down
(accelerates -y). Everything with plain floats (called at the onboard control rate).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .altitude_plants import NOMINAL_KG, NOMINAL_TAU
from .quadrotor import QuadrotorParams, clamp
from robot_common.angles import wrap_angle


YAW_LEAD = 0.03  # rad, largest yaw reference lead over the actual yaw (anti-windup)


def attitude_pd_torque(
    kp: float, kd: float, angle_ref: float, angle: float, rate: float, rate_ref: float = 0.0
) -> float:
    """(3.60)-(3.62): τ = K_P (angle* - angle) + K_D (rate* - rate)."""
    return kp * (angle_ref - angle) + kd * (rate_ref - rate)


def altitude_pd_thrust(
    kp: float, kd: float, z_ref: float, z: float, vz: float, mass: float, gravity: float = 9.81
) -> float:
    """(3.63) with the feed-forward T_o = m g (3.64), z up: T = K_P (z* - z) - K_D ż + m g.

    The dissertation's z-down Simulink model uses negative gains (Tables 7.1/7.2: K_P = -100);
    in this z-up interface the same controller has K_P = +100.
    """
    return kp * (z_ref - z) - kd * vz + mass * gravity


@dataclass(frozen=True)
class FlightControllerGains:
    attitude_kp: tuple  # (roll, pitch, yaw) N m / rad
    attitude_kd: tuple  # N m s / rad
    position_kp: float = 0.1  # rad per m of position error, (3.73)
    position_kd: float = 2.0  # s, K_Dxy of (3.73)
    altitude_hold_gain: float = 1.5  # 1/s, vz_ref = k (z_hold - z) in hover / take-off
    vz_gain: float = NOMINAL_KG  # Kg of (3.116)
    vz_time_constant: float = NOMINAL_TAU  # τ of (3.116)

    @classmethod
    def for_params(
        cls,
        params: QuadrotorParams,
        attitude_bandwidth: float = 25.0,
        yaw_bandwidth: float = 6.0,
        damping: float = 0.8,
        **kw,
    ) -> 'FlightControllerGains':
        """PD gains placing each attitude axis J s² + K_D s + K_P at ω_n, ζ."""
        jx, jy, jz = params.inertia
        wn = (attitude_bandwidth, attitude_bandwidth, yaw_bandwidth)
        kp = tuple(j * w * w for j, w in zip((jx, jy, jz), wn))
        kd = tuple(2.0 * damping * j * w for j, w in zip((jx, jy, jz), wn))
        return cls(attitude_kp=kp, attitude_kd=kd, **kw)


@dataclass
class Command:
    """An AR.Drone-style command (see module docstring)."""

    tilt_forward: float = 0.0
    tilt_left: float = 0.0
    vertical_speed: float = 0.0
    yaw_rate: float = 0.0
    hover: bool = True


class OnboardFlightController:
    """Cascade: command → (roll*, pitch*, yaw*, vz*) → thrust and FLU torques.

    ``params`` are the *nominal* parameters the firmware was tuned for; a payload changes the
    simulated vehicle but not these, so it acts as a disturbance, as on the real drone.
    """

    def __init__(
        self,
        params: QuadrotorParams,
        gains: FlightControllerGains | None = None,
        euler_angle_max: float = 0.21,
        control_vz_max: float = 1.0,
        control_yaw: float = 1.75,
    ):
        self.params = params
        self.gains = gains or FlightControllerGains.for_params(params)
        self.euler_angle_max = euler_angle_max
        self.control_vz_max = control_vz_max
        self.control_yaw = control_yaw
        self.hold: tuple[float, float, float] | None = None  # (x, y, z) captured when hover starts
        self.yaw_ref: float | None = None

    def reset(self):
        self.hold = None
        self.yaw_ref = None

    def capture_hold(self, state, altitude=None):
        self.hold = (state[0], state[1], state[2] if altitude is None else altitude)

    def vertical_thrust(self, state, vz_ref: float) -> float:
        """Thrust of the inner vertical-speed loop (see module docstring)."""
        _, _, _, roll, pitch, _, u, v, w = state[:9]
        cf, ct = math.cos(roll), math.cos(pitch)
        vz = -math.sin(pitch) * u + math.sin(roll) * ct * v + cf * ct * w
        g = self.gains
        accel = (g.vz_gain * vz_ref - vz) / g.vz_time_constant
        tilt = max(cf * ct, 0.5)
        return max(0.0, self.params.mass * (self.params.gravity + accel) / tilt)

    def hover_references(self, state):
        """(pitch*, roll*, vz*) holding the captured position, (3.73)/(3.74)."""
        if self.hold is None:
            self.capture_hold(state)
        assert self.hold is not None
        x, y, z, roll, pitch, yaw, u, v, w = state[:9]
        hx, hy, hz = self.hold
        g = self.gains
        cp, sp = math.cos(yaw), math.sin(yaw)
        # position error rotated into the yaw-aligned vehicle frame, (3.74)
        ex, ey = cp * (hx - x) + sp * (hy - y), -sp * (hx - x) + cp * (hy - y)
        # horizontal velocity in the yaw-aligned frame (small-angle: body u, v)
        sf, cf, st, ct = math.sin(roll), math.cos(roll), math.sin(pitch), math.cos(pitch)
        vx_v = ct * u + sf * st * v + cf * st * w
        vy_v = cf * v - sf * w
        lim = self.euler_angle_max
        pitch_ref = clamp(g.position_kp * (ex - g.position_kd * vx_v), -lim, lim)
        roll_ref = clamp(-g.position_kp * (ey - g.position_kd * vy_v), -lim, lim)
        vz_ref = clamp(g.altitude_hold_gain * (hz - z), -self.control_vz_max, self.control_vz_max)
        return pitch_ref, roll_ref, vz_ref

    def update(self, state, command: Command, dt: float, vz_override: float | None = None):
        """Thrust [N] and FLU torques [N m] for one control period dt.

        ``vz_override`` replaces the vertical-speed reference (take-off / landing manoeuvres).
        """
        roll, pitch, yaw = state[3], state[4], state[5]
        p, q, r = state[9], state[10], state[11]
        if self.yaw_ref is None:
            self.yaw_ref = yaw
        if command.hover:
            pitch_ref, roll_ref, vz_ref = self.hover_references(state)
            yaw_rate_ref = 0.0
        else:
            self.hold = None
            lim = self.euler_angle_max
            pitch_ref = clamp(command.tilt_forward, -1.0, 1.0) * lim
            roll_ref = -clamp(command.tilt_left, -1.0, 1.0) * lim
            vz_ref = clamp(command.vertical_speed, -self.control_vz_max, self.control_vz_max)
            yaw_rate_ref = clamp(command.yaw_rate, -self.control_yaw, self.control_yaw)
        if vz_override is not None:
            vz_ref = vz_override
        # integrate the yaw-rate reference; keep it within YAW_LEAD of the actual yaw so that a
        # torque-limited yaw (small drag coefficient b) does not wind the reference up
        lead = clamp(wrap_angle(self.yaw_ref + yaw_rate_ref * dt - yaw), -YAW_LEAD, YAW_LEAD)
        self.yaw_ref = wrap_angle(yaw + lead)
        kp, kd = self.gains.attitude_kp, self.gains.attitude_kd
        tx = attitude_pd_torque(kp[0], kd[0], roll_ref, roll, p)
        ty = attitude_pd_torque(kp[1], kd[1], pitch_ref, pitch, q)
        tz = kp[2] * wrap_angle(self.yaw_ref - yaw) + kd[2] * (yaw_rate_ref - r)
        return self.vertical_thrust(state, vz_ref), (tx, ty, tz)


def altitude_pd_rotor_speed(kp: float, kd: float, z_ref: float, z: float, vz: float, hover_speed: float) -> float:
    """(3.63) in the rotor-speed domain of the linearised model (3.85)-(3.87), z up.

    The feed-forward T_o = 4 a ω_o² (3.64) becomes the hover speed ω_o and the PD acts on the
    average rotor speed: ω = ω_o + K_P (z* - z) - K_D ż. This is how the Simulink altitude loop
    of [39] that the dissertation's models were built on (§5.1, Fig. 5.2) is wired: the constant
    ``w0 = sqrt(M g / 4 / b)`` plus P_z·((z* - z) - D_z ż) enters the control mixer's "T" port,
    and the mixer adds the torque terms to it as rotor speeds. Read instead as a thrust in
    newtons, the gains of Tables 7.1/7.2 would give ζ = 2.0-5.8 on a 1.5 kg vehicle.
    """
    return hover_speed + kp * (z_ref - z) - kd * vz


# The quadrotor of the Robotics Toolbox that reference [39] (Corke, "Robotics, Vision and
# Control", 2011) ships with its Simulink quadrotor models (mdl_quadrotor.m): the dissertation
# built its Simulink blocks on these models (§5.1, §7.1.2), and sl_quadrotor's InitFcn reloads
# this parameter set on every run. Thrust constant b = C_T ρ π r⁴ (T = b ω²), drag k = C_Q ρ π r⁵
# with C_Q = C_T sqrt(C_T / 2).
RVC_ROTOR_RADIUS = 0.165  # m
RVC_AIR_DENSITY = 1.184  # kg/m³
RVC_THRUST_COEFF_CT = 0.0048  # non-dimensional
RVC_QUADROTOR = QuadrotorParams(
    mass=4.0,
    inertia=(0.082, 0.082, 0.149),
    arm_length=0.315,
    thrust_coefficient=RVC_THRUST_COEFF_CT * RVC_AIR_DENSITY * math.pi * RVC_ROTOR_RADIUS**4,
    drag_coefficient=(
        RVC_THRUST_COEFF_CT * math.sqrt(RVC_THRUST_COEFF_CT / 2.0) * RVC_AIR_DENSITY * math.pi * RVC_ROTOR_RADIUS**5
    ),
    rotor_speed_min=0.0,
    rotor_speed_max=1000.0,
)
# Saturation blocks of that toolbox's "Control Mixer": every rotor speed in [700, 1000] rad/s
# (ω_o = 861 rad/s for RVC_QUADROTOR).
RVC_MIXER_LIMITS = (700.0, 1000.0)
# Tables 7.1/7.2: z* = 4 m, "8-second simulations" (§7.1.1), the altitude logged at 20 Hz (every
# peak time of the tables is a multiple of 0.05 s).
TABLE_7_SETPOINT = 4.0
TABLE_7_DURATION = 8.0
TABLE_7_OUTPUT_PERIOD = 0.05


def altitude_pd_step_response(
    params: QuadrotorParams,
    kp: float,
    kd_over_kp: float,
    z_ref: float = 4.0,
    duration: float = 8.0,
    step: float = 0.001,
    control_period: float = 0.001,
    domain: str = 'rotor_speed',
    mixer_limits: tuple | None = None,
    output_period: float | None = None,
):
    """Altitude step from the ground under the PD law (3.63), torques zero (Fig. 5.2 setup).

    Nonlinear 12-state model, RK4 at ``step``, per-rotor saturation of ``params``. The controller
    is sampled and held at ``control_period``; ``control_period=0`` evaluates it continuously
    (inside every RK4 stage, as Simulink's continuous blocks do). ``domain`` 'rotor_speed' uses
    :func:`altitude_pd_rotor_speed`, 'thrust' uses :func:`altitude_pd_thrust` and the mixer
    (3.54). ``mixer_limits`` = (low, high) clamps every commanded rotor speed (the control mixer's
    saturation, e.g. :data:`RVC_MIXER_LIMITS`). Gains are for this z-up interface
    (K_P = -K_P of the dissertation's z-down model).

    Returns (t, z) numpy arrays (z up): every ``step`` from ``step`` to ``duration`` or, with
    ``output_period``, every ``output_period`` from t = 0 (initial sample included).
    """
    import numpy as np
    from .quadrotor import (
        QuadrotorModel,
        hover_rotor_speed,
        hover_state,
        rotor_speeds_for_wrench,
        wrench_from_rotor_speeds,
    )

    if domain not in ('rotor_speed', 'thrust'):
        raise ValueError(f"domain must be 'rotor_speed' or 'thrust', got {domain!r}")
    if not (step > 0.0 and duration > 0.0 and control_period >= 0.0):
        raise ValueError('need step > 0, duration > 0 and control_period >= 0')
    if mixer_limits is not None and not (0.0 <= mixer_limits[0] < mixer_limits[1]):
        raise ValueError(f'mixer_limits must be (low, high) with 0 <= low < high, got {mixer_limits}')
    decimate = 1
    if output_period is not None:
        decimate = int(round(output_period / step))
        if decimate < 1 or abs(decimate * step - output_period) > 1e-9 * output_period:
            raise ValueError(f'output_period {output_period} must be a multiple of step {step}')
    model = QuadrotorModel(params)
    kd = kp * kd_over_kp
    w0 = hover_rotor_speed(params)

    def mixer(w):
        return w if mixer_limits is None else clamp(w, mixer_limits[0], mixer_limits[1])

    def wrench(s):
        vz = s[8]  # level flight: body w is the vertical speed
        if domain == 'rotor_speed':
            w = mixer(altitude_pd_rotor_speed(kp, kd, z_ref, s[2], vz, w0))
            rotors = (w, w, w, w)
        else:
            T = altitude_pd_thrust(kp, kd, z_ref, s[2], vz, params.mass, params.gravity)
            rotors = tuple(mixer(w) for w in rotor_speeds_for_wrench(params, T, (0.0, 0.0, 0.0)))
        thrust, *tq = wrench_from_rotor_speeds(params, rotors)
        return thrust, tuple(tq)

    def continuous_rk4(s, dt):
        def f(x):
            return model.derivatives_wrench(x, *wrench(x))

        k1 = f(s)
        k2 = f([x + 0.5 * dt * k for x, k in zip(s, k1)])
        k3 = f([x + 0.5 * dt * k for x, k in zip(s, k2)])
        k4 = f([x + dt * k for x, k in zip(s, k3)])
        return [x + dt / 6.0 * (a + 2.0 * b + 2.0 * c + d) for x, a, b, c, d in zip(s, k1, k2, k3, k4)]

    s = hover_state(0.0)
    hold = max(1, int(round(control_period / step)))
    n = int(round(duration / step))
    t = np.arange(1, n + 1) * step
    z = np.empty(n)
    thrust, torque = 0.0, (0.0, 0.0, 0.0)
    for k in range(n):
        if control_period == 0.0:
            s = continuous_rk4(s, step)
        else:
            if k % hold == 0:
                thrust, torque = wrench(s)
            s = model.step_rk4(s, thrust, torque, step)
        if s[2] < 0.0:
            s = hover_state(0.0)
        z[k] = s[2]
    if output_period is None:
        return t, z
    t = np.concatenate(([0.0], t))[::decimate]
    z = np.concatenate(([0.0], z))[::decimate]
    return t, z


def table_7_altitude_response(kp_dissertation: float, kd_over_kp: float):
    """The altitude step of Tables 7.1/7.2 as the dissertation's Simulink run produced it.

    Reconstruction (it reproduces every printed figure of both tables, see
    test_quadrotor_pd_tables.py and README "Tables 7.1 and 7.2"): the PD (3.63) with the gains
    as printed (z down, K_P < 0) acts on the average rotor speed around ω_o (3.64)
    (:func:`altitude_pd_rotor_speed`); the vehicle is :data:`RVC_QUADROTOR` (4 kg, the
    parameters that [39]'s sl_quadrotor loads in its InitFcn, not the 1.5 kg constants printed
    in the dissertation); the mixer clamps the rotor speeds to :data:`RVC_MIXER_LIMITS`; the
    controller is continuous; z* = 4 m from the ground, 8 s, logged every 0.05 s.
    Returns (t, z) numpy arrays, z up, t = 0, 0.05, ..., 8 s.
    """
    return altitude_pd_step_response(
        RVC_QUADROTOR,
        -kp_dissertation,
        kd_over_kp,
        z_ref=TABLE_7_SETPOINT,
        duration=TABLE_7_DURATION,
        step=0.001,
        control_period=0.0,
        domain='rotor_speed',
        mixer_limits=RVC_MIXER_LIMITS,
        output_period=TABLE_7_OUTPUT_PERIOD,
    )

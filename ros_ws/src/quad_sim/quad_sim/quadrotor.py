"""Quadrotor rigid-body model, 12 states, dissertation eqs. (3.39)-(3.58).

Frames at the interface (docs/architecture.md §3, REP 103): world ENU-like with **z up** (z = altitude),
body FLU (x forward, y left, z up). The dissertation writes the body equations with z down
(FRD body, gravity +mg on z in (3.43)); its mixer matrix C (3.55) and torque equations
(3.49)-(3.53) are therefore given here exactly as printed, in that FRD body frame, and converted
once at the boundary by :func:`frd_to_flu_torque` (the proper rotation diag(1, -1, -1)).

Rotor numbering follows (3.49)-(3.53) read in the FRD frame: rotor 1 front (+x), 2 right,
3 rear, 4 left; rotors 1 and 3 spin so that their drag torque yaws the body counter-clockwise
seen from above (3.53: b(w2² + w4² - w1² - w3²) is the FRD, nose-right, yaw torque).

State vector (12, the order of the dissertation's x in §3.2.1.1)::

    0..2   x, y, z          world position [m], z up
    3..5   roll, pitch, yaw ZYX Euler angles of the body in the world [rad] (FLU: +pitch = nose down)
    6..8   u, v, w          body-frame linear velocity [m/s]
    9..11  p, q, r          body-frame angular velocity [rad/s]

Dynamics: translational (3.42)-(3.44) with Coriolis term -ω×v, rotational Euler equation
J ω̇ = τ - ω×(Jω) (the dissertation's (3.46) prints ω×ω, which vanishes identically; the
gyroscopic term of the cited Euler equation is ω×Jω), kinematics (3.56)/(3.57) and (3.58).
The derivative is written with plain floats: a 12-state RK4 step in pure Python is dominated by
interpreter overhead, and small numpy arrays would triple its cost.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

STATE_SIZE = 12
STATE_NAMES = ('x', 'y', 'z', 'roll', 'pitch', 'yaw', 'u', 'v', 'w', 'p', 'q', 'r')


@dataclass(frozen=True)
class QuadrotorParams:
    """Physical parameters of a quadrotor (SI units).

    ``thrust_coefficient`` is a of (3.40) [N s²], ``drag_coefficient`` b of (3.52) [N m s²],
    ``arm_length`` d_q [m], rotor speed limits per rotor [rad/s].
    """

    mass: float
    inertia: tuple = (0.0125, 0.0125, 0.0287)
    arm_length: float = 0.2319
    thrust_coefficient: float = 4.3248e-5
    drag_coefficient: float = 5.9693e-8
    rotor_speed_min: float = 0.0
    rotor_speed_max: float = 1000.0
    gravity: float = 9.81

    def __post_init__(self):
        values = (
            self.mass,
            *self.inertia,
            self.arm_length,
            self.thrust_coefficient,
            self.drag_coefficient,
            self.gravity,
        )
        if len(self.inertia) != 3 or not all(math.isfinite(v) and v > 0 for v in values):
            raise ValueError(f'quadrotor parameters must be finite and positive: {self}')
        if not (0.0 <= self.rotor_speed_min < self.rotor_speed_max):
            raise ValueError('need 0 <= rotor_speed_min < rotor_speed_max')

    @property
    def weight(self) -> float:
        return self.mass * self.gravity

    @property
    def max_thrust(self) -> float:
        return 4.0 * self.thrust_coefficient * self.rotor_speed_max**2

    def with_payload(self, added_mass: float) -> 'QuadrotorParams':
        """Parameters with a rigidly attached payload (Case 1/3 of §5.6.2).

        The payload is taken as spread over the airframe like the vehicle's own mass (taped on the
        hull, centred on the centre of gravity), so every principal inertia scales with the total
        mass: J' = J (m + Δm) / m. Negative masses may remove an earlier payload.
        """
        total = self.mass + added_mass
        if not math.isfinite(added_mass) or total <= 0:
            raise ValueError(f'payload {added_mass} kg would leave a non-positive mass')
        scale = total / self.mass
        return replace(self, mass=total, inertia=tuple(j * scale for j in self.inertia))


def _ardrone2_inertia():
    # The dissertation gives no AR.Drone inertia. (3.48) makes J proportional to m·d² for a fixed
    # mass distribution, so the simulation quadrotor's J is scaled by (m_ar/m_q)(d_ar/d_q)².
    # This gives Jxx = 2.24e-3 kg m², in line with published AR.Drone 2.0 identifications.
    scale = (0.453 / 1.5) * (ARDRONE2_ARM_LENGTH / 0.2319) ** 2
    return (0.0125 * scale, 0.0125 * scale, 0.0287 * scale)


ARDRONE2_ARM_LENGTH = 0.1785  # m, motor axis to centre (AR.Drone 2.0 frame, 0.357 m motor to motor)

PRESETS = {
    # The dissertation's simulation quadrotor ("Physical Constants"): m_q, J, d_q, a, b.
    # Rotor limit: not stated; 450 rad/s gives T_max = 2.38·m g, a common quadrotor margin.
    'dissertation_sim': QuadrotorParams(
        mass=1.5,
        inertia=(0.0125, 0.0125, 0.0287),
        arm_length=0.2319,
        thrust_coefficient=4.3248e-5,
        drag_coefficient=5.9693e-8,
        rotor_speed_min=0.0,
        rotor_speed_max=450.0,
    ),
    # AR.Drone 2.0 with indoor hull: m_ar = 0.453 kg, rotor speed up to 250 rad/s (§3.2.3.5.4),
    # the same thrust constant a (it reproduces B = 4 sqrt(g a / m) = 0.1224 behind Table 7.3).
    'ardrone2': QuadrotorParams(
        mass=0.453,
        inertia=_ardrone2_inertia(),
        arm_length=ARDRONE2_ARM_LENGTH,
        thrust_coefficient=4.3248e-5,
        drag_coefficient=5.9693e-8,
        rotor_speed_min=0.0,
        rotor_speed_max=250.0,
    ),
}


def resolve_params(preset) -> QuadrotorParams:
    """A preset name or a QuadrotorParams instance → QuadrotorParams."""
    if isinstance(preset, QuadrotorParams):
        return preset
    try:
        return PRESETS[preset]
    except KeyError:
        raise ValueError(f'unknown quadrotor preset {preset!r}; choose one of {sorted(PRESETS)}') from None


def hover_rotor_speed(params: QuadrotorParams) -> float:
    """ω0 with 4 a ω0² = m g (3.64)."""
    return math.sqrt(params.mass * params.gravity / (4.0 * params.thrust_coefficient))


def mixer_matrix(params: QuadrotorParams) -> np.ndarray:
    """C of (3.55): (T, τx, τy, τz)_FRD = C (ω1², ω2², ω3², ω4²)."""
    a, b, d = params.thrust_coefficient, params.drag_coefficient, params.arm_length
    return np.array([[a, a, a, a], [0.0, -a * d, 0.0, a * d], [a * d, 0.0, -a * d, 0.0], [-b, b, -b, b]])


def inverse_mixer_matrix(params: QuadrotorParams) -> np.ndarray:
    """C⁻¹ of (3.54), in closed form: ω² = C⁻¹ (T, τx, τy, τz)_FRD."""
    a, b, d = params.thrust_coefficient, params.drag_coefficient, params.arm_length
    t, r, y = 1.0 / (4.0 * a), 1.0 / (2.0 * a * d), 1.0 / (4.0 * b)
    return np.array([[t, 0.0, r, -y], [t, -r, 0.0, y], [t, 0.0, -r, -y], [t, r, 0.0, y]])


def frd_to_flu_torque(tx: float, ty: float, tz: float) -> tuple:
    """Torque from the dissertation's z-down body frame to the FLU body frame (and back)."""
    return tx, -ty, -tz


def clamp(value: float, low: float, high: float) -> float:
    return low if value < low else high if value > high else value


def _torque_scale(base, part, low, high):
    """Largest k in [0, 1] with low <= base_i + k part_i <= high for every rotor (when feasible)."""
    k = 1.0
    for b, p in zip(base, part):
        if p > 0.0 and b + k * p > high:
            k = max(0.0, (high - b) / p) if b < high else 0.0
        elif p < 0.0 and b + k * p < low:
            k = max(0.0, (low - b) / p) if b > low else 0.0
    return k


def rotor_speeds_for_wrench(params: QuadrotorParams, thrust: float, torque_flu, desaturate: bool = True) -> tuple:
    """Rotor speeds realising thrust T and FLU body torque via (3.54), saturated per rotor.

    With ``desaturate`` (the usual mixer priority) a torque demand the rotors cannot meet is
    scaled down — yaw first, then roll/pitch — before the per-rotor limits clip, so that the
    thrust (and with it the altitude) is kept; without it the ω² of (3.54) are simply clipped.
    """
    a, b, d = params.thrust_coefficient, params.drag_coefficient, params.arm_length
    tx, ty, tz = frd_to_flu_torque(*torque_flu)
    t, r, y = thrust / (4.0 * a), 1.0 / (2.0 * a * d), 1.0 / (4.0 * b)
    rp = (r * ty, -r * tx, -r * ty, r * tx)
    yaw = (-y * tz, y * tz, -y * tz, y * tz)
    low, high = params.rotor_speed_min, params.rotor_speed_max
    if desaturate:
        lo2, hi2 = low * low, high * high
        collective = (t, t, t, t)
        k_rp = _torque_scale(collective, rp, lo2, hi2)
        rp = tuple(k_rp * v for v in rp)
        k_yaw = _torque_scale(tuple(t + v for v in rp), yaw, lo2, hi2)
        yaw = tuple(k_yaw * v for v in yaw)
    squares = tuple(t + p + q for p, q in zip(rp, yaw))
    return tuple(clamp(math.sqrt(s) if s > 0.0 else 0.0, low, high) for s in squares)


def wrench_from_rotor_speeds(params: QuadrotorParams, rotor_speeds) -> tuple:
    """(T, τx, τy, τz) in the FLU body frame from rotor speeds, after the per-rotor saturation.

    Thrust (3.39)/(3.40), roll (3.50), pitch (3.51) and yaw (3.53) torques are evaluated in the
    dissertation's FRD frame and converted by :func:`frd_to_flu_torque`.
    """
    low, high = params.rotor_speed_min, params.rotor_speed_max
    w1, w2, w3, w4 = (clamp(float(w), low, high) ** 2 for w in rotor_speeds)
    a, b, d = params.thrust_coefficient, params.drag_coefficient, params.arm_length
    thrust = a * (w1 + w2 + w3 + w4)
    tx, ty, tz = frd_to_flu_torque(a * d * (w4 - w2), a * d * (w1 - w3), b * (w2 + w4 - w1 - w3))
    return thrust, tx, ty, tz


def rotation_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """^V R_B of (3.57): body → world for ZYX Euler angles."""
    sf, cf = math.sin(roll), math.cos(roll)
    st, ct = math.sin(pitch), math.cos(pitch)
    sp, cp = math.sin(yaw), math.cos(yaw)
    return np.array(
        [
            [ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp],
            [ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp],
            [-st, sf * ct, cf * ct],
        ]
    )


def euler_rate_matrix(roll: float, pitch: float) -> np.ndarray:
    """(3.58): Euler-angle rates = W(roll, pitch) · body rates (singular at pitch = ±90°)."""
    sf, cf = math.sin(roll), math.cos(roll)
    tt, sec = math.tan(pitch), 1.0 / math.cos(pitch)
    return np.array([[1.0, sf * tt, cf * tt], [0.0, cf, -sf], [0.0, sf * sec, cf * sec]])


class QuadrotorModel:
    """The 12-state nonlinear model; see the module docstring for frames and state layout."""

    def __init__(self, params: QuadrotorParams):
        self.params = params

    @property
    def params(self) -> QuadrotorParams:
        return self._params

    @params.setter
    def params(self, params: QuadrotorParams):
        self._params = params
        self._m = params.mass
        self._inv_m = 1.0 / params.mass
        self._g = params.gravity
        self._j = tuple(float(j) for j in params.inertia)

    def derivatives(self, state, rotor_speeds, external_force_world=(0.0, 0.0, 0.0)):
        """ẋ for rotor speeds ω1..ω4 [rad/s] (saturated) and an optional world-frame force [N]."""
        thrust, tx, ty, tz = wrench_from_rotor_speeds(self._params, rotor_speeds)
        return self.derivatives_wrench([float(s) for s in state], thrust, (tx, ty, tz), external_force_world)

    def derivatives_wrench(self, s, thrust, torque, force=(0.0, 0.0, 0.0)):
        """ẋ for a body thrust [N], FLU body torque [N m] and a world-frame external force [N]."""
        _, _, _, roll, pitch, yaw, u, v, w, p, q, r = s
        m, g, inv_m = self._m, self._g, self._inv_m
        jx, jy, jz = self._j
        sf, cf = math.sin(roll), math.cos(roll)
        st, ct = math.sin(pitch), math.cos(pitch)
        sp, cp = math.sin(yaw), math.cos(yaw)
        r00, r01, r02 = ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp
        r10, r11, r12 = ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp
        r20, r21, r22 = -st, sf * ct, cf * ct
        fx, fy, fz = force
        if fx == 0.0 and fy == 0.0 and fz == 0.0:
            # gravity only, (0, 0, -g) rotated into the body: -g (r20, r21, r22)
            fbx, fby, fbz = -g * r20, -g * r21, thrust * inv_m - g * r22
        else:
            # world force → body: R^T f, plus gravity (0, 0, -m g) in the world
            fz -= m * g
            fbx = (r00 * fx + r10 * fy + r20 * fz) * inv_m
            fby = (r01 * fx + r11 * fy + r21 * fz) * inv_m
            fbz = (r02 * fx + r12 * fy + r22 * fz + thrust) * inv_m
        tt = st / ct
        tx, ty, tz = torque
        return [
            r00 * u + r01 * v + r02 * w,  # (3.56)/(3.57)
            r10 * u + r11 * v + r12 * w,
            r20 * u + r21 * v + r22 * w,
            p + (sf * q + cf * r) * tt,  # (3.58)
            cf * q - sf * r,
            (sf * q + cf * r) / ct,
            r * v - q * w + fbx,  # (3.44): -ω×v + forces/m
            p * w - r * u + fby,
            q * u - p * v + fbz,
            (tx - (jz - jy) * q * r) / jx,  # J ω̇ = τ - ω×Jω
            (ty - (jx - jz) * p * r) / jy,
            (tz - (jy - jx) * p * q) / jz,
        ]

    def step_rk4(self, state, thrust, torque, dt, force=(0.0, 0.0, 0.0)):
        """One classical RK4 step with the wrench and external force held over the step."""
        f = self.derivatives_wrench
        h2 = 0.5 * dt
        k1 = f(state, thrust, torque, force)
        k2 = f([x + h2 * k for x, k in zip(state, k1)], thrust, torque, force)
        k3 = f([x + h2 * k for x, k in zip(state, k2)], thrust, torque, force)
        k4 = f([x + dt * k for x, k in zip(state, k3)], thrust, torque, force)
        h6 = dt / 6.0
        return [x + h6 * (a + b + b + c + c + d) for x, a, b, c, d in zip(state, k1, k2, k3, k4)]

    def world_velocity(self, state):
        """World-frame velocity (3.56) of a state."""
        d = self.derivatives_wrench(list(state), self._m * self._g, (0.0, 0.0, 0.0))
        return d[0], d[1], d[2]


def hover_state(altitude: float = 0.0, yaw: float = 0.0) -> list:
    s = [0.0] * STATE_SIZE
    s[2], s[5] = altitude, yaw
    return s

"""Linear altitude plant models of the AR.Drone 2.0, as python-control LTI objects.

* :func:`double_integrator` — white-box linearisation of (3.84) about hover, (3.87)-(3.90):
  input Δω [rad/s] (change of the average rotor speed), output Δz [m], B = 4 sqrt(g a / m).
* :func:`first_order_delay` — K/s of (3.122) (input vertical-speed reference [m/s]); the delay
  e^{-s Td} is applied by :class:`quad_sim.transport_delay.TransportDelay` or analysis tools.
* :func:`arx2` — the identified black-box model (3.112).
* :func:`reduced_second_order` — Kg / (τ s² + s) of (3.116).
* :func:`motor_lag` — the first-order motor model Kg / (τ s + 1) of (3.115).
"""

from __future__ import annotations

import math

import control
import numpy as np

from .quadrotor import PRESETS, QuadrotorParams, hover_rotor_speed

NOMINAL_KG = 0.9451  # (3.117), rad s⁻¹ V⁻¹ in the dissertation; vz-command → vz gain here
NOMINAL_TAU = 0.1304  # (3.118), s
ARDRONE_SAMPLE_TIME = 0.065  # s, flight management system sampling time T_s
ARDRONE_LOOP_DELAY = 0.37  # s, overall loop delay Td estimated in §3.2.4 / Table 7.9
ROTOR_SPEED_CHANGE_LIMIT = 50.0  # rad/s, the Δω saturation of §3.2.3.5.4

# (3.112): Z(s)/Ż_ref(s) = (1.091 s + 4.536) / (s² + 5.809 s + 0.01345)
ARX2_NUMERATOR = (1.091, 4.536)
ARX2_DENOMINATOR = (1.0, 5.809, 0.01345)


def double_integrator_gain(params: QuadrotorParams) -> float:
    """B = 8 a ω0 / m = 4 sqrt(g a / m) of (3.87)/(3.89)."""
    return 4.0 * math.sqrt(params.gravity * params.thrust_coefficient / params.mass)


def double_integrator(params: QuadrotorParams = PRESETS['ardrone2']) -> control.StateSpace:
    """(3.89): x = (Δz, Δż), u = Δω [rad/s], y = Δz [m]; G_p(s) = B / s² (3.90)."""
    b = double_integrator_gain(params)
    return control.ss(
        [[0.0, 1.0], [0.0, 0.0]],
        [[0.0], [b]],
        [[1.0, 0.0]],
        [[0.0]],
        inputs='delta_omega',
        outputs='altitude',
        name='double_integrator',
    )


def hover_linearisation_point(params: QuadrotorParams = PRESETS['ardrone2']) -> float:
    """ω0 about which (3.85)-(3.87) linearise."""
    return hover_rotor_speed(params)


def first_order_delay(gain: float = 1.0) -> control.TransferFunction:
    """K / s, the delay-free part of (3.122); K = 1.0 as used for delay estimation in §3.2.4."""
    return control.tf([gain], [1.0, 0.0], inputs='vz_ref', outputs='altitude')


def arx2(dt: float = ARDRONE_SAMPLE_TIME) -> control.TransferFunction:
    """The identified second-order ARX model (3.112).

    The dissertation prints it in continuous time (MATLAB's System Identification result after
    conversion). With ``dt > 0`` (default, the drone's T_s = 0.065 s) the zero-order-hold
    equivalent at that sample time is returned, i.e. the discrete ARX model the data was fitted
    with; ``dt=0`` returns the continuous (3.112) as printed.
    """
    continuous = control.tf(list(ARX2_NUMERATOR), list(ARX2_DENOMINATOR), inputs='vz_ref', outputs='altitude')
    if dt == 0:
        return continuous
    if not dt > 0:
        raise ValueError(f'sample time must be positive (or 0 for continuous), got {dt}')
    return control.sample_system(continuous, dt, method='zoh')


def reduced_second_order(Kg: float = NOMINAL_KG, tau: float = NOMINAL_TAU) -> control.TransferFunction:
    """(3.116): Kg / (τ s² + s), vertical-speed reference [m/s] → altitude [m]."""
    if not (Kg > 0 and tau > 0):
        raise ValueError('Kg and tau must be positive')
    return control.tf([Kg], [tau, 1.0, 0.0], inputs='vz_ref', outputs='altitude')


def motor_lag(Kg: float = NOMINAL_KG, tau: float = NOMINAL_TAU) -> control.TransferFunction:
    """(3.115): Kg / (τ s + 1), the first-order motor (and here: vertical-speed) lag."""
    if not (Kg > 0 and tau > 0):
        raise ValueError('Kg and tau must be positive')
    return control.tf([Kg], [tau, 1.0])


def zoh_discretise(system, dt: float):
    """(Ad, Bd, C, D) numpy matrices of the zero-order-hold equivalent of an LTI system."""
    ss = control.ss(system)
    d = control.c2d(ss, dt, method='zoh')
    return (np.asarray(d.A, float), np.asarray(d.B, float), np.asarray(d.C, float), np.asarray(d.D, float))

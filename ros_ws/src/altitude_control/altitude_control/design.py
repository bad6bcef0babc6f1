"""Controller design on the dissertation's altitude models (pole placement, LQR).

The design models come from :mod:`quad_sim.altitude_plants` (never re-written here):

* ``white_box``   — the linearised double integrator (3.89)–(3.90), AR.Drone mass 0.453 kg,
  input Δω [rad/s], saturation ±50 rad/s (§3.2.3.5.4);
* ``first_order`` — K/s of (3.106)/(3.122), K = 1 (input vertical speed [m/s], ±1 m/s);
* ``black_box``   — the identified ARX model (3.112) (continuous form, as printed);
* ``reduced``     — K_g/(τ s² + s) of (3.116), K_g = 0.9451, τ = 0.1304 s.

Gains are for the state x = (z, ż) (altitude, vertical speed): :func:`altitude_velocity_form`
brings a model into those coordinates, so a full-state feedback u = −K x + k1 r is exactly the
PV law u = K_p (r − z) − K_v ż with (K_p, K_v) = (k1, k2) (2.5)–(2.7).
"""

from __future__ import annotations

import control
import numpy as np
from quad_sim import altitude_plants

from .metrics import DISSERTATION_SAMPLE_TIME, DISSERTATION_WINDOW, step_metrics

PLANTS = ('white_box', 'first_order', 'black_box', 'reduced')

#: Output saturation of each plant's control input (§3.2.3.5.4): Δω [rad/s] or vertical speed [m/s].
PLANT_INPUT_LIMITS = {
    'white_box': altitude_plants.ROTOR_SPEED_CHANGE_LIMIT,
    'first_order': 1.0,
    'black_box': 1.0,
    'reduced': 1.0,
}


def plant_model(name: str = 'white_box', **kwargs) -> control.StateSpace:
    """The named design model as a continuous state space in (z, ż) coordinates where n = 2."""
    if name == 'white_box':
        sys = altitude_plants.double_integrator(**kwargs)
    elif name == 'first_order':
        sys = altitude_plants.first_order_delay(**kwargs)
    elif name == 'black_box':
        sys = altitude_plants.arx2(dt=0)
    elif name == 'reduced':
        sys = altitude_plants.reduced_second_order(**kwargs)
    else:
        raise ValueError(f'unknown plant {name!r}; expected one of {", ".join(PLANTS)}')
    return altitude_velocity_form(sys)


def altitude_velocity_form(system) -> control.StateSpace:
    """Similar realisation with states (y, ẏ) for a second-order SISO model with CB = 0.

    First-order models are returned as a 1-state system (state = y). A model whose ẏ depends
    on the input directly (relative degree 1, e.g. the ARX zero of (3.112)) keeps x2 = C A x
    (the input-free part of ẏ), so the full-state feedback uses the measurable part.
    """
    sys = control.ss(system)
    if sys.isdtime(strict=True):
        raise ValueError('a continuous-time model is required')
    n = sys.nstates
    A, B, C, D = (np.asarray(m, float) for m in (sys.A, sys.B, sys.C, sys.D))
    if n == 1:
        T = C.copy()
    elif n == 2:
        T = np.vstack([C, C @ A])
    else:
        raise ValueError('only first- and second-order altitude models are supported')
    if abs(np.linalg.det(T)) < 1e-12:
        raise ValueError('the model is not observable from the altitude')
    Ti = np.linalg.inv(T)
    return control.ss(T @ A @ Ti, T @ B, C @ Ti, D)


def pole_placement_gains(plant, poles, method: str = 'acker') -> np.ndarray:
    """K with eig(A − B K) = poles (2.7); ``acker`` (Ackermann, as the dissertation) or ``place``."""
    poles = np.atleast_1d(np.asarray(poles, dtype=complex))
    sys = control.ss(plant)
    if len(poles) != sys.nstates:
        raise ValueError(f'{len(poles)} poles given for a model with {sys.nstates} states')
    for p in poles:  # complex poles must come in conjugate pairs
        if abs(p.imag) > 0 and not np.any(np.isclose(poles, np.conj(p))):
            raise ValueError(f'pole {p} has no complex-conjugate partner')
    if method == 'acker':
        K = control.acker(sys.A, sys.B, poles)
    elif method == 'place':
        K = control.place(sys.A, sys.B, poles)
    else:
        raise ValueError("method must be 'acker' or 'place'")
    return np.asarray(K, dtype=float).ravel()


def lqr_weights(mu: float, form: str = '3.97', nv: float = 7.0) -> np.ndarray:
    """The state weight Q of (3.94)–(3.97): μCᵀC, diag(μ, 1), diag(2μ, μ), diag(n_v μ, μ)."""
    if not mu >= 1:
        raise ValueError(f'the weighting constant mu must be >= 1 (§3.2.3.5.2), got {mu}')
    forms = {'3.94': [mu, 0.0], '3.95': [mu, 1.0], '3.96': [2.0 * mu, mu], '3.97': [nv * mu, mu]}
    try:
        return np.diag(forms[form])
    except KeyError:
        raise ValueError(f'unknown weight form {form!r}; expected one of {", ".join(forms)}') from None


def lqr_gains(plant, Q, R=1.0):
    """(K, closed-loop poles) minimising (2.8) with N = 0, from the Riccati equation (2.9)–(2.10)."""
    sys = control.ss(plant)
    Q = np.atleast_2d(np.asarray(Q, float))
    if Q.shape == (1, sys.nstates) or Q.shape == (sys.nstates, 1):
        Q = np.diag(Q.ravel())
    R = np.atleast_2d(np.asarray(R, float))
    if np.any(np.linalg.eigvalsh((Q + Q.T) / 2) < -1e-12):
        raise ValueError('Q must be positive semi-definite')
    if np.any(np.linalg.eigvalsh((R + R.T) / 2) <= 0):
        raise ValueError('R must be positive definite')
    K, _S, poles = control.lqr(sys.A, sys.B, Q, R)
    return np.asarray(K, float).ravel(), np.asarray(poles)


def reference_gain(plant, K) -> float:
    """N making the closed loop u = −K x + N r have unit DC gain (N = k1 for the double integrator)."""
    sys = control.ss(plant)
    A, B, C = (np.asarray(m, float) for m in (sys.A, sys.B, sys.C))
    Acl = A - B @ np.atleast_2d(K)
    dc = float(-(C @ np.linalg.solve(Acl, B))[0, 0])
    return 1.0 / dc


def closed_loop(plant, K) -> control.StateSpace:
    """u = −K x + N r around the plant (2.6); outputs (y, u)."""
    sys = control.ss(plant)
    A, B, C = (np.asarray(m, float) for m in (sys.A, sys.B, sys.C))
    K = np.atleast_2d(np.asarray(K, float))
    N = reference_gain(sys, K)
    return control.ss(A - B @ K, B * N, np.vstack([C, -K]), np.array([[0.0], [N]]))


def closed_loop_poles(plant, K) -> np.ndarray:
    sys = control.ss(plant)
    return np.linalg.eigvals(np.asarray(sys.A, float) - np.asarray(sys.B, float) @ np.atleast_2d(K))


def design_step_response(
    plant,
    K,
    duration: float = DISSERTATION_WINDOW,
    sample_time: float = DISSERTATION_SAMPLE_TIME,
    setpoint: float = 1.0,
    fine_steps: int = 5000,
):
    """Unit-step response of the linear closed loop (no saturation, no delay) and its metrics.

    Returns (metrics, t, y, u, v) on a fine grid; the metrics follow :mod:`altitude_control.metrics`
    (samples every ``sample_time`` over [0, duration], continuous control RMS).
    """
    cl = closed_loop(plant, K)
    t = np.linspace(0.0, duration, fine_steps + 1)
    resp = control.step_response(cl * setpoint, t, return_x=True)
    y, u = resp.outputs[0], resp.outputs[1]
    x = resp.states
    v = x[1] if x.shape[0] > 1 else np.gradient(y, t)
    metrics = step_metrics(t, y, setpoint, u, sample_time=sample_time)
    return metrics, t, y, u, v

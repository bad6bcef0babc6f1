"""Analytic stability boundaries the empirical maps are compared with.

* First-order P loop, continuous (3.106): ż = −K z(t − T_d), K = K_p K_g, is stable iff
  K T_d < π/2 (:func:`p_loop_margin`, ``sampling='continuous'``).
* First-order P loop sampled every T_s with a zero-order hold, T_d = (d + f) T_s (0 ≤ f < 1):
  z_{k+1} = z_k − K T_s [(1 − f) z_{k−d} + f z_{k−d−1}], characteristic polynomial
  λ^{d+2} − λ^{d+1} + K T_s (1 − f) λ + K T_s f; stable iff every root has |λ| < 1. The critical
  gain K*(T_d, T_s) is found by bisection on the spectral radius (:func:`sampled_p_critical_gain`);
  T_d is taken as the simulator applies it (rounded up to its integration step).
* Other loops on the first-order and reduced models (P, PV, PD, LQR, and PV/PD-MRAC at θ = 0):
  the continuous DDE with ideal velocity and no saturation, s + K_g (K_p + K_v s) e^{−sT_d} = 0 or
  τ s² + s + K_g (K_p + K_v s) e^{−sT_d} = 0, stable iff its rightmost root
  (:func:`altitude_control.analysis.dde_roots.rightmost_roots`) is in the left half-plane.
* The real stability radius r_R of (2.29) (:mod:`altitude_control.analysis.stability_radius`)
  around the nominal point, with Δ = [Δ_A, Δ_B] the change of the DDE's matrices a sample's plant
  gain, time constant and gains cause (the delay is not perturbed: the ball lives at T_d nominal).
"""

from __future__ import annotations

import functools
import json
import math
from typing import Any

import numpy as np

from ..analysis import dde_roots, stability_radius
from ..node_defaults import controller_from_parameters
from .study import StudySpec

MIN_DDE_DELAY = 1e-3  # s: a delay-free point is evaluated as the DDE with 1 ms of delay


def feedback_gains(spec: StudySpec):
    """(K_p, K_v) of the loop's fixed-gain part, or None if the controller has no such form."""
    return _feedback_gains(json.dumps(spec.to_dict(), sort_keys=True))


@functools.lru_cache(maxsize=64)
def _feedback_gains(spec_json: str):
    ctl: Any = controller_from_parameters(StudySpec.from_dict(json.loads(spec_json)).base_parameters())
    kind = ctl.kind
    if kind in ('p',):
        return float(ctl.kp), 0.0
    if kind in ('pv', 'lqr', 'pv_mrac'):
        return float(ctl.kp), float(ctl.kv)
    if kind in ('pd', 'pd_mrac'):
        return float(ctl.kp), float(ctl.kd)
    return None


def _point(spec: StudySpec, values: dict, i=None):
    """(delay, Kg, tau, kp, kv) of one sample (``values`` arrays, index i) or of a plot point."""
    gains = feedback_gains(spec)
    get = lambda name, default: float(values[name] if i is None else values[name][i]) if name in values else default  # noqa: E731
    kp0, kv0 = gains if gains else (math.nan, math.nan)
    kv_name = 'kd' if spec.controller in ('pd', 'pd_mrac') else 'kv'
    return (
        get('delay', spec.nominal_value('delay')),
        get('plant_gain', spec.nominal_value('plant_gain')),
        get('time_constant', spec.nominal_value('time_constant')),
        get('kp', kp0),
        get(kv_name, kv0),
    )


def is_first_order_p(spec: StudySpec) -> bool:
    return spec.controller == 'p' and spec.plant == 'first_order'


def simulated_delay(spec: StudySpec, delay):
    """The delay the batch engine applies: rounded up to its integration step."""
    h = spec.integration_step
    return np.ceil(np.asarray(delay, float) / h - 1e-9) * h


@functools.lru_cache(maxsize=100000)
def sampled_p_critical_gain(delay: float, sample_time: float) -> float:
    """K* of the sampled first-order P loop (module docstring), by bisection to 1e-10 relative."""
    if delay < 0 or sample_time <= 0:
        raise ValueError('need delay >= 0 and sample_time > 0')
    d = int(math.floor(delay / sample_time + 1e-12))
    f = delay / sample_time - d

    def radius(K):
        a = K * sample_time
        coeffs = np.zeros(d + 3)
        coeffs[0], coeffs[1] = 1.0, -1.0
        coeffs[-2] += a * (1 - f)
        coeffs[-1] += a * f
        return np.max(np.abs(np.roots(coeffs)))

    lo, hi = 0.0, 1.0 / sample_time
    while radius(hi) < 1.0:
        lo, hi = hi, 2 * hi
    # radius < 1 just above 0 (the integrator's root moves inside), find the first crossing
    grid = np.linspace(lo, hi, 65)[1:]
    for g in grid:
        if radius(g) >= 1.0:
            hi = g
            break
        lo = g
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if radius(mid) < 1.0 else (lo, mid)
        if hi - lo < 1e-10 * hi:
            break
    return 0.5 * (lo + hi)


def p_loop_margin(spec: StudySpec, values: dict) -> np.ndarray:
    """K / K* per sample for the first-order P loop (< 1: stable by the analytic bound)."""
    n = len(next(iter(values.values())))
    pts = np.array([_point(spec, values, i) for i in range(n)])
    delay, kg, kp = pts[:, 0], pts[:, 1], pts[:, 3]
    K = kp * kg
    if spec.sampling == 'continuous':
        return K * delay / (math.pi / 2)
    td = simulated_delay(spec, delay)
    return np.array([k / sampled_p_critical_gain(float(t), spec.control_period) for k, t in zip(K, td)])


def boundary_text(spec: StudySpec) -> str:
    if is_first_order_p(spec):
        if spec.sampling == 'continuous':
            return 'continuous P loop (3.106): stable iff K_p K_g T_d < pi/2'
        return (
            f'sampled P loop (T_s = {spec.control_period:g} s, ZOH, T_d = (d + f) T_s): stable iff every root of '
            f'l^(d+2) - l^(d+1) + K T_s (1-f) l + K T_s f lies inside the unit circle, K = K_p K_g'
        )
    if dde_system(spec, {}) is not None:
        return (
            'continuous DDE of the fixed-gain loop (ideal velocity, no saturation, theta = 0): stable iff its '
            'rightmost root has Re s < 0'
        )
    return ''


def dde_system(spec: StudySpec, values: dict, i=None):
    """The DelaySystem of the loop at a sample / point, or None where no DDE model is given."""
    if feedback_gains(spec) is None or spec.plant not in ('first_order', 'reduced'):
        return None
    delay, kg, tau, kp, kv = _point(spec, values, i)
    delay = max(delay, MIN_DDE_DELAY)
    if spec.plant == 'first_order':
        return dde_roots.pv_loop(kg * kp, kg * kv, delay)
    return dde_roots.DelaySystem(
        A0=[[0.0, 1.0], [0.0, -1.0 / tau]], A1=[[0.0, 0.0], [-kg * kp / tau, -kg * kv / tau]], T=delay
    )


def spectral_abscissa(system, N: int = 24) -> float:
    """Re of the rightmost characteristic root (+inf for a neutral chain at or right of jR): the
    collocation estimates of dde_roots, the four rightmost refined by Newton's method."""
    if system.chain_asymptotes() and system.chain_asymptotes()[0] >= 0:
        return math.inf
    im_max = 0.45 * N / system.T
    est = dde_roots.spectral_eigenvalues(system, N)
    est = est[np.isfinite(est) & (np.abs(est.imag) < im_max)]
    best = -math.inf
    for e in sorted(est, key=lambda z: -z.real)[:4]:
        r, ok, _ = dde_roots.newton_refine(system, e)
        if ok and abs(r - e) < 0.5 + 0.1 * abs(e):
            best = max(best, float(r.real))
    if best == -math.inf:
        return float(dde_roots.rightmost_roots(system, count=1, N=N, verify=False, origins=False).roots[0].real)
    return best


def dde_predicted_stable(spec: StudySpec, values: dict):
    """Per sample: does the DDE say stable? (None where there is no DDE model)."""
    if dde_system(spec, {}) is None:
        return None
    n = len(next(iter(values.values())))
    return np.array([spectral_abscissa(dde_system(spec, values, i)) < 0 for i in range(n)])


def _matrices(spec, delay, kg, tau, kp, kv):
    if spec.plant == 'first_order':
        return np.zeros((1, 1)), np.array([[-kp * kg]])
    return (np.array([[0.0, 1.0], [0.0, -1.0 / tau]]), np.array([[0.0, 0.0], [-kg * kp / tau, -kg * kv / tau]]))


def radius_ball(spec: StudySpec):
    """(r_R, norm function values→‖Δ‖ per sample, nominal delay) or None where it does not apply."""
    if feedback_gains(spec) is None or spec.plant not in ('first_order', 'reduced'):
        return None
    nominal = _point(spec, {})
    td0 = nominal[0]
    if td0 <= 0:
        return None  # the radius (2.29) is defined for a delay system
    A0, B0 = _matrices(spec, *nominal)
    n = A0.shape[0]
    system = stability_radius.PerturbedDelaySystem(
        A=A0, B=B0, E=np.eye(n), FA=None if n == 1 else np.eye(n), FB=np.eye(n), T=td0
    )
    try:
        r = stability_radius.real_stability_radius(system, verify=False).radius
    except ValueError:
        return None  # the nominal point is unstable: no ball

    def norm(values, i=None):
        p = _point(spec, values, i)
        A, B = _matrices(spec, *p)
        d = np.hstack([A - A0, B - B0]) if n > 1 else (B - B0)
        return float(np.linalg.norm(d, 2)), p[0]

    return r, norm, td0


def radius_check(spec: StudySpec, values: dict, stable) -> dict | None:
    """The ball against the samples: how many lie inside (at the nominal delay) and are stable."""
    ball = radius_ball(spec)
    if ball is None:
        return None
    r, norm, td0 = ball
    n = len(stable)
    flags = []
    for i in range(n):
        dn, td = norm(values, i)
        flags.append(dn < r and abs(td - td0) <= 1e-9)
    inside = np.array(flags, bool)
    stable = np.asarray(stable, bool)
    return {
        'radius': r,
        'nominal_delay': td0,
        'samples_inside': int(inside.sum()),
        'stable_inside': int((inside & stable).sum()),
        'note': 'the ball lives at the nominal delay; with the delay varied it is the segment drawn on the map',
    }

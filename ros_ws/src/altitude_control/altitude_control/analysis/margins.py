"""Delay and gain margins of the altitude controllers on the dissertation's models (DDE roots).

Each controller is linearised as a continuous LTI system from the measured altitude y to the
vertical-speed command u (setpoint 0, no saturation), with the velocity it uses estimated from
y by the node's high-pass filter H(s) = ω_f² s/(s² + 2ξ_f ω_f s + ω_f²) (``velocity_source
hpf``, the node's default). Closing it around a plant ẋ_p = A_p x_p + g B_p u(t − T),
y = C_p x_p gives the retarded DDE

    x'(t) = A0 x(t) + A1 x(t − T),  x = (x_p, x_c),
    A0 = [[A_p, 0], [B_c C_p, A_c]],  A1 = [[g B_p D_c C_p, g B_p C_c], [0, 0]],

whose characteristic roots :mod:`altitude_control.analysis.dde_roots` computes. The sampled
controller's zero-order hold adds on average half a sample of delay, so the DDE delay is
T = T_d + T_s/2 for an actuator delay T_d.

* delay margin: the largest T_d such that every root lies in the open left half-plane for all
  delays in [0, T_d] (scan of the spectral abscissa, then bisection on the first crossing);
* gain margin over K_g: the interval of plant-gain factors g (K_g = g K_g0) around 1 with every
  root in the left half-plane at the given T_d.

Linearisations: MRAC types with θ frozen at θ(0) (γ → 0: with γ = 0.01 θ moves < 10⁻² in 20 s);
PIV exactly (anti-windup inactive); L1 at the unloaded hover (u = 0), where the ω̂ law
decouples (ω̂' ∝ x̃ u) and the loop is linear in (x̂, σ̂, u_a) with ω̂ = ω_0 (the predictor's
delayed command by a Padé approximant: the DDE tool takes one delay, the plant's). With a payload
the estimates trade off along ω̂ u + σ̂ = const (a line of equilibria, one root at s = 0 that
the delay does not move).
"""

from __future__ import annotations

import math
from typing import Any
from dataclasses import dataclass

import control
import numpy as np

from .. import controllers as ctl_mod
from .. import design
from .dde_roots import DelaySystem, newton_refine, rightmost_roots, spectral_eigenvalues

MARGIN_PLANTS = ('reduced', 'black_box')


@dataclass(frozen=True)
class LinearController:
    """u = C_c x_c + D_c [y, v];  x_c' = A_c x_c + B_c [y, v]  (v: vertical speed used)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray


@dataclass(frozen=True)
class Margins:
    """Margins of one controller on one plant (delays in s, gain factors of K_g)."""

    controller: str
    plant: str
    delay_margin: float  # largest actuator delay T_d (sampling's T_s/2 removed)
    dde_delay_margin: float  # the same as a DDE delay T = T_d + T_s/2
    crossing_frequency: float  # ω [rad/s] of the roots crossing the imaginary axis there
    gain_margin_low: float  # smallest stable K_g factor at ``at_delay`` (0 = down to 0)
    gain_margin_high: float  # largest stable K_g factor at ``at_delay`` (inf = unbounded)
    at_delay: float  # T_d of the gain margins
    spectral_abscissa: float  # rightmost Re s at ``at_delay`` with g = 1


def linear_controller(ctl: ctl_mod.AltitudeController) -> LinearController:
    """The controller's linearisation from [y, v] to u (see the module docstring).

    Raises ValueError for a controller type without a linear form here.
    """
    kind = ctl.kind
    gains: Any = ctl  # the gain attributes depend on the kind
    z = np.zeros
    if kind == 'p':
        return LinearController(z((0, 0)), z((0, 2)), z((1, 0)), np.array([[-gains.kp, 0.0]]))
    if kind in ('pv', 'lqr'):
        return LinearController(z((0, 0)), z((0, 2)), z((1, 0)), np.array([[-gains.kp, -gains.kv]]))
    if kind == 'pd':
        return LinearController(z((0, 0)), z((0, 2)), z((1, 0)), np.array([[-gains.kp, -gains.kd]]))
    if kind in ('mrac', 'pv_mrac', 'pd_mrac'):
        kp = getattr(ctl, 'kp', 0.0)
        kv = getattr(ctl, 'kv', getattr(ctl, 'kd', 0.0))
        theta2 = gains.mit.theta_initial[1]
        return LinearController(z((0, 0)), z((0, 2)), z((1, 0)), np.array([[-kp - theta2, -kv]]))
    if kind == 'piv':
        # ι' = e = −y;  u = K_i ι − K_p y − K_v v
        return LinearController(
            z((1, 1)), np.array([[-1.0, 0.0]]), np.array([[gains.ki]]), np.array([[-gains.kp, -gains.kv]])
        )
    if kind == 'l1':
        return _l1_linear(ctl)
    raise ValueError(f'no linear model for controller {kind!r}')


def _l1_linear(ctl, pade_order: int = 4) -> LinearController:
    """L1 at the unloaded hover: states (x̂1, x̂2, σ̂, u_a, Padé states), ω̂ = ω_0, r = 0.

    The predictor's delayed command u(t − T_p) is a Padé approximant of order ``pade_order``
    (accurate to well beyond the loop's crossover for T_p = 0.39 s)."""
    am, b, w0, gam, k = ctl.am, ctl.b, ctl.nominal_gain, ctl.adaptation_gain, ctl.k
    km = np.array([ctl.kp, ctl.kv])
    pb = ctl.pb
    if ctl.predictor_delay > 0:
        num, den = control.pade(ctl.predictor_delay, pade_order)
        pd = control.ss(control.tf(num, den))
        ap, bp, cp, dp = (np.asarray(m, float) for m in (pd.A, pd.B, pd.C, pd.D))
    else:
        ap, bp, cp, dp = np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.ones((1, 1))
    nd = ap.shape[0]
    n = 4 + nd
    A = np.zeros((n, n))
    B = np.zeros((n, 2))
    # u = u_a − km·x;  u_d = C_p p + D_p u  (u(t − T_p));  p' = A_p p + B_p u
    cu = np.zeros(n)
    cu[3] = 1.0
    du = -km
    cud = np.zeros(n)
    cud[4:] = cp[0]
    cud += dp[0, 0] * cu
    dud = dp[0, 0] * du
    # x̂' = A_m x̂ + b (ω_0 km·x + ω_0 u_d + σ̂)
    A[:2, :2] += am
    A[:2, 2] += b
    A[:2, :] += np.outer(b * w0, cud)
    B[:2, :] += np.outer(b * w0, km + dud)
    # σ̂' = −Γ pb·(x̂ − x)
    A[2, :2] = -gam * pb
    B[2, :] = gam * pb
    # u_a' = −k (ω_0 u_a + σ̂)   (u_b's gain-error term vanishes at ω̂ = ω_0)
    A[3, 2] = -k
    A[3, 3] = -k * w0
    if nd:
        A[4:, 4:] = ap
        A[4:, :] += np.outer(bp[:, 0], cu)
        B[4:, :] += np.outer(bp[:, 0], du)
    C = cu[None, :]
    D = du[None, :]
    return LinearController(A, B, C, D)


def with_velocity_filter(lin: LinearController, natural_frequency: float, damping: float) -> tuple:
    """(A, B, C, D) of the controller y → u with v = H(s) y (the node's velocity estimate)."""
    wf, xi = natural_frequency, damping
    ah = np.array([[0.0, 1.0], [-wf * wf, -2.0 * xi * wf]])
    bh = np.array([[0.0], [1.0]])
    ch = np.array([[0.0, wf * wf]])  # v = ω_f² h2
    n = lin.A.shape[0]
    by, bv = lin.B[:, :1], lin.B[:, 1:]
    dy, dv = lin.D[:, :1], lin.D[:, 1:]
    A = np.zeros((2 + n, 2 + n))
    A[:2, :2] = ah
    A[2:, :2] = bv @ ch
    A[2:, 2:] = lin.A
    B = np.vstack([bh, by])
    C = np.hstack([dv @ ch, lin.C])
    return A, B, C, dy


def _plant_matrices(plant: str):
    sys = control.ss(design.plant_model(plant))
    A, B, C, D = (np.asarray(m, float) for m in (sys.A, sys.B, sys.C, sys.D))
    if np.any(D != 0):
        raise ValueError(f'the {plant} model has a direct feedthrough; the DDE needs D = 0')
    return A, B, C


def loop_delay_system(ctl: ctl_mod.AltitudeController, plant: str, delay: float, gain: float = 1.0) -> DelaySystem:
    """The closed loop of ``ctl`` (linearised, HPF velocity) around ``plant`` as a DDE with delay
    ``delay`` [s] on the plant input and the plant gain scaled by ``gain``."""
    ap, bp, cp = _plant_matrices(plant)
    ac, bc, cc, dc = with_velocity_filter(linear_controller(ctl), ctl.filter_frequency, ctl.filter_damping)
    npl, nc = ap.shape[0], ac.shape[0]
    a0 = np.zeros((npl + nc, npl + nc))
    a1 = np.zeros_like(a0)
    a0[:npl, :npl] = ap
    a0[npl:, :npl] = bc @ cp
    a0[npl:, npl:] = ac
    a1[:npl, :npl] = gain * bp @ dc @ cp
    a1[:npl, npl:] = gain * bp @ cc
    return DelaySystem(A0=a0, A1=a1, T=delay, name=f'{ctl.kind} on {plant}, T={delay:.4g} s, g={gain:.4g}')


def spectral_abscissa(
    ctl, plant: str, delay: float, gain: float = 1.0, N: int = 24, candidates: int = 8
) -> tuple[float, float]:
    """(rightmost Re s, its |Im s|) of the loop's DDE (delay > 0) or of A0 + A1 (delay 0)."""
    if delay <= 0.0:
        sys = loop_delay_system(ctl, plant, 1.0, gain)
        w = np.linalg.eigvals(sys.A0 + sys.A1)
        i = int(np.argmax(w.real))
        return float(w[i].real), float(abs(w[i].imag))
    sys = loop_delay_system(ctl, plant, delay, gain)
    # as dde_roots.rightmost_roots, but Newton-refining only the rightmost collocation estimates
    # (the margin scans need one root per delay, not the whole strip)
    im_max = 0.45 * N / sys.T
    est = spectral_eigenvalues(sys, N)
    est = est[np.abs(est.imag) < im_max]
    best = None
    for e in est[np.argsort(-est.real)][:candidates]:
        r, ok, _ = newton_refine(sys, e)
        if ok and abs(r.imag) <= im_max and abs(r - e) < 0.5 + 0.1 * abs(e) and (best is None or r.real > best.real):
            best = r
    if best is None:  # fall back on the full refinement
        best = rightmost_roots(sys, count=1, N=N, verify=False, origins=False).roots[0]
    return float(best.real), float(abs(best.imag))


def dde_delay_margin(
    ctl, plant: str, gain: float = 1.0, t_max: float = 3.0, step: float = 0.05, tol: float = 5e-4
) -> tuple[float, float]:
    """(largest DDE delay T with every root in the LHP on [0, T], crossing frequency ω).

    Returns (0, nan) if the delay-free loop is unstable and (inf, nan) if none of the scanned
    delays up to ``t_max`` destabilises it.
    """
    if spectral_abscissa(ctl, plant, 0.0, gain)[0] >= 0.0:
        return 0.0, math.nan
    lo = 0.0
    t = step
    while t <= t_max + 1e-12:
        if spectral_abscissa(ctl, plant, t, gain)[0] >= 0.0:
            hi = t
            while hi - lo > tol:
                mid = 0.5 * (lo + hi)
                if spectral_abscissa(ctl, plant, mid, gain)[0] >= 0.0:
                    hi = mid
                else:
                    lo = mid
            return lo, spectral_abscissa(ctl, plant, hi, gain)[1]
        lo = t
        t += step
    return math.inf, math.nan


def gain_margins(ctl, plant: str, delay: float, g_max: float = 20.0, tol: float = 1e-3) -> tuple[float, float]:
    """(smallest, largest) stable K_g factor around 1 at DDE delay ``delay`` (0 / inf: no limit found).

    Raises ValueError if the loop is unstable at the nominal gain."""

    def stable(g):
        return spectral_abscissa(ctl, plant, delay, g)[0] < 0.0

    if not stable(1.0):
        raise ValueError(f'{ctl.kind} on {plant} is unstable at T = {delay} s with the nominal gain')

    def edge(inside, outside):
        while abs(outside - inside) > tol * max(1.0, abs(inside)):
            mid = math.sqrt(inside * outside)
            if stable(mid):
                inside = mid
            else:
                outside = mid
        return inside

    high = math.inf
    g = 1.0
    while g < g_max:
        g2 = g * 1.25
        if not stable(g2):
            high = edge(g, g2)
            break
        g = g2
    low = 0.0
    g = 1.0
    while g > 1e-2:
        g2 = g / 1.25
        if not stable(g2):
            low = edge(g, g2)
            break
        g = g2
    return low, high


def controller_margins(ctl, plant: str, loop_delay: float = 0.37) -> Margins:
    """Delay margin and gain margin (at actuator delay ``loop_delay``) of ``ctl`` on ``plant``."""
    if plant not in MARGIN_PLANTS:
        raise ValueError(f'plant must be one of {", ".join(MARGIN_PLANTS)}, got {plant!r}')
    half = 0.5 * ctl.sample_time
    t_dde, w = dde_delay_margin(ctl, plant)
    low, high = gain_margins(ctl, plant, loop_delay + half) if t_dde > loop_delay + half else (math.nan, math.nan)
    sa = spectral_abscissa(ctl, plant, loop_delay + half)[0]
    return Margins(
        controller=ctl.kind,
        plant=plant,
        delay_margin=max(0.0, t_dde - half),
        dde_delay_margin=t_dde,
        crossing_frequency=w,
        gain_margin_low=low,
        gain_margin_high=high,
        at_delay=loop_delay,
        spectral_abscissa=sa,
    )


def simulated_growth(params: dict, plant: str, delay: float, duration: float = 60.0, step: float = 1e-3) -> float:
    """Amplitude ratio of the sampled loop's altitude error, last 10 s over the 10 s before the
    middle of a ``duration`` s run after a ``step`` m setpoint step (controller from the node's
    ``params``, HPF velocity, no saturation: the small-signal loop the DDE describes).
    Above 1 the oscillation grows (beyond the margin), below 1 it decays."""
    from .. import closed_loop
    from ..node_defaults import controller_from_parameters

    ctl = controller_from_parameters(params)
    ctl.output_limit = None
    res = closed_loop.simulate(
        ctl, design.plant_model(plant), duration=duration, setpoint=step, delay=delay, velocity_feedback=False
    )
    e = np.abs(res.y - step)
    t = res.t
    if not np.all(np.isfinite(e)):
        return math.inf
    early = e[(t > duration / 2 - 10.0) & (t <= duration / 2)].max()
    late = e[t > duration - 10.0].max()
    return float(late / max(early, 1e-300))


def confirm_delay_margin(params: dict, plant: str, margin: float, factor: float = 0.1) -> tuple[float, float]:
    """(growth at (1 − factor)·margin, growth at (1 + factor)·margin) by :func:`simulated_growth`."""
    return (
        simulated_growth(params, plant, (1.0 - factor) * margin),
        simulated_growth(params, plant, (1.0 + factor) * margin),
    )

"""Analytical time-delay estimation with the Lambert W function (§3.2.4.1, §7.3.2).

Step 1: ζ and ω_n from the maximum overshoot M_o and peak time t_p (2.15).
Step 2: the 'dominant' roots s = -ζω_n ± jω_n√(1-ζ²) (3.110).
Step 3: equate s to the principal-branch root of (3.108), s = W(T b1 e^{-b0 T})/T + b0 (3.109),
        with b0 = 0, b1 = -K_P for the P loop (3.106), and solve for T.

Step 3 is one complex equation in one real unknown T. It has an exact solution only if the
measured root lies on the curve T ↦ s(T); otherwise no real delay matches both the real and the
imaginary part, and this module reports what each partial match gives, the least-squares delay,
and the exact joint solution for delay and loop gain K (s e^{sT}... = -K, see ``joint_estimate``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq, minimize_scalar
from scipy.special import lambertw

INV_E = float(np.exp(-1.0))


def damping_from_transient(overshoot_percent: float, peak_time: float) -> tuple[float, float]:
    """ζ and ω_n from M_o [%] and t_p [s] by inverting (2.15)."""
    if not (0.0 < overshoot_percent < 100.0):
        raise ValueError(f'overshoot must be in (0, 100) %, got {overshoot_percent}')
    if not (peak_time > 0 and np.isfinite(peak_time)):
        raise ValueError(f'peak time must be positive, got {peak_time}')
    ln_mo = np.log(overshoot_percent / 100.0)
    zeta = -ln_mo / np.sqrt(np.pi**2 + ln_mo**2)
    omega_n = np.pi / (peak_time * np.sqrt(1.0 - zeta**2))
    return float(zeta), float(omega_n)


def dominant_roots(zeta: float, omega_n: float) -> tuple[complex, complex]:
    """s = -ζω_n ± jω_n√(1-ζ²) (3.110), upper root first."""
    s = complex(-zeta * omega_n, omega_n * np.sqrt(1.0 - zeta**2))
    return s, s.conjugate()


def lambert_root(b0: float, b1: float, T: float, branch: int = 0) -> complex:
    """Root of s - b0 - b1 e^{-sT} = 0 on Lambert-W branch k: s = W_k(T b1 e^{-b0 T})/T + b0 (3.109)."""
    return complex(lambertw(T * b1 * np.exp(-b0 * T), branch) / T + b0)


def branch_case(b0: float, b1: float, T: float) -> str:
    """§3.2.4.1: one real dominant root if the W argument is ≥ -1/e, else a complex pair (W_0, W_-1)."""
    x = T * b1 * np.exp(-b0 * T)
    return 'one real dominant root' if x >= -INV_E else 'two complex conjugate dominant roots'


@dataclass
class LambertDelayEstimate:
    zeta: float
    omega_n: float
    dominant_roots: tuple
    kp: float
    delay: float  # exact delay if one exists, otherwise the least-squares delay
    exact: bool
    residual: float  # |s(delay) - s_measured|
    branch: dict
    partial_matches: dict  # delay from matching Re, Im, |s| (ω_n) or ζ alone (None: no match)
    joint_delay: float
    joint_gain: float  # loop gain K = K_P K_g that makes the joint solution exact
    joint_plant_gain: float  # K / K_P
    joint_residual: float
    checked_delays: dict  # e.g. the dissertation's 0.374 s: root and residual there
    explanation: str


def _first_crossing(f, ts, v):
    """First sign change of the sampled values v = f(ts), refined with brentq; None if none."""
    idx = np.nonzero(np.sign(v[:-1]) * np.sign(v[1:]) <= 0)[0]
    if len(idx) == 0:
        return None
    i = idx[0]
    if v[i] == v[i + 1]:
        return float(ts[i])
    return float(brentq(f, ts[i], ts[i + 1], xtol=1e-12))


def joint_estimate(s: complex, b0: float = 0.0) -> tuple[float, float]:
    """Exact (T, K) with s - b0 + K e^{-sT} = 0: arg(s - b0) + Im(s) T = π, K = |s - b0| e^{Re(s) T}."""
    w = s - b0
    if s.imag <= 0:
        raise ValueError('joint estimate needs the upper complex root')
    T = (np.pi - np.angle(w)) / s.imag
    K = abs(w) * np.exp(s.real * T)
    return float(T), float(K)


def estimate_delay(
    overshoot_percent: float, peak_time: float, kp: float, b0: float = 0.0, t_max: float = 5.0, check: tuple = (0.374,)
) -> LambertDelayEstimate:
    """Three-step Lambert-W delay estimate of §3.2.4.1 for the P loop (b1 = -K_P)."""
    if not (kp > 0 and np.isfinite(kp)):
        raise ValueError(f'kp must be positive, got {kp}')
    zeta, wn = damping_from_transient(overshoot_percent, peak_time)
    s_d = dominant_roots(zeta, wn)[0]
    b1 = -kp

    def root(T):
        return lambert_root(b0, b1, T, 0)

    # a complex pair needs T b1 e^{-b0 T} < -1/e; for b0 = 0 that is T > 1/(e K_P)
    if b0 == 0.0:
        t_lo = 1.0 / (np.e * kp)
    else:

        def arg_f(T):
            return T * b1 * np.exp(-b0 * T) + INV_E

        grid = np.linspace(1e-6, t_max, 600)
        t_lo = _first_crossing(arg_f, grid, arg_f(grid)) or 1e-6
    t_lo = min(t_lo * (1 + 1e-9), t_max)
    ts = np.linspace(t_lo, t_max, 250)
    sv = lambertw(ts * b1 * np.exp(-b0 * ts)) / ts + b0  # vectorised s(T)
    dist = np.abs(sv - s_d)
    k = int(np.argmin(dist))
    lo, hi = ts[max(k - 1, 0)], ts[min(k + 1, len(ts) - 1)]
    res = minimize_scalar(lambda T: abs(root(T) - s_d), bounds=(lo, hi), method='bounded', options={'xatol': 1e-10})
    t_ls = float(res.x) if res.fun <= dist[k] else float(ts[k])
    resid = float(abs(root(t_ls) - s_d))
    exact = resid < 1e-6 * abs(s_d)
    mod = np.abs(sv)
    partial = {
        'real_part': _first_crossing(lambda T: root(T).real - s_d.real, ts, sv.real - s_d.real),
        'imag_part': _first_crossing(lambda T: root(T).imag - s_d.imag, ts, sv.imag - s_d.imag),
        'modulus_omega_n': _first_crossing(lambda T: abs(root(T)) - wn, ts, mod - wn),
        'damping_zeta': _first_crossing(lambda T: -root(T).real / abs(root(T)) - zeta, ts, -sv.real / mod - zeta),
    }
    # the imaginary-part match is only physically meaningful while the loop is still stable
    if partial['imag_part'] is not None and root(partial['imag_part']).real >= 0:
        partial['imag_part_unstable'] = partial.pop('imag_part')
        partial['imag_part'] = None
    tj, kj = joint_estimate(s_d, b0)
    joint_res = float(abs(lambert_root(b0, -kj, tj, 0) - s_d))
    checked = {}
    for T in check:
        r = root(T)
        checked[f'{T:g}'] = {'root': r, 'residual': float(abs(r - s_d))}
    sx = s_d
    if exact:
        expl = f'A real delay T_d = {t_ls:.4f} s reproduces the dominant root {sx:.4f} exactly with K_P = {kp}.'
    else:
        parts = ', '.join(
            f'{k.replace("_", " ")} -> {"none" if v is None else f"{v:.4f} s"}' for k, v in partial.items()
        )
        expl = (
            f'No real delay satisfies (3.109) exactly with K_P = {kp}: the principal-branch '
            f'root s(T) never passes through {sx:.4f} (closest at T = {t_ls:.4f} s, '
            f'|s(T) - s| = {resid:.4f}). Matching one part at a time gives: {parts}. '
            f'Estimating delay and loop gain together gives T_d = {tj:.4f} s with loop gain '
            f'K = {kj:.4f} (K/K_P = {kj / kp:.4f}), exact to {joint_res:.1e}.'
        )
    return LambertDelayEstimate(
        zeta=zeta,
        omega_n=wn,
        dominant_roots=dominant_roots(zeta, wn),
        kp=kp,
        delay=t_ls,
        exact=bool(exact),
        residual=resid,
        branch={
            'k': 0,
            'case': branch_case(b0, b1, t_ls),
            'argument_at_delay': float(t_ls * b1 * np.exp(-b0 * t_ls)),
            'threshold': -INV_E,
            'min_delay_for_complex_pair': float(t_lo),
        },
        partial_matches=partial,
        joint_delay=tj,
        joint_gain=kj,
        joint_plant_gain=kj / kp,
        joint_residual=joint_res,
        checked_delays=checked,
        explanation=expl,
    )


def delay_from_real_root(s: float, kp: float) -> float:
    """One real dominant root (non-oscillatory response): s e^{sT} = -K_P ⇒ T = ln(|s|/K_P)/|s|,
    principal branch requires T K_P ≤ 1/e (argument ≥ -1/e)."""
    if not (s < 0 and kp > 0):
        raise ValueError('need a negative real root and positive K_P')
    if -s < kp:
        raise ValueError(f'|s| = {-s} < K_P = {kp}: no non-negative delay gives this real root')
    T = float(np.log(-s / kp) / (-s))
    if T * kp > INV_E + 1e-12:
        raise ValueError('this real root lies on the W_-1 branch (not dominant)')
    return T

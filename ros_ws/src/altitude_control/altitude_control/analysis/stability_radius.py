"""Real stability radius of the perturbed retarded system (2.28) (§2.5.3, §3.2.7, §5.5, §7.6).

    x' = (A + E Δ_A F_A) x + (B + E Δ_B F_B) x(t - T_d),   Δ = [Δ_A, Δ_B] real.

The perturbed characteristic matrix is (sI - A - B e^{-sT}) - E Δ F(s) with F(s) = [F_A; F_B e^{-sT}],
so a root reaches s ∈ ∂C_g = jR exactly when det(I - Δ G(s)) = 0, G(s) = F(s)(sI - A - B e^{-sT})^{-1}E.
Hence (Hu & Davison) r_R = [sup_{ω≥0} μ_R(G(jω))]^{-1} (2.29), with the real structured singular
value of Qiu et al. (1995), μ_R(M) = inf_{γ∈(0,1]} σ_2(P(γ)), P(γ) from (2.30). The worst (minimum
norm) destabilising perturbation (2.31) is built from the singular vectors of P(γ*) for σ_2.

μ_R(G(jω)) is discontinuous where G(jω) becomes real (rank-one or scalar G: μ_R = 0 elsewhere),
so besides a frequency sweep the frequencies with Im G(jω) = 0 (including ω = 0) are located and
evaluated exactly.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from .dde_roots import DelaySystem, newton_refine, rightmost_roots

#: §5.5.1 parameters: K_P = 1.31, T_d = 0.37 s, K_g = 0.9451, τ = 0.1304 s (3.117)–(3.118)
DISSERTATION_KP = 1.31
DISSERTATION_TD = 0.37
try:  # the plant constants live in quad_sim (lowest package); fall back to the dissertation values
    from quad_sim.altitude_plants import NOMINAL_KG, NOMINAL_TAU
except ImportError:  # pragma: no cover - quad_sim not importable
    NOMINAL_KG, NOMINAL_TAU = 0.9451, 0.1304


def _as2d(x):
    return np.atleast_2d(np.asarray(x, dtype=float))


@dataclass(frozen=True)
class PerturbedDelaySystem:
    A: np.ndarray
    B: np.ndarray
    E: np.ndarray
    FA: np.ndarray | None  # None: A not perturbed
    FB: np.ndarray | None  # None: B not perturbed
    T: float
    name: str = ''

    def __post_init__(self):
        A, B, E = _as2d(self.A), _as2d(self.B), _as2d(self.E)
        n = A.shape[0]
        if A.shape != (n, n) or B.shape != (n, n) or E.shape[0] != n:
            raise ValueError('A, B must be n×n and E n×m')
        if self.FA is None and self.FB is None:
            raise ValueError('at least one of F_A, F_B must be given')
        for F, lab in ((self.FA, 'F_A'), (self.FB, 'F_B')):
            if F is not None and _as2d(F).shape[1] != n:
                raise ValueError(f'{lab} must have n = {n} columns')
        if not (self.T > 0 and np.isfinite(self.T)):
            raise ValueError('T_d must be positive (this is the delay-system radius (2.29))')
        object.__setattr__(self, 'A', A)
        object.__setattr__(self, 'B', B)
        object.__setattr__(self, 'E', E)
        object.__setattr__(self, 'FA', None if self.FA is None else _as2d(self.FA))
        object.__setattr__(self, 'FB', None if self.FB is None else _as2d(self.FB))

    @property
    def n(self):
        return self.A.shape[0]

    @property
    def pa(self):
        return 0 if self.FA is None else self.FA.shape[0]

    def G(self, s: complex) -> np.ndarray:
        e = np.exp(-s * self.T)
        R = np.linalg.solve(s * np.eye(self.n) - self.A - self.B * e, self.E)
        rows = []
        if self.FA is not None:
            rows.append(self.FA @ R)
        if self.FB is not None:
            rows.append(e * (self.FB @ R))
        return np.vstack(rows)

    def perturbed(self, delta: np.ndarray, scale: float = 1.0) -> DelaySystem:
        """The DDE with A + E Δ_A F_A, B + E Δ_B F_B (Δ scaled)."""
        d = scale * np.asarray(delta, dtype=float)
        A, B = self.A.copy(), self.B.copy()
        if self.FA is not None:
            A = A + self.E @ d[:, : self.pa] @ self.FA
        if self.FB is not None:
            B = B + self.E @ d[:, self.pa :] @ self.FB
        return DelaySystem(A0=A, A1=B, T=self.T)

    def split(self, delta: np.ndarray):
        d = np.asarray(delta)
        return (d[:, : self.pa] if self.FA is not None else None, d[:, self.pa :] if self.FB is not None else None)


def first_order_preset(perturb: str = 'B', kp=DISSERTATION_KP, kg=NOMINAL_KG, td=DISSERTATION_TD):
    """(3.125): z' = -K_P (K_g ± Δ_Kg) z(t - T_d): A = 0, B = -K_P K_g, E = F_A = F_B = 1."""
    return _with_perturbation(
        np.zeros((1, 1)), np.array([[-kp * kg]]), np.eye(1), perturb, td, f'first-order (3.125) Kp={kp} Kg={kg} Td={td}'
    )


def second_order_preset(perturb: str = 'AB', kp=DISSERTATION_KP, kg=NOMINAL_KG, tau=NOMINAL_TAU, td=DISSERTATION_TD):
    """(3.130): A = [[0, 1], [0, -1/τ]], B = [[0, 0], [-K_P K_g/τ, 0]], E = F_A = F_B = I_2."""
    A = np.array([[0.0, 1.0], [0.0, -1.0 / tau]])
    B = np.array([[0.0, 0.0], [-kp * kg / tau, 0.0]])
    return _with_perturbation(
        A, B, np.eye(2), perturb, td, f'reduced second-order (3.130) Kp={kp} Kg={kg} tau={tau} Td={td}'
    )


def _with_perturbation(A, B, E, perturb, td, name):
    perturb = perturb.upper()
    if perturb not in ('A', 'B', 'AB'):
        raise ValueError("perturb must be 'A', 'B' or 'AB'")
    eye = np.eye(A.shape[0])
    return PerturbedDelaySystem(
        A=A, B=B, E=E, FA=eye if 'A' in perturb else None, FB=eye if 'B' in perturb else None, T=td, name=name
    )


def _P(M: np.ndarray, gamma: float) -> np.ndarray:
    """P(γ) of (2.30)."""
    p, m = M.shape
    out = np.empty((2 * p, 2 * m))
    out[:p, :m] = M.real
    out[:p, m:] = -gamma * M.imag
    out[p:, :m] = M.imag / gamma
    out[p:, m:] = M.real
    return out


def mu_real(M: np.ndarray, tol: float = 1e-10) -> tuple[float, float]:
    """Real structured singular value μ_R(M) = inf_{γ∈(0,1]} σ_2(P(γ)) (Qiu et al. 1995).

    Returns (μ_R, γ*). σ_2(P(γ)) is unimodal in γ, so a bounded scalar search over log γ suffices.
    """
    M = np.atleast_2d(np.asarray(M, dtype=complex))
    if np.linalg.norm(M.imag) <= tol * max(1.0, float(np.linalg.norm(M.real))):
        return float(np.linalg.norm(M.real, 2)), 1.0
    if (
        min(M.shape) == 1
        and np.linalg.matrix_rank(np.vstack([M.real.ravel(), M.imag.ravel()]), tol=tol * np.abs(M).max()) < 2
    ):
        return 0.0, 0.0  # a complex multiple of a real vector times non-real phase: never singular

    def f(lg):
        return np.linalg.svd(_P(M, np.exp(lg)), compute_uv=False)[1]

    res = minimize_scalar(f, bounds=(np.log(1e-12), 0.0), method='bounded', options={'xatol': 1e-7})
    g1 = f(0.0)
    if g1 <= res.fun:
        return float(g1), 1.0
    return float(res.fun), float(np.exp(res.x))


def worst_perturbation(M: np.ndarray, mu: float, gamma: float) -> np.ndarray:
    """Minimum-norm real Δ with det(I - Δ M) = 0 (2.31): Δ = μ^{-1} [v1 v2][u1 u2]^+."""
    M = np.atleast_2d(np.asarray(M, dtype=complex))
    p, m = M.shape
    if gamma == 1.0 and np.linalg.norm(M.imag) <= 1e-10 * max(1.0, float(np.linalg.norm(M.real))):
        U, S, Vt = np.linalg.svd(M.real)
        return np.outer(Vt[0], U[:, 0]) / S[0]
    U, S, Vt = np.linalg.svd(_P(M, gamma))
    u, v = U[:, 1], Vt[1]
    Ut = np.column_stack([u[:p], u[p:]])  # p × 2
    Vm = np.column_stack([v[:m], v[m:]])  # m × 2
    return (Vm @ np.linalg.pinv(Ut)) / S[1]


@dataclass
class StabilityRadiusResult:
    radius: float
    critical_s: complex
    gamma: float
    mu: float
    worst_perturbation: np.ndarray
    delta_A: np.ndarray | None
    delta_B: np.ndarray | None
    nominal_abscissa: float
    verification: dict
    sweep: tuple  # (omega grid, μ_R values) for plotting


def _imag_zero_frequencies(sys: PerturbedDelaySystem, omegas: np.ndarray) -> list[float]:
    """Frequencies where G(jω) is real (every entry's imaginary part vanishes together)."""
    out = [0.0]
    if sys.G(1j * omegas[1]).size != 1:
        return out
    im = np.array([sys.G(1j * w)[0, 0].imag for w in omegas])
    for i in np.nonzero(np.sign(im[:-1]) * np.sign(im[1:]) < 0)[0]:
        out.append(float(brentq(lambda w: sys.G(1j * w)[0, 0].imag, omegas[i], omegas[i + 1], xtol=1e-13)))
    return out


def real_stability_radius(
    sys: PerturbedDelaySystem, omega_max: float | None = None, n_grid: int = 160, verify: bool = True
) -> StabilityRadiusResult:
    """r_R of (2.29) with s* = jω*, γ*, and the worst perturbation (2.31), verified by roots."""
    nominal = DelaySystem(A0=sys.A, A1=sys.B, T=sys.T)
    nom_roots = rightmost_roots(nominal, count=2, verify=False, origins=False)
    abscissa = float(nom_roots.roots[0].real)
    if abscissa >= 0:
        raise ValueError(f'the nominal system is not stable (rightmost root {nom_roots.roots[0]:.4g})')
    if omega_max is None:
        scale = np.linalg.norm(sys.A, 2) + np.linalg.norm(sys.B, 2) + 1.0
        omega_max = float(50.0 * scale)
    omegas = np.unique(np.concatenate([[0.0], np.geomspace(1e-3, omega_max, n_grid)]))
    mus = np.array([mu_real(sys.G(1j * w))[0] for w in omegas])
    candidates = [(mus[k], omegas[k]) for k in range(len(omegas))]
    # refine the largest local maxima of the sweep
    peaks = [k for k in range(1, len(omegas) - 1) if mus[k] >= mus[k - 1] and mus[k] >= mus[k + 1] and mus[k] > 0]
    for k in sorted(peaks, key=lambda k: -mus[k])[:6]:
        r = minimize_scalar(
            lambda w: -mu_real(sys.G(1j * w))[0],
            bounds=(omegas[k - 1], omegas[k + 1]),
            method='bounded',
            options={'xatol': 1e-10},
        )
        candidates.append((-r.fun, float(r.x)))
    for w in _imag_zero_frequencies(sys, omegas):
        candidates.append((mu_real(sys.G(1j * w))[0], w))
    mu_star, w_star = max(candidates, key=lambda c: c[0])
    if mu_star <= 0:
        raise ValueError('μ_R vanishes on the whole imaginary axis: no real perturbation destabilises')
    M = sys.G(1j * w_star)
    mu_star, gamma = mu_real(M)
    delta = worst_perturbation(M, mu_star, gamma)
    result = StabilityRadiusResult(
        radius=1.0 / mu_star,
        critical_s=complex(0.0, w_star),
        gamma=gamma,
        mu=mu_star,
        worst_perturbation=delta,
        delta_A=sys.split(delta)[0],
        delta_B=sys.split(delta)[1],
        nominal_abscissa=abscissa,
        verification={},
        sweep=(omegas, mus),
    )
    if verify:
        result.verification = verify_radius(sys, result)
    return result


def verify_radius(sys: PerturbedDelaySystem, res: StabilityRadiusResult) -> dict:
    """Independent check: 0.99 Δ* keeps every root in the LHP, 1.01 Δ* puts one in the RHP, and at
    1.00 Δ* a root sits on the imaginary axis at s*."""
    M = sys.G(res.critical_s)
    out: dict[str, Any] = {
        'norm_worst_perturbation': float(np.linalg.norm(res.worst_perturbation, 2)),
        'det_I_minus_delta_G': float(abs(np.linalg.det(np.eye(M.shape[1]) - res.worst_perturbation @ M))),
    }
    for scale in (0.99, 1.01):
        r = rightmost_roots(sys.perturbed(res.worst_perturbation, scale), count=2, verify=False, origins=False).roots[0]
        out[f'rightmost_root_at_{scale:.2f}'] = complex(r)
    crossing, ok, _ = newton_refine(sys.perturbed(res.worst_perturbation, 1.0), res.critical_s + 1e-3 * (1 + 1j))
    out['crossing_root_at_1.00'] = complex(crossing)
    out['crossing_matches_s_star'] = bool(ok and abs(crossing - res.critical_s) < 1e-5 * max(1, abs(res.critical_s)))
    out['passed'] = bool(
        out['rightmost_root_at_0.99'].real < 0 < out['rightmost_root_at_1.01'].real
        and out['crossing_matches_s_star']
        and abs(out['norm_worst_perturbation'] - res.radius) < 1e-6 * res.radius
    )
    return out


def perturbation_norm_from_parameters(
    d_kg: float, d_tau: float, kp=DISSERTATION_KP, kg=NOMINAL_KG, tau=NOMINAL_TAU
) -> dict:
    """Table 3.1 / 5.1: Δ_A (3.131), Δ_B (3.132) and ‖[Δ_A, Δ_B]‖_2 for given (Δ_Kg, Δ_τ)."""
    da = np.array([[0.0, 0.0], [0.0, 1.0 / tau - 1.0 / (tau + d_tau)]])
    db = np.array([[0.0, 0.0], [kp * kg / tau - kp * (kg + d_kg) / (tau + d_tau), 0.0]])
    return {'delta_A': da, 'delta_B': db, 'norm': float(np.linalg.norm(np.hstack([da, db]), 2))}

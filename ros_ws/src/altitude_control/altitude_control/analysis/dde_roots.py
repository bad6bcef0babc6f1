"""Characteristic roots of linear delay-differential equations (§3.2.5, §7.4.1).

The system is the (possibly neutral) single-delay DDE

    x'(t) - C x'(t - T) = A0 x(t) + A1 x(t - T),

with characteristic matrix  Δ(s) = s (I - C e^{-sT}) - A0 - A1 e^{-sT}.  Special cases:

* PV loop (3.111): s + (K_P + K_v s) e^{-sT} = 0  →  A0 = 0, A1 = -K_P, C = -K_v (neutral if K_v ≠ 0);
* reduced second-order P loop (3.127)/(3.130): τ s² + s + K_P K_g e^{-sT} = 0.

Method: the infinitesimal generator of the solution semigroup is discretised by Chebyshev
collocation on [-T, 0] (a generalised eigenvalue problem, which keeps the neutral boundary
condition exact for exponential eigenfunctions); every eigenvalue is then refined by Newton's
method on det Δ(s) (derivative through Jacobi's formula), and the number of roots inside the
searched rectangle is cross-checked with the argument principle.

For a neutral equation the spectrum contains root chains with Re s → ln|μ|/T for every
eigenvalue μ of C (for the PV loop μ = -K_v, so Re s → ln(K_v)/T_d, approached from the right).
``modulus_bound`` confines every root right of a line Re s = x (right of the chains) to a disc,
so an argument-principle count over that bounded rectangle proves which root is rightmost
(``prove_rightmost``); ``root_origins`` says whether it belongs to a chain.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg


@dataclass(frozen=True)
class DelaySystem:
    """x' - C x'(t-T) = A0 x + A1 x(t-T); matrices n×n (scalars accepted)."""

    A0: Any  # array_like; stored as an n×n float array
    A1: Any
    T: float
    C: Any = None
    name: str = ''

    def __post_init__(self):
        a0 = np.atleast_2d(np.asarray(self.A0, dtype=float))
        n = a0.shape[0]
        a1 = np.atleast_2d(np.asarray(self.A1, dtype=float))
        c = np.zeros((n, n)) if self.C is None else np.atleast_2d(np.asarray(self.C, dtype=float))
        for m, label in ((a0, 'A0'), (a1, 'A1'), (c, 'C')):
            if m.shape != (n, n) or not np.all(np.isfinite(m)):
                raise ValueError(f'{label} must be a finite {n}x{n} matrix, got shape {m.shape}')
        if not (np.isfinite(self.T) and self.T > 0):
            raise ValueError(f'delay T must be positive and finite, got {self.T}')
        object.__setattr__(self, 'A0', a0)
        object.__setattr__(self, 'A1', a1)
        object.__setattr__(self, 'C', c)

    @property
    def n(self) -> int:
        return self.A0.shape[0]

    @property
    def neutral(self) -> bool:
        return bool(np.any(self.C != 0))

    def characteristic_matrix(self, s: complex) -> np.ndarray:
        e = np.exp(-s * self.T)
        return s * (np.eye(self.n) - self.C * e) - self.A0 - self.A1 * e

    def characteristic_derivative(self, s: complex) -> np.ndarray:
        e = np.exp(-s * self.T)
        return np.eye(self.n) - self.C * e + self.T * e * (s * self.C + self.A1)

    def det(self, s):
        """det Δ(s), vectorised over an array of s."""
        s = np.asarray(s, dtype=complex)
        if self.n == 1:
            e = np.exp(-s * self.T)
            return s * (1.0 - self.C[0, 0] * e) - self.A0[0, 0] - self.A1[0, 0] * e
        e = np.exp(-s * self.T)[..., None, None]
        eye = np.eye(self.n)
        m = s[..., None, None] * (eye - self.C * e) - self.A0 - self.A1 * e
        return np.linalg.det(m)

    def chain_asymptotes(self) -> list[float]:
        """Re s of the neutral root chains: ln|μ|/T for the non-zero eigenvalues μ of C."""
        mu = np.linalg.eigvals(self.C)
        return sorted({float(np.log(abs(m)) / self.T) for m in mu if abs(m) > 1e-14}, reverse=True)


def pv_loop(kp: float, kv: float, td: float) -> DelaySystem:
    """PV loop (3.111): s + (K_P + K_v s) e^{-s T_d} = 0."""
    return DelaySystem(A0=0.0, A1=-kp, C=-kv, T=td, name=f'PV loop (3.111) Kp={kp} Kv={kv} Td={td}')


def second_order_p_loop(kp: float, kg: float, tau: float, td: float) -> DelaySystem:
    """Reduced second-order P loop (3.127) in the state form (3.130), x = [z, z']."""
    if tau <= 0:
        raise ValueError('tau must be positive')
    a0 = np.array([[0.0, 1.0], [0.0, -1.0 / tau]])
    a1 = np.array([[0.0, 0.0], [-kp * kg / tau, 0.0]])
    return DelaySystem(A0=a0, A1=a1, T=td, name=f'P loop (3.127) Kp={kp} Kg={kg} tau={tau} Td={td}')


def _cheb(N: int):
    """Chebyshev points x_j = cos(jπ/N) and differentiation matrix (Trefethen, Spectral Methods in MATLAB)."""
    j = np.arange(N + 1)
    x = np.cos(np.pi * j / N)
    c = np.where((j == 0) | (j == N), 2.0, 1.0) * (-1.0) ** j
    X = x[:, None] - x[None, :]
    D = np.outer(c, 1.0 / c) / (X + np.eye(N + 1))
    D -= np.diag(D.sum(axis=1))
    return x, D


def spectral_eigenvalues(sys: DelaySystem, N: int = 40) -> np.ndarray:
    """Eigenvalues of the Chebyshev collocation of the infinitesimal generator (N+1 nodes)."""
    n = sys.n
    _, D = _cheb(N)
    D = D * (2.0 / sys.T)  # θ = T (x - 1)/2 maps [-1, 1] onto [-T, 0]; θ_0 = 0, θ_N = -T
    size = (N + 1) * n
    L = np.kron(D, np.eye(n))
    M = np.eye(size)
    L[:n, :] = 0.0
    L[:n, :n] = sys.A0
    L[:n, -n:] = sys.A1
    M[:n, -n:] = -sys.C  # λ(φ(0) - C φ(-T)) = A0 φ(0) + A1 φ(-T)
    w = scipy.linalg.eigvals(L, M)
    return w[np.isfinite(w)]


def newton_refine(sys: DelaySystem, s0: complex, tol: float = 1e-12, maxiter: int = 50):
    """Newton on det Δ(s) with d/ds log det Δ = tr(Δ^{-1} Δ'). Returns (root, converged, |det|)."""
    with np.errstate(all='ignore'):
        return _newton(sys, complex(s0), tol, maxiter)


def _newton(sys, s, tol, maxiter):
    for _ in range(maxiter):
        Dm = sys.characteristic_matrix(s)
        try:
            step = 1.0 / np.trace(np.linalg.solve(Dm, sys.characteristic_derivative(s)))
        except np.linalg.LinAlgError:
            return s, True, 0.0
        if not np.isfinite(step):
            return s, False, np.inf
        s -= step
        if abs(step) < tol * max(1.0, abs(s)):
            break
    else:
        return s, False, float(abs(np.linalg.det(sys.characteristic_matrix(s))))
    return s, True, float(abs(np.linalg.det(sys.characteristic_matrix(s))))


def argument_principle_count(
    sys: DelaySystem, re_min: float, re_max: float, im_max: float, points_per_side: int = 4000
) -> int:
    """Number of zeros of det Δ inside the rectangle [re_min, re_max] × [-im_max, im_max].

    The phase of det Δ is unwrapped along the boundary; the sampling is refined until the
    largest phase step is below π/4, so the winding number is unambiguous.
    """
    m = points_per_side
    for _ in range(6):
        bottom = np.linspace(re_min, re_max, m, endpoint=False) - 1j * im_max
        right = re_max + 1j * np.linspace(-im_max, im_max, m, endpoint=False)
        top = np.linspace(re_max, re_min, m, endpoint=False) + 1j * im_max
        left = re_min + 1j * np.linspace(im_max, -im_max, m, endpoint=False)
        z = np.concatenate([bottom, right, top, left, bottom[:1]])
        f = sys.det(z)
        if np.any(f == 0):
            raise ValueError('a root lies on the contour; move the rectangle')
        dphi = np.angle(f[1:] / f[:-1])
        if np.max(np.abs(dphi)) < np.pi / 4:
            return int(round(dphi.sum() / (2 * np.pi)))
        m *= 2
    raise RuntimeError('argument principle: phase not resolved on the contour')


@dataclass
class RootsResult:
    roots: np.ndarray  # refined roots, decreasing real part (conjugates: +imag first)
    spectral_estimates: np.ndarray  # the collocation estimates they were refined from
    residuals: np.ndarray  # |det Δ(root)|
    neutral: bool
    chain_asymptotes: list = field(default_factory=list)
    verification: dict | None = None  # argument-principle proof that roots[0] is rightmost
    origins: list | None = None  # scalar systems: where each root comes from at K→0
    warning: str = ''  # e.g. a neutral chain at or right of the imaginary axis

    @property
    def verified(self) -> bool:
        return bool(self.verification and self.verification['proved'])

    @property
    def spectral_abscissa(self) -> float:
        return float(self.roots[0].real)


def modulus_bound(sys: DelaySystem, x: float) -> float:
    """Every root with Re s ≥ x satisfies |s| ≤ (‖A0‖ + ‖A1‖ e^{-xT}) / (1 - ‖C‖ e^{-xT}).

    (From s (I - C e^{-sT}) v = (A0 + A1 e^{-sT}) v and |e^{-sT}| ≤ e^{-xT}.)  Returns inf when
    ‖C‖ e^{-xT} ≥ 1, i.e. x is left of the neutral chain: no finite region then holds them all.
    """
    e = np.exp(-x * sys.T)
    q = np.linalg.norm(sys.C, 2) * e
    if q >= 1.0:
        return np.inf
    return float((np.linalg.norm(sys.A0, 2) + np.linalg.norm(sys.A1, 2) * e) / (1.0 - q))


def prove_rightmost(sys: DelaySystem, roots: np.ndarray, omega_cap: float = 2000.0) -> dict:
    """Prove that no root lies right of the found rightmost one(s).

    x_cut is set between the rightmost real part and the next one; ``modulus_bound`` gives a
    disc containing every root with Re s ≥ x_cut, and the argument principle on the rectangle
    [x_cut, Ω] × [-Ω, Ω] must count exactly the found roots right of x_cut.
    """
    re = np.sort(roots.real)[::-1]
    lower = re[re < re[0] - 1e-6]
    x_cut = float(0.5 * (re[0] + lower[0])) if len(lower) else float(re[0] - 0.5)
    omega = modulus_bound(sys, x_cut)
    out: dict[str, Any] = {
        'x_cut': x_cut,
        'omega': omega if np.isfinite(omega) else None,
        'expected': int(np.sum(roots.real > x_cut)),
        'counted': None,
        'proved': False,
    }
    if not np.isfinite(omega) or omega > omega_cap:
        out['reason'] = 'modulus bound too large to close the contour'
        return out
    omega = float(omega) * 1.01 + 1.0
    out['omega'] = omega
    out['counted'] = argument_principle_count(sys, x_cut, omega, omega)
    out['proved'] = out['counted'] == out['expected']
    return out


def root_origins(sys: DelaySystem, roots: np.ndarray, steps: int = 60) -> list[str]:
    """Scalar DDE: label each root by homotopy from t = 0 to 1 of s(1 - c e^{-sT}) - t(a0 + a1 e^{-sT}).

    At t = 0 the roots are s = 0 ('finite root') and the neutral chain (ln c + 2πjk)/T
    ('chain k'), or only s = 0 for a retarded equation.  Each root is continued backwards from
    t = 1 to t = 0 with Newton steps and matched to the closest root at t = 0.
    """
    a0, a1, c = _scalar_coefficients(sys)
    if c == 0:
        return ['retarded root' for _ in roots]  # all but one come from Re s = -inf at zero gain
    T = sys.T
    labels = []
    for r in roots:
        s = complex(r)
        ok = True
        for t in np.linspace(1.0, 0.0, steps + 1)[1:]:
            for _ in range(30):
                e = np.exp(-s * T)
                f = s * (1 - c * e) - t * (a0 + a1 * e)
                df = 1 - c * e + T * c * s * e + t * T * a1 * e
                ds = f / df
                s -= ds
                if abs(ds) < 1e-12 * max(1, abs(s)):
                    break
            if not np.isfinite(s) or s.real < -1e6:
                ok = False
                break
        if not ok:
            labels.append('undetermined')
        elif abs(s) < 1e-6:
            labels.append('finite root (s = 0 at zero loop gain)')
        elif c != 0:
            k = (s * T - np.log(complex(c))).imag / (2 * np.pi)
            labels.append(f'neutral chain, k = {int(round(k))}')
        else:
            labels.append('undetermined')
    return labels


def _scalar_coefficients(sys: DelaySystem):
    return float(sys.A0[0, 0]), float(sys.A1[0, 0]), float(sys.C[0, 0])


def rightmost_roots(
    sys: DelaySystem,
    count: int = 6,
    N: int = 40,
    im_max: float | None = None,
    verify: bool = True,
    origins: bool = True,
) -> RootsResult:
    """The rightmost characteristic roots of ``sys``, ordered by decreasing real part.

    ``im_max`` bounds the strip kept from the collocation (default ~N/(2T), where it is accurate);
    ``verify`` runs ``prove_rightmost`` (argument principle); ``origins`` labels the roots of a
    scalar equation by homotopy (finite root vs neutral chain k).
    """
    if im_max is None:
        im_max = 0.45 * N / sys.T
    est = spectral_eigenvalues(sys, N)
    est = est[np.abs(est.imag) < 1.3 * im_max]
    refined, start = [], []
    for e in est:
        r, ok, _ = newton_refine(sys, e)
        if ok and abs(r.imag) <= im_max and abs(r - e) < 0.5 + 0.1 * abs(e):
            refined.append(complex(r.real, 0.0) if abs(r.imag) < 1e-9 else r)
            start.append(e)
    if not refined:
        raise RuntimeError('no characteristic root converged; increase N')
    pairs = sorted(zip(refined, start), key=lambda p: (-round(p[0].real, 8), -p[0].imag))
    kept: list[complex] = []
    starts = []
    for r, e in pairs:
        if all(abs(r - u) > 1e-7 * max(1.0, abs(r)) for u in kept):
            kept.append(r)
            starts.append(e)
    roots = np.array(kept, dtype=complex)
    result = RootsResult(
        roots=roots[:count],
        spectral_estimates=np.array(starts[:count]),
        residuals=np.array([abs(np.linalg.det(sys.characteristic_matrix(r))) for r in roots[:count]]),
        neutral=sys.neutral,
        chain_asymptotes=sys.chain_asymptotes(),
    )
    if result.chain_asymptotes and result.chain_asymptotes[0] >= 0:
        result.warning = (
            f'a neutral root chain approaches Re s = {result.chain_asymptotes[0]:.4g} ≥ 0 '
            '(spectral radius of C ≥ 1): infinitely many roots lie at or right of the '
            'imaginary axis, the system is not stable for any delayed-state gain'
        )
    if verify:
        result.verification = prove_rightmost(sys, roots)
    if origins and sys.n == 1:
        result.origins = root_origins(sys, result.roots)
    return result

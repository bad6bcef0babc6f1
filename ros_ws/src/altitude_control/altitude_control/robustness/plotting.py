"""The stability / specification map over the first two varied axes, with the analytic boundaries."""

from __future__ import annotations

import math

import numpy as np

from . import boundaries
from .study import StudySpec

LABELS = {
    'delay': 'delay T_d [s]',
    'plant_gain': 'plant gain K_g',
    'time_constant': 'time constant τ [s]',
    'payload': 'payload [kg]',
    'noise_std': 'noise σ [m]',
    'kp': 'K_p',
    'kv': 'K_v',
    'kd': 'K_d',
    'gamma': 'γ',
}


def _plane(spec: StudySpec, n: int):
    ax, ay = spec.axes[0], spec.axes[1]
    xs, ys = np.linspace(ax.low, ax.high, n), np.linspace(ay.low, ay.high, n)
    return ax, ay, xs, ys


def plot_map(spec: StudySpec, table, path, title: str = '') -> dict:
    """Draw the map to ``path`` (PNG); returns what was overlaid."""
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    if len(spec.axes) < 2:
        raise ValueError('--plot needs two varied axes')
    ax_x, ax_y = spec.axes[0], spec.axes[1]
    x = np.asarray(table.column(ax_x.name).to_numpy(), float)
    y = np.asarray(table.column(ax_y.name).to_numpy(), float)
    stable = np.asarray(table.column('stable').to_pylist(), bool)
    meets = np.asarray(table.column('meets_spec').to_pylist(), bool)
    fig, ax = plt.subplots(figsize=(6.4, 5.0))
    size = max(2.0, min(30.0, 12000.0 / max(1, len(x))))
    for mask, colour, label in (
        (~stable, '#d62728', 'unstable'),
        (stable & ~meets, '#ff7f0e', 'stable, misses spec'),
        (meets, '#2ca02c', 'meets spec'),
    ):
        ax.scatter(
            x[mask], y[mask], s=size, c=colour, marker='s', linewidths=0, label=f'{label} ({100 * mask.mean():.1f} %)'
        )
    overlaid = []
    _, _, xs, ys = _plane(spec, 48)
    X, Y = np.meshgrid(xs, ys)
    pts = {ax_x.name: X.ravel(), ax_y.name: Y.ravel()}
    if boundaries.is_first_order_p(spec):
        margin = boundaries.p_loop_margin(spec, pts).reshape(X.shape)
        ax.contour(X, Y, margin, levels=[1.0], colors='k', linewidths=1.5)
        ax.plot([], [], 'k-', label='K·T_d = π/2' if spec.sampling == 'continuous' else 'discrete boundary')
        overlaid.append('analytic P-loop boundary')
    elif boundaries.dde_system(spec, {}) is not None:
        _, _, xc, yc = _plane(spec, 22)
        Xc, Yc = np.meshgrid(xc, yc)
        cpts = {ax_x.name: Xc.ravel(), ax_y.name: Yc.ravel()}
        alpha = np.array(
            [boundaries.spectral_abscissa(boundaries.dde_system(spec, cpts, i)) for i in range(Xc.size)]
        ).reshape(Xc.shape)
        alpha = np.where(np.isfinite(alpha), alpha, 10.0)
        if np.nanmin(alpha) < 0 < np.nanmax(alpha):
            ax.contour(Xc, Yc, alpha, levels=[0.0], colors='k', linewidths=1.5, linestyles='--')
            ax.plot([], [], 'k--', label='DDE root boundary')
            overlaid.append('DDE root boundary')
    ball = boundaries.radius_ball(spec)
    if ball is not None:
        r, norm, td0 = ball
        if 'delay' in (ax_x.name, ax_y.name):
            other = ax_y if ax_x.name == 'delay' else ax_x
            vals = np.linspace(other.low, other.high, 400)
            inside = np.array([norm({other.name: v})[0] < r for v in vals])
            if inside.any():
                seg = vals[inside]
                span = [seg.min(), seg.max()]
                xy = ([td0, td0], span) if ax_x.name == 'delay' else (span, [td0, td0])
                ax.plot(*xy, color='b', lw=3, label=f'stability-radius ball (r = {r:.3g}) at T_d = {td0:g} s')
                overlaid.append('stability radius (segment at the nominal delay)')
        else:
            N = np.array([norm(pts, i)[0] for i in range(X.size)]).reshape(X.shape)
            if N.min() < r:
                ax.contour(X, Y, N, levels=[r], colors='b', linewidths=2)
                ax.plot([], [], 'b-', label=f'stability-radius ball (r = {r:.3g})')
                overlaid.append('stability radius ball')
    ax.set_xlabel(LABELS.get(ax_x.name, ax_x.name))
    ax.set_ylabel(LABELS.get(ax_y.name, ax_y.name))
    ax.set_xlim(ax_x.low, ax_x.high)
    ax.set_ylim(ax_y.low, ax_y.high)
    ax.set_title(title or f'{spec.controller} on {spec.plant} ({spec.sampling}), {len(x)} samples', fontsize=10)
    ax.legend(fontsize=7, loc='best', framealpha=0.8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return {'plot': str(path), 'overlaid': overlaid}


def region_fractions(table, mask=None) -> dict:
    """Stable and spec fractions of a table (optionally of the rows ``mask``)."""
    stable = np.asarray(table.column('stable').to_pylist(), bool)
    meets = np.asarray(table.column('meets_spec').to_pylist(), bool)
    if mask is not None:
        stable, meets = stable[mask], meets[mask]
    n = len(stable)
    return {
        'samples': n,
        'stable': int(stable.sum()),
        'meets_spec': int(meets.sum()),
        'stable_fraction': float(stable.mean()) if n else math.nan,
        'spec_fraction': float(meets.mean()) if n else math.nan,
    }

"""Figures for the analysis CLI (matplotlib, Agg backend, written to PNG files)."""

from __future__ import annotations

import textwrap

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def _save(fig, path):
    """Write the PNG (the bounding box grown to hold the title and an outside legend); returns the path."""
    fig.savefig(path, dpi=110, bbox_inches='tight')
    plt.close(fig)
    return str(path)


def _finish(ax, title: str) -> None:
    """Wrapped title, grid, and the legend outside the axes, where it covers no data."""
    ax.set_title(textwrap.fill(title, 60))
    ax.grid(True, alpha=0.3)
    ax.legend(loc='upper left', bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, fontsize=8)


def _finish_s_plane(fig, ax, title: str, path) -> str:
    """Label the axes of a complex-plane (s-plane) plot, add the title and legend; returns the saved path."""
    ax.set_xlabel('Re s')
    ax.set_ylabel('Im s')
    _finish(ax, title)
    return _save(fig, path)


def spectrum(roots, path, title='', asymptotes=(), highlight=()):
    """Characteristic roots in the complex plane, like Figure 7.21."""
    fig, ax = plt.subplots(figsize=(6, 5))
    r = np.asarray(roots)
    ax.plot(r.real, r.imag, 'o', ms=4, label='characteristic roots')
    h = np.asarray(list(highlight), complex)
    if h.size:
        ax.plot(h.real, h.imag, 'r*', ms=12, label='rightmost roots')
    for a in asymptotes:
        ax.axvline(a, ls='--', color='gray', lw=1, label=f'neutral chain Re s → {a:.3f}')
    ax.axvline(0, color='k', lw=0.8, label='imaginary axis')
    return _finish_s_plane(fig, ax, title, path)


def lambert_curve(delays, roots, measured, path, title=''):
    fig, ax = plt.subplots(figsize=(6, 5))
    r = np.asarray(roots)
    sc = ax.scatter(r.real, r.imag, c=delays, s=6, cmap='viridis')
    fig.colorbar(sc, ax=ax, label='T_d [s]')
    ax.plot(measured.real, measured.imag, 'r*', ms=14, label='dominant root from M_o, t_p')
    return _finish_s_plane(fig, ax, title, path)


def radius_sweep(omegas, mus, w_star, path, title=''):
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.semilogx(np.maximum(omegas, 1e-3), mus, label='μ_R(G(jω))')
    ax.axvline(max(w_star, 1e-3), color='r', ls='--', label=f'ω* = {w_star:.4g} rad/s')
    ax.set_xlabel('ω [rad/s]')
    ax.set_ylabel('μ_R(G(jω))')
    _finish(ax, title)
    return _save(fig, path)


def time_series(t, series: dict, path, title='', ylabel='altitude [m]'):
    fig, ax = plt.subplots(figsize=(7, 4))
    for label, y in series.items():
        ax.plot(t, y, label=label)
    ax.set_xlabel('t [s]')
    ax.set_ylabel(ylabel)
    _finish(ax, title)
    return _save(fig, path)

"""Benchmark of the analysis core: Lambert-W delay estimate (target < 1 ms), rightmost DDE roots
(target < 100 ms), real stability radius (target < 1 s). Prints figures and ratios against a
baseline measured in the same process (one scipy primitive each method is built on).

    ./tools/with_env .venv/bin/python ros_ws/src/altitude_control/benchmarks/bench_analysis.py
"""

import time

import numpy as np
import scipy.linalg
from scipy.special import lambertw

from altitude_control.analysis import dde_roots, lambert_delay, stability_radius


def best_of(fn, repeat=5, number=1):
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return best


def row(name, seconds, target, baseline, base_name):
    print(
        f'{name:48s} {seconds * 1e3:9.3f} ms   target {target * 1e3:7.1f} ms  '
        f'({"OK" if seconds < target else "SLOW"}, {target / seconds:6.1f}x margin)   '
        f'{seconds / baseline:8.1f}x {base_name}'
    )


def main():
    print(f'{"case":48s} {"time":>12s}')
    base = best_of(lambda: lambertw(-0.4847 + 0j), number=200)
    row(
        'Lambert W estimate (M_o=2.3, t_p=3.055, K_P=1.31)',
        best_of(lambda: lambert_delay.estimate_delay(2.3, 3.055, 1.31), number=50),
        1e-3,
        base,
        'one lambertw call',
    )
    A = np.random.default_rng(0).normal(size=(41, 41))
    base = best_of(lambda: scipy.linalg.eigvals(A, np.eye(41)), number=20)
    for kv in (0.0, 0.3, 0.7):
        sys_ = dde_roots.pv_loop(2.0, kv, 0.37)
        row(
            f'rightmost roots PV K_v={kv} (collocation+Newton)',
            best_of(lambda sys_=sys_: dde_roots.rightmost_roots(sys_, verify=False, origins=False), number=10),
            0.1,
            base,
            '41x41 generalised eig',
        )
        row(
            '  + argument-principle proof, chain labels',
            best_of(lambda sys_=sys_: dde_roots.rightmost_roots(sys_), number=2),
            0.1,
            base,
            '41x41 generalised eig',
        )
    sys2 = dde_roots.second_order_p_loop(1.31, 0.9451, 0.1304, 0.37)
    row(
        'rightmost roots second-order loop (3.127), verified',
        best_of(lambda: dde_roots.rightmost_roots(sys2), number=5),
        0.1,
        base,
        '41x41 generalised eig',
    )
    for preset, pert in (('first-order', 'AB'), ('second-order', 'AB')):
        s = (
            stability_radius.first_order_preset(pert)
            if preset == 'first-order'
            else stability_radius.second_order_preset(pert)
        )
        M = s.G(1j * 2.0)
        base = best_of(lambda M=M: stability_radius.mu_real(M), number=20)
        row(
            f'stability radius {preset} {pert} (with 0.99/1.01 check)',
            best_of(lambda s=s: stability_radius.real_stability_radius(s), repeat=3),
            1.0,
            base,
            'one mu_R(G(jw)) evaluation',
        )


if __name__ == '__main__':
    main()

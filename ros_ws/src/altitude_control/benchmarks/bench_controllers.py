"""µs per controller step for every controller type, against the AR.Drone's Ts = 65 ms.

Run: ./tools/with_env .venv/bin/python ros_ws/src/altitude_control/benchmarks/bench_controllers.py

Baseline (same process): one bare Python call computing the P law ``kp * (r - y)``; the ratio
column is controller step time / baseline call time. The budget is 1 % of Ts = 650 µs.
"""

from __future__ import annotations

import math
import time

from altitude_control.controllers import CONTROLLER_TYPES, DEFAULT_SAMPLE_TIME
from altitude_control.node_defaults import DEFAULTS, controller_from_parameters

N = 20000


def _time_per_call(fn, n=N):
    best = math.inf
    for _ in range(5):
        t0 = time.perf_counter()
        fn(n)
        best = min(best, (time.perf_counter() - t0) / n)
    return best


def _baseline(n):
    kp = 2.0

    def law(y, r):
        return kp * (r - y)

    for k in range(n):
        law(0.001 * (k % 1000), 1.0)


def _controller_loop(kind):
    ctl = controller_from_parameters(dict(DEFAULTS, controller=kind))
    ctl.reset(0.0, 1.0)

    def run(n):
        update = ctl.update
        for k in range(n):
            update(0.001 * (k % 1000), 1.0)

    return run


def main():
    base = _time_per_call(_baseline)
    budget = 0.01 * DEFAULT_SAMPLE_TIME
    print(f'baseline (bare P-law call): {base * 1e6:.3f} µs')
    print(f'{"controller":<10} {"µs/step":>9} {"x baseline":>11} {"% of Ts":>9}')
    worst = 0.0
    for kind in CONTROLLER_TYPES:
        t = _time_per_call(_controller_loop(kind))
        worst = max(worst, t)
        print(f'{kind:<10} {t * 1e6:9.2f} {t / base:11.1f} {100 * t / DEFAULT_SAMPLE_TIME:9.4f}')
    print(f'worst {worst * 1e6:.2f} µs = {worst / budget:.4f} of the 1 %-of-Ts budget ({budget * 1e6:.0f} µs)')


if __name__ == '__main__':
    main()

"""Cost and accuracy of one online window fit vs the model's integration step ``fit_step``.

Baseline: fit_step = 0.002 s (delay_fit's own default), measured in the same process. Data: the
continuous loop (3.106), K_P = 1.31, T_d = 0.37 s, K_g = 0.9, four 0.6–0.8 m steps sampled at
T_s = 65 ms with 3 mm noise. Prints seconds per window, the combined estimate and its error.

    ./tools/with_env .venv/bin/python ros_ws/src/altitude_control/benchmarks/bench_online_delay.py
"""

import time

import numpy as np

from altitude_control.analysis.delay_fit import simulate_p_loop
from altitude_control.online_delay import EstimatorConfig, OnlineDelayEstimator

TS, KP, DELAY, GAIN = 0.065, 1.31, 0.37, 0.9


def record(seed=0):
    rng = np.random.default_rng(seed)
    levels = [1.0, 1.8, 1.0, 1.6, 0.9]
    t = np.arange(0.0, 5.0 * len(levels), TS)
    r = np.array(levels)[np.minimum((t // 5.0).astype(int), len(levels) - 1)]
    return t, r, simulate_p_loop(t, r, KP, DELAY, GAIN, 1.0, z0=1.0) + rng.normal(0, 0.003, len(t))


def run(fit_step, data, repeats=3):
    """Best of ``repeats`` seconds per window fit, and the combined estimate."""
    best = float('inf')
    for _ in range(repeats):
        est = OnlineDelayEstimator(EstimatorConfig(kp=KP, sample_time=TS, fit_step=fit_step))
        windows = []
        for t, r, z in zip(*data):
            windows += est.add_setpoint(t, r) + est.add_altitude(t, z)
        start = time.perf_counter()
        for w in windows:
            est.incorporate(est.fit(w))
        best = min(best, (time.perf_counter() - start) / len(windows))
    return best, est.estimate


def main():
    data = record()
    base, _ = run(0.002, data)
    print(
        f'{"fit_step [s]":>12} {"s/window":>9} {"ratio":>6} {"T_d [s]":>8} {"error [ms]":>10} '
        f'{"95 % half-width [ms]":>20} {"K_g":>6}'
    )
    for step in (0.002, 0.005, 0.01, 0.0325):
        cost, e = run(step, data)
        half = 0.5 * (e.delay_ci95[1] - e.delay_ci95[0])
        print(
            f'{step:12.4f} {cost:9.3f} {cost / base:6.2f} {e.delay:8.4f} {1e3 * (e.delay - DELAY):10.2f} '
            f'{1e3 * half:20.2f} {e.gain:6.3f}'
        )


if __name__ == '__main__':
    main()

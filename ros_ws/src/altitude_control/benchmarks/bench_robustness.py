"""Benchmark of ``altitude_analyze robustness`` on Dask, all in one run:

* samples/s on a LocalCluster with 1 and 2 worker processes, the speed-up and parallel efficiency
  (target: >= 1.7x from 1 to 2 workers on a 2-core machine) and the task overhead
  1 − Σ task compute / (workers × wall) (target < 5 %);
* the same tasks as a plain Python loop over the batch engine in this process (no Dask);
* python-control's ``input_output_response`` per sample (the PV loop on the reduced model with
  the delay as a 3rd-order Padé approximant, no saturation), on a subset, as samples/s.

The load average is printed before and after: on a shared machine the scaling figure is depressed
by other work.

    ./tools/with_env .venv/bin/python ros_ws/src/altitude_control/benchmarks/bench_robustness.py [--samples N]
"""

from __future__ import annotations

import argparse
import os
import time

import control
import numpy as np
from altitude_control.robustness import engine
from altitude_control.robustness.evaluate import evaluate_task
from altitude_control.robustness.study import StudySpec, parse_axis


def study(samples: int) -> StudySpec:
    return StudySpec(
        controller='pv',
        plant='reduced',
        axes=[parse_axis('delay=0.0:1.0'), parse_axis('plant_gain=0.3:3.0')],
        samples=samples,
        seed=1,
        duration=20.0,
        task_size=512,
    )


def python_control_per_sample(spec: StudySpec, count: int) -> float:
    """samples/s of one input_output_response per sample (PV, reduced model, Padé delay)."""
    values = spec.sample_values(0, count)
    t = np.arange(spec.n_control) * spec.control_period
    start = time.perf_counter()
    for i in range(count):
        kg, td = float(values['plant_gain'][i]), max(float(values['delay'][i]), 1e-3)
        plant = control.tf([kg], [spec.nominal_value('time_constant'), 1.0, 0.0])
        num, den = control.pade(td, 3)
        delayed = control.tf(num, den) * plant
        # PV: u = K_p (r − y) − K_v ẏ  →  y/r = K_p P / (1 + (K_p + K_v s) P)
        loop = 2.0 * control.feedback(delayed, control.tf([0.3, 2.0], [1.0]))
        control.input_output_response(control.ss(loop), t, np.ones_like(t))
    return count / (time.perf_counter() - start)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    # 64 tasks: 8192 left the 2-worker tail above 5 % overhead
    parser.add_argument('--samples', type=int, default=32768)
    args = parser.parse_args(argv)
    spec = study(args.samples)
    print(
        f'study: {spec.controller} on {spec.plant}, {spec.n_samples} samples in {spec.n_tasks} tasks of '
        f'{spec.samples_per_task}, {spec.duration:g} s each at T_s = {spec.control_period} s'
    )
    print(
        f'load average before: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} {os.getloadavg()[2]:.2f} '
        f'({os.cpu_count()} cores)'
    )
    runs = {}
    for workers in (1, 2):
        fig = engine.run_study(spec, engine.MemoryStore(), workers=workers, progress=False)
        runs[workers] = fig
        print(
            f'dask LocalCluster, {workers} worker(s): {fig["samples_per_s"]:8.1f} samples/s  '
            f'(run {fig["run_time_s"]:.1f} s, cluster start {fig["cluster_start_s"]:.1f} s, '
            f'task overhead {100 * fig["task_overhead"]:.2f} %)'
        )
    tasks = range(min(spec.n_tasks, 4))
    n_loop = sum(spec.task_range(t)[1] - spec.task_range(t)[0] for t in tasks)
    t0 = time.perf_counter()
    for t in tasks:
        evaluate_task(spec.to_dict(), t)
    loop_rate = n_loop / (time.perf_counter() - t0)
    print(f'plain Python loop over the batch engine ({n_loop} samples): {loop_rate:8.1f} samples/s')
    pc_rate = python_control_per_sample(spec, 12)
    print(f'python-control input_output_response per sample (12 samples): {pc_rate:8.2f} samples/s')
    speedup = runs[2]['samples_per_s'] / runs[1]['samples_per_s']
    print(
        f'speed-up 1 -> 2 workers: {speedup:.2f}x (target 1.7x: {"OK" if speedup >= 1.7 else "BELOW"}), '
        f'parallel efficiency {100 * speedup / 2:.1f} %'
    )
    worst = max(runs[w]['task_overhead'] for w in runs)
    print(f'task overhead: {100 * worst:.2f} % at worst (target 5 %: {"OK" if worst < 0.05 else "ABOVE"})')
    print(
        f'ratios: 1 worker / plain loop {runs[1]["samples_per_s"] / loop_rate:.2f}x, 2 workers / plain loop '
        f'{runs[2]["samples_per_s"] / loop_rate:.2f}x, 2 workers / python-control per sample '
        f'{runs[2]["samples_per_s"] / pc_rate:.0f}x, batch loop / python-control {loop_rate / pc_rate:.0f}x'
    )
    print(f'load average after: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} {os.getloadavg()[2]:.2f}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())

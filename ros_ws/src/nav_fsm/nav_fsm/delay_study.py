"""``nav_scenario --batch``: navigation under transport delay over random worlds, on Dask.

Every sample is one run of :func:`nav_fsm.scenario.run_scenario` in the seeded random world
:func:`nav_fsm.random_worlds.random_scenario` (seed + world index), with a transport delay on
``cmd_vel`` (the actuator), on the range sensors and odometry (the sensor path), or on both, and
a wheel ground-speed noise level (with it, the range sensors' configured noise). Sample
k = (world · n_delays + delay) · n_noises + noise, so its world, delay, noise and seed depend on
(arguments, k) alone. A task is a contiguous range of samples (by default one world with all its
conditions); tasks run on the engine of :mod:`altitude_control.robustness.engine` (a local Dask
cluster or ``--scheduler``) and are written as they finish (:mod:`altitude_control.robustness.results`).

Per sample: reached, time to goal, minimum clearance, collisions, path length, final position
error. The summary gives, per delay, the success rate, the mean time to goal of the successful
runs, the mean minimum clearance and the fraction of runs with a collision.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import time
from typing import Any
from dataclasses import dataclass, field

import numpy as np

DELAY_PATHS = ('both', 'cmd_vel', 'sensors')
RECORD_COLUMNS = (
    'sample',
    'task',
    'world',
    'delay',
    'noise_std',
    'reached',
    'time_to_goal',
    'min_clearance',
    'collisions',
    'path_length',
    'position_error',
)


@dataclass
class NavDelayStudy:
    worlds: int = 10
    seed: int = 0
    delays: list = field(default_factory=lambda: [0.0, 0.2, 0.4, 0.8])
    noises: list = field(default_factory=lambda: [0.0])
    delay_on: str = 'both'
    obstacles: int = 6
    time_limit: float = 150.0
    control_period: float = 0.05
    task_size: int | None = None
    key_prefix: str = 'nav-delay'

    def __post_init__(self):
        self.delays = [float(d) for d in self.delays]
        self.noises = [float(n) for n in self.noises]
        if not 1 <= self.worlds <= 10**7:
            raise ValueError('--worlds must be positive')
        if not self.delays or any(not (math.isfinite(d) and 0 <= d <= 5) for d in self.delays):
            raise ValueError('--delays must be a list of delays in [0, 5] s')
        if not self.noises or any(not (math.isfinite(n) and 0 <= n <= 1) for n in self.noises):
            raise ValueError('--noise must be a list of noise levels in [0, 1]')
        if self.delay_on not in DELAY_PATHS:
            raise ValueError(f'--delay-on must be one of {DELAY_PATHS}')
        if not (self.control_period > 0 and self.time_limit > 0 and self.obstacles >= 0):
            raise ValueError('need control_period > 0, time_limit > 0, obstacles >= 0')
        if self.task_size is not None and self.task_size < 1:
            raise ValueError('--task-size must be positive')

    @property
    def conditions(self) -> int:
        return len(self.delays) * len(self.noises)

    @property
    def n_samples(self) -> int:
        return self.worlds * self.conditions

    @property
    def samples_per_task(self) -> int:
        return int(self.task_size or self.conditions)

    @property
    def n_tasks(self) -> int:
        return int(math.ceil(self.n_samples / self.samples_per_task))

    def task_range(self, task: int) -> tuple[int, int]:
        k0 = task * self.samples_per_task
        return k0, min(self.n_samples, k0 + self.samples_per_task)

    def sample(self, k: int) -> tuple[int, float, float]:
        """(world index, delay, noise) of sample k."""
        world, rest = divmod(k, self.conditions)
        d, n = divmod(rest, len(self.noises))
        return world, self.delays[d], self.noises[n]

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    def fingerprint(self) -> str:
        return hashlib.sha256(json.dumps(self.to_dict(), sort_keys=True).encode()).hexdigest()


def evaluate_nav_task(spec_dict: dict, task: int) -> dict:
    """Run task ``task``'s samples; returns {'columns', 'compute_s'} like the altitude tasks."""
    from robot_common.robot_config import load_robot_config

    from .random_worlds import random_scenario
    from .scenario import run_scenario

    t0 = time.perf_counter()
    spec = NavDelayStudy(**spec_dict)
    config = load_robot_config()
    cols: dict[str, list] = {name: [] for name in RECORD_COLUMNS}
    scenarios = {}
    for k in range(*spec.task_range(task)):
        world, delay, noise = spec.sample(k)
        if world not in scenarios:
            scenarios[world] = random_scenario(
                spec.seed * 1000003 + world,
                obstacles=spec.obstacles,
                footprint_radius=config.footprint_radius,
                time_limit=spec.time_limit,
            )
        act = delay if spec.delay_on in ('both', 'cmd_vel') else 0.0
        sen = delay if spec.delay_on in ('both', 'sensors') else 0.0
        r = run_scenario(
            scenarios[world],
            config,
            control_period=spec.control_period,
            actuator_delay=act,
            sensor_delay=sen,
            noise_std=noise,
            sensor_noise=noise > 0,
            seed=spec.seed * 7919 + k,
            record=False,
        )
        row = (
            k,
            task,
            world,
            delay,
            noise,
            r.reached,
            math.nan if r.time_to_goal is None else r.time_to_goal,
            r.min_clearance,
            r.collisions,
            r.path_length,
            r.position_error,
        )
        for name, value in zip(RECORD_COLUMNS, row):
            cols[name].append(value)
    return {'columns': cols, 'compute_s': time.perf_counter() - t0}


def delay_curve(table, spec: NavDelayStudy) -> list[dict]:
    """Per (delay, noise): success rate, mean time to goal (successful runs), mean minimum
    clearance, fraction of runs with a collision."""
    delay = np.asarray(table.column('delay').to_numpy(), float)
    noise = np.asarray(table.column('noise_std').to_numpy(), float)
    reached = np.asarray(table.column('reached').to_pylist(), bool)
    ttg = np.asarray(table.column('time_to_goal').to_numpy(zero_copy_only=False), float)
    clearance = np.asarray(table.column('min_clearance').to_numpy(), float)
    collided = np.asarray(table.column('collisions').to_numpy(), float) > 0
    out = []
    for d in spec.delays:
        for n in spec.noises:
            m = (delay == d) & (noise == n)
            out.append(
                {
                    'delay': d,
                    'noise_std': n,
                    'runs': int(m.sum()),
                    'success_rate': float(reached[m].mean()) if m.any() else math.nan,
                    'mean_time_to_goal': float(np.nanmean(ttg[m & reached])) if (m & reached).any() else math.nan,
                    'mean_min_clearance': float(clearance[m].mean()) if m.any() else math.nan,
                    'collision_rate': float(collided[m].mean()) if m.any() else math.nan,
                }
            )
    return out


def plot_curve(curve: list[dict], path) -> None:
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
    for n in sorted({c['noise_std'] for c in curve}):
        rows = [c for c in curve if c['noise_std'] == n]
        d = [c['delay'] for c in rows]
        axes[0].plot(d, [100 * c['success_rate'] for c in rows], 'o-', label=f'noise {n:g}')
        axes[1].plot(d, [c['mean_time_to_goal'] for c in rows], 'o-')
        axes[2].plot(d, [100 * c['collision_rate'] for c in rows], 'o-')
    for ax, label in zip(axes, ('success rate [%]', 'mean time to goal [s]', 'runs with a collision [%]')):
        ax.set_xlabel('transport delay [s]')
        ax.set_ylabel(label)
        ax.grid(True)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def add_batch_arguments(parser) -> None:
    """The --batch options of nav_scenario (registered by scenario_cli)."""
    g = parser.add_argument_group('--batch: navigation under delay over random worlds (Dask)')
    g.add_argument('--batch', action='store_true', help='run the delay study instead of one scenario')
    g.add_argument('--worlds', type=int, default=10, help='random worlds')
    g.add_argument('--seed', type=int, default=0)
    g.add_argument('--delays', default='0,0.2,0.4,0.8', help='comma-separated transport delays [s]')
    g.add_argument('--delay-on', choices=DELAY_PATHS, default='both', help='cmd_vel, the sensors, or both')
    g.add_argument('--noise', default='0', help='comma-separated wheel-speed noise levels (range noise on if > 0)')
    g.add_argument('--obstacles', type=int, default=6)
    g.add_argument('--out', metavar='FILE.parquet|FILE.csv')
    g.add_argument('--resume', action='store_true')
    g.add_argument('--scheduler', metavar='tcp://HOST:PORT')
    g.add_argument('--workers', type=int)
    g.add_argument('--task-size', type=int)


def _floats(text, what):
    try:
        return [float(v) for v in text.split(',') if v.strip()]
    except ValueError:
        raise ValueError(f'{what} must be comma-separated numbers, got {text!r}') from None


def run_batch(args) -> dict:
    """Run the study the options describe; returns the summary (per-delay curve, run figures)."""
    from altitude_control.robustness import engine, results
    from altitude_control.robustness.study_store import open_store
    from robot_common.keywords import dataclass_from

    # worlds, seed, delay_on, obstacles, control_period and task_size are options of the field's name
    spec = dataclass_from(
        NavDelayStudy, args, delays=_floats(args.delays, '--delays'), noises=_floats(args.noise, '--noise')
    )
    if args.resume and not args.out:
        raise ValueError('--resume needs --out')
    store: Any = open_store(spec, args.out, args.resume)
    # NavDelayStudy offers the StudySpec interface the engine uses (tasks, fingerprint, to_dict)
    figures = engine.run_study(
        spec,  # type: ignore[arg-type]
        store,
        scheduler=args.scheduler,
        workers=args.workers,
        task_function=evaluate_nav_task,
    )
    table = results.read_records(args.out) if args.out else store.table()
    curve = delay_curve(table, spec)
    summary = {'samples': table.num_rows, 'worlds': spec.worlds, 'delay_on': spec.delay_on, 'curve': curve, **figures}
    if args.plot:
        plot_curve(curve, args.plot)
        summary['plot'] = args.plot
    return summary


def _finite_or_none(obj):
    """JSON has no NaN: non-finite floats become null."""
    if isinstance(obj, dict):
        return {k: _finite_or_none(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite_or_none(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def main(argv=None) -> int:
    """``nav_scenario --batch [options]`` (scenario_cli hands every --batch invocation here)."""
    import argparse
    import sys

    parser = argparse.ArgumentParser(prog='nav_scenario --batch', description=__doc__.split('\n\n')[0])
    add_batch_arguments(parser)
    parser.add_argument('--control-period', type=float, default=0.05, help='navigator period [s]')
    parser.add_argument('--json', action='store_true', help='print one JSON object')
    parser.add_argument('--plot', metavar='FILE.png', help='success rate, time to goal and collisions vs delay')
    args = parser.parse_args(argv)
    try:
        summary = run_batch(args)
    except (OSError, ValueError, RuntimeError) as exc:
        print(f'nav_scenario: error: {exc}', file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(_finite_or_none(summary), allow_nan=False))
    else:
        print(
            f'{summary["samples"]} runs in {summary["worlds"]} worlds on {summary["workers"]} workers '
            f'({summary["samples_per_s"]:.2f} runs/s), delay on {summary["delay_on"]}'
        )
        for c in summary['curve']:
            print(
                f'delay {c["delay"]:5.2f} s noise {c["noise_std"]:4.2f}: success {100 * c["success_rate"]:5.1f} %, '
                f'time to goal {c["mean_time_to_goal"]:6.1f} s, min clearance {c["mean_min_clearance"]:.3f} m, '
                f'collisions in {100 * c["collision_rate"]:5.1f} % of runs'
            )
    return 0

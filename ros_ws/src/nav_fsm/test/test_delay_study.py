"""nav_scenario --batch: sample k's world, delay and noise depend on k alone, a task's records are
reproducible, and the per-delay curve counts what the runs did."""

from __future__ import annotations

import math

import pyarrow as pa
import pytest
from nav_fsm import scenario_cli
from nav_fsm.delay_study import NavDelayStudy, delay_curve, evaluate_nav_task


def test_sample_layout_and_tasks():
    s = NavDelayStudy(worlds=3, delays=[0.0, 0.3], noises=[0.0, 0.05])
    assert s.n_samples == 12 and s.samples_per_task == 4 and s.n_tasks == 3
    assert [s.sample(k) for k in range(4, 8)] == [(1, 0.0, 0.0), (1, 0.0, 0.05), (1, 0.3, 0.0), (1, 0.3, 0.05)]
    assert NavDelayStudy(worlds=3, task_size=5).n_tasks == math.ceil(12 / 5)


def test_task_records_are_reproducible_and_the_curve_counts_them():
    spec = NavDelayStudy(worlds=1, seed=0, delays=[0.0, 0.3], time_limit=40.0)
    a = evaluate_nav_task(spec.to_dict(), 0)
    b = evaluate_nav_task(spec.to_dict(), 0)
    assert repr(a['columns']) == repr(b['columns'])  # NaN-safe, bit-exact floats
    cols = a['columns']
    assert cols['sample'] == [0, 1] and cols['delay'] == [0.0, 0.3]
    assert cols['reached'][0], 'the delay-free run must reach the goal in a solvable world'
    curve = delay_curve(pa.table(cols), spec)
    assert [c['runs'] for c in curve] == [1, 1]
    assert curve[0]['success_rate'] == 1.0
    assert curve[0]['mean_time_to_goal'] == pytest.approx(cols['time_to_goal'][0])
    assert curve[1]['success_rate'] == float(cols['reached'][1])


def test_batch_rejects_bad_options_with_one_line(capsys):
    assert scenario_cli.main(['--batch', '--delays', '0,x']) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and '--delays' in err[0]
    assert scenario_cli.main(['--batch', '--delays', '-1']) == 2
    assert '--delays' in capsys.readouterr().err

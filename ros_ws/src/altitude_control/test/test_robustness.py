"""altitude_analyze robustness: vectorised laws equal the scalar classes, records do not depend on
chunking, worker count or cluster, a killed worker loses nothing, --resume recomputes nothing
finished, and the first-order P loop's map agrees with its analytic bound."""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq
import pytest
from altitude_control import controllers
from altitude_control.robustness import boundaries, engine, results
from altitude_control.robustness.evaluate import (
    ScalarBank,
    StackedController,
    build_controllers,
    evaluate_task,
    probe_agrees,
)
from altitude_control.robustness.study import StudySpec, parse_axis

ORIGINAL_KINDS = ('p', 'pd', 'pv', 'lqr', 'mrac', 'pd_mrac', 'pv_mrac')


def small_spec(samples=240, task_size=30, **kw) -> StudySpec:
    """A few hundred PV-MRAC loops on the reduced model with delay, gain and noise varied."""
    base = dict(
        controller='pv_mrac',
        plant='reduced',
        axes=[parse_axis('delay=0.0:0.7'), parse_axis('plant_gain=0.4:2.5'), parse_axis('noise_std=0:0.02')],
        samples=samples,
        seed=3,
        duration=6.0,
        task_size=task_size,
    )
    base.update(kw)
    return StudySpec(**base)


def assert_same_records(a: pa.Table, b: pa.Table):
    assert a.column_names == b.column_names
    assert a.num_rows == b.num_rows
    for name in a.column_names:
        x, y = a.column(name).to_numpy(zero_copy_only=False), b.column(name).to_numpy(zero_copy_only=False)
        if x.dtype.kind == 'f':
            assert np.array_equal(x, y, equal_nan=True), name
        else:
            assert np.array_equal(x, y), name


def every_sample_once(table: pa.Table, n: int):
    assert sorted(table.column('sample').to_pylist()) == list(range(n))


# -- controllers: the stacked (vectorised) bank is the scalar classes, sample by sample ----------
@pytest.mark.parametrize('kind', controllers.CONTROLLER_TYPES)
def test_stacked_bank_equals_scalar_controllers(kind):
    from altitude_control.node_defaults import PARAMETERS

    gains = ('kp', 'kv', 'kd', 'ki', 'gamma')
    axes = [parse_axis('delay=0:0.5')] + [
        parse_axis(f'{g}=0.5:3' if g != 'gamma' else 'gamma=0.001:0.5') for g in gains if f'{kind}.{g}' in PARAMETERS
    ]
    spec = StudySpec(controller=kind, plant='reduced', axes=axes, samples=12, seed=5, saturation=0.8)
    values = spec.sample_values(0, 12)
    scalars = build_controllers(spec, values, 12, 1.0)
    if kind in ORIGINAL_KINDS:
        assert probe_agrees(lambda: build_controllers(spec, values, 12, 1.0))
    if not probe_agrees(lambda: build_controllers(spec, values, 12, 1.0)):
        pytest.skip(f'{kind} does not vectorise: the study runs it as scalar controllers')
    stacked, ref = StackedController(scalars), ScalarBank(build_controllers(spec, values, 12, 1.0))
    rng = np.random.default_rng(0)
    y = np.zeros(12)
    peak = 0.0
    for k in range(400):
        r = np.full(12, 1.0 if k < 250 else -0.5)
        a, b = stacked.update(y, r), ref.update(y, r)
        assert np.array_equal(a, b), k  # bit for bit
        y = y + 0.065 * a + 0.01 * rng.standard_normal(12)
        peak = max(peak, float(np.abs(a).max()))
    assert peak == pytest.approx(0.8)  # the saturation (and the MIT rule's frozen adaptation) was exercised


def test_task_records_do_not_depend_on_the_bank_or_the_chunk():
    spec = small_spec(samples=24, task_size=24, duration=3.0)
    whole = evaluate_task(spec.to_dict(), 0)
    assert whole['vectorised']
    halves = [evaluate_task(small_spec(samples=24, task_size=12, duration=3.0).to_dict(), t) for t in (0, 1)]
    for name, col in whole['columns'].items():
        if name == 'task':
            continue
        joined = halves[0]['columns'][name] + halves[1]['columns'][name]
        assert np.array_equal(np.array(col, float), np.array(joined, float), equal_nan=True), name
    # the same records through the scalar controllers
    import altitude_control.robustness.evaluate as ev

    orig = ev.probe_agrees
    ev.probe_agrees = lambda make, steps=120: False
    try:
        scalar = evaluate_task(spec.to_dict(), 0)
    finally:
        ev.probe_agrees = orig
    assert not scalar['vectorised']
    for name, col in whole['columns'].items():
        assert np.allclose(
            np.array(col, float), np.array(scalar['columns'][name], float), rtol=0, atol=1e-9, equal_nan=True
        ), name


def test_sample_parameters_and_noise_depend_only_on_the_index():
    a, b = small_spec(task_size=7), small_spec(task_size=50)
    assert a.fingerprint() != b.fingerprint()
    va = {k: np.concatenate([a.sample_values(*a.task_range(t))[k] for t in range(a.n_tasks)]) for k in ('delay',)}
    vb = {k: np.concatenate([b.sample_values(*b.task_range(t))[k] for t in range(b.n_tasks)]) for k in ('delay',)}
    assert np.array_equal(va['delay'], vb['delay'])
    assert np.array_equal(a.noise(17, 0.01), b.noise(17, 0.01))
    # Latin hypercube: one sample per stratum on every axis
    u = a.unit_points(0, a.n_samples)
    for j in range(u.shape[1]):
        assert sorted(np.floor(u[:, j] * a.n_samples).astype(int)) == list(range(a.n_samples))


def test_csv_store_resume_drops_a_torn_tail(tmp_path):
    spec = small_spec(samples=20, task_size=5, duration=2.0)
    sizes = {t: 5 for t in range(4)}
    out = tmp_path / 'r.csv'
    store = results.ResultStore(out, spec.to_dict(), spec.fingerprint(), sizes)
    for t in (0, 1):
        store.add(t, evaluate_task(spec.to_dict(), t)['columns'])
    with open(out, 'ab') as f:
        f.write(b'10,2,true,fal')  # the run was killed mid-line of task 2
    with pytest.raises(ValueError, match='exists'):
        results.ResultStore(out, spec.to_dict(), spec.fingerprint(), sizes)
    other = small_spec(samples=20, task_size=5, duration=2.0, seed=9)
    with pytest.raises(ValueError, match='different study'):
        results.ResultStore(out, other.to_dict(), other.fingerprint(), sizes, resume=True)
    again = results.ResultStore(out, spec.to_dict(), spec.fingerprint(), sizes, resume=True)
    assert again.done == {0, 1}
    for t in (2, 3):
        again.add(t, evaluate_task(spec.to_dict(), t)['columns'])
    again.finish()
    every_sample_once(results.read_records(out), 20)


# -- clusters ---------------------------------------------------------------------------------------
def _free_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


class ExplicitCluster:
    """``dask scheduler`` + ``dask worker`` processes on 127.0.0.1 (random free ports), as a user starts them."""

    def __init__(self):
        self.dask = shutil.which('dask')
        assert self.dask, 'the dask command is not on PATH (run under ./tools/with_env)'
        self.port = _free_port()
        self.address = f'tcp://127.0.0.1:{self.port}'
        self.scheduler = subprocess.Popen(
            [self.dask, 'scheduler', '--host', '127.0.0.1', '--port', str(self.port), '--no-dashboard'],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        self.workers = []
        from distributed import Client

        self.client = Client(self.address, timeout='60s')

    def add_worker(self):
        p = subprocess.Popen(
            [
                self.dask,
                'worker',
                self.address,
                '--nthreads',
                '1',
                '--no-nanny',
                '--no-dashboard',
                '--host',
                '127.0.0.1',
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        self.workers.append(p)
        self.client.wait_for_workers(len([w for w in self.workers if w.poll() is None]), timeout=120)
        return p

    def close(self):
        self.client.close()
        for p in [*self.workers, self.scheduler]:
            if p.poll() is None:
                p.terminate()
        for p in [*self.workers, self.scheduler]:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


@pytest.fixture(scope='module')
def cluster():
    c = ExplicitCluster()
    try:
        c.add_worker()
        c.add_worker()
        yield c
    finally:
        c.close()


@pytest.fixture(scope='module')
def reference():
    """The small study on a LocalCluster with one worker."""
    spec = small_spec()
    store = engine.MemoryStore()
    figures = engine.run_study(spec, store, workers=1, progress=False)
    assert figures['workers'] == 1 and figures['tasks_computed'] == spec.n_tasks == 8
    return store.table()


def test_identical_records_on_1_and_2_local_workers_and_an_explicit_cluster(reference, cluster):
    spec = small_spec()
    every_sample_once(reference, spec.n_samples)
    assert 0 < sum(reference.column('stable').to_pylist()) < spec.n_samples  # the map has both regions
    two = engine.MemoryStore()
    assert engine.run_study(spec, two, workers=2, progress=False)['workers'] == 2
    assert_same_records(reference, two.table())
    explicit = engine.MemoryStore()
    figures = engine.run_study(spec, explicit, scheduler=cluster.address, progress=False)
    assert figures['workers'] == 2
    assert_same_records(reference, explicit.table())


def test_p_loop_map_matches_the_analytic_bound(cluster):
    """(3.106) continuous, and the sampled loop against its discrete boundary: >= 99.5 % of the
    samples outside ±2 % of the critical gain are classified as the bound says."""
    for sampling, step, n in (('continuous', 0.002, 240), ('sampled', 0.001, 160)):
        spec = StudySpec(
            controller='p',
            plant='first_order',
            sampling=sampling,
            step=step,
            saturation=0.0,
            axes=[parse_axis('delay=0.2:1.0'), parse_axis('kp=0.5:7')],
            samples=n,
            seed=11,
            duration=20.0,
        )
        store = engine.MemoryStore()
        engine.run_study(spec, store, client=cluster.client, progress=False)
        table = store.table()
        values = {a.name: table.column(a.name).to_numpy() for a in spec.axes}
        margin = boundaries.p_loop_margin(spec, values)
        stable = np.array(table.column('stable').to_pylist())
        outside = np.abs(margin - 1) > 0.02
        assert outside.sum() >= 0.9 * n and 0.2 < (margin < 1).mean() < 0.8
        agreement = (stable[outside] == (margin[outside] < 1)).mean()
        assert agreement >= 0.995, (sampling, agreement)
    # the discrete boundary differs from pi/2 (the tool states which one it uses)
    assert boundaries.sampled_p_critical_gain(0.39, 0.065) * 0.39 < np.pi / 2 * 0.95


def test_killed_worker_loses_nothing(reference, cluster):
    spec = small_spec()
    victim = cluster.workers[-1]
    killed = []

    def on_task(task, done):
        if not killed:
            victim.send_signal(signal.SIGKILL)
            victim.wait(timeout=30)
            killed.append(task)

    store = engine.MemoryStore()
    engine.run_study(spec, store, client=cluster.client, progress=False, on_task=on_task)
    assert killed and victim.returncode is not None
    table = store.table()
    every_sample_once(table, spec.n_samples)
    assert_same_records(reference, table)
    cluster.add_worker()  # back to two for the next test


def test_resume_after_a_kill_recomputes_nothing_finished(tmp_path, cluster):
    spec = small_spec(samples=480)
    out = tmp_path / 'study.parquet'
    args = [
        'robustness',
        '--controller',
        'pv_mrac',
        '--plant',
        'reduced',
        '--vary',
        'delay=0.0:0.7',
        '--vary',
        'plant_gain=0.4:2.5',
        '--vary',
        'noise_std=0:0.02',
        '--samples',
        '480',
        '--seed',
        '3',
        '--duration',
        '6',
        '--task-size',
        '30',
        '--out',
        str(out),
        '--scheduler',
        cluster.address,
        '--json',
    ]
    proc = subprocess.Popen(
        [sys.executable, '-m', 'altitude_control.analyze_cli', *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    parts = out.with_name(out.name + '.parts')
    deadline = time.monotonic() + 180
    while len(list(parts.glob('task-*.parquet'))) < 2:
        assert proc.poll() is None and time.monotonic() < deadline, 'the study did not start writing'
        time.sleep(0.01)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    finished = sorted(parts.glob('task-*.parquet'))
    assert 2 <= len(finished) < spec.n_tasks, 'killed too late to test --resume'
    before = {f.name: f.read_bytes() for f in finished}
    partial = results.read_records(out)  # the partial state is readable
    assert partial.num_rows == 30 * len(finished)
    captured = subprocess.run(
        [sys.executable, '-m', 'altitude_control.analyze_cli', *args, '--resume'],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert captured.returncode == 0, captured.stderr
    summary = json.loads(captured.stdout)
    assert summary['tasks_resumed'] == len(finished)
    assert summary['tasks_computed'] == spec.n_tasks - len(finished)
    assert not parts.exists()
    table = results.read_records(out)
    every_sample_once(table, 480)
    store = engine.MemoryStore()
    engine.run_study(spec, store, client=cluster.client, progress=False)
    assert_same_records(store.table(), table)
    resumed = pa.concat_tables([pq.read_table(pa.BufferReader(b)) for b in before.values()])
    kept = table.filter(pc.is_in(table.column('task'), value_set=resumed.column('task').unique()))
    assert_same_records(resumed.sort_by('sample'), kept)  # the finished tasks' records were kept as they were


def test_cli_rejects_bad_input_with_one_line(tmp_path, capsys):
    from altitude_control import analyze_cli

    base = ['robustness', '--controller', 'p', '--plant', 'first_order', '--samples', '10']
    for extra, message in (
        (['--vary', 'delay=1:0'], 'LO < HI'),
        (['--vary', 'kv=0:1'], 'does not apply'),
        (['--vary', 'wind=0:1'], 'cannot vary'),
        (['--vary', 'delay=0:1', '--out', str(tmp_path / 'x.txt')], '.parquet or .csv'),
        (['--vary', 'delay=0:1', '--resume'], 'needs --out'),
    ):
        assert analyze_cli.main(base + extra) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and message in err[0], err
    assert os.listdir(tmp_path) == []

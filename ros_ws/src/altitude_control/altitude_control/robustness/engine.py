"""Running a study's tasks on Dask (``distributed``): a local cluster by default, any cluster by address.

* Default: :class:`distributed.LocalCluster` with one single-threaded worker process per core on
  127.0.0.1 (no dashboard), started and stopped here.
* ``scheduler='tcp://HOST:PORT'``: an existing cluster, started in the workspace environment with
  Dask's own commands (``./tools/with_env dask scheduler --host H --port P`` and
  ``./tools/with_env dask worker tcp://H:P``). Before submitting, every worker's copy of the study
  code is compared with the client's (SHA-256 of the altitude_control and quad_sim sources): a
  worker on another commit would compute other numbers.

Tasks are submitted with keys derived from the study's fingerprint and ``retries``; a worker that
dies takes its running tasks with it and the scheduler runs them again elsewhere (Dask's own
recovery), so every task's result arrives exactly once. Results stream back with
``as_completed`` and are written as they arrive (:mod:`.results`).
"""

from __future__ import annotations

import contextlib
import hashlib
import logging
import os
import sys
import time
from pathlib import Path

from .evaluate import evaluate_task
from .study import StudySpec


def code_fingerprint() -> str:
    """SHA-256 over the Python sources of altitude_control, quad_sim and nav_fsm (what a task runs)."""
    import importlib

    h = hashlib.sha256()
    for name in ('altitude_control', 'quad_sim', 'nav_fsm'):
        try:
            package = importlib.import_module(name)
        except ImportError:
            h.update(f'{name} missing'.encode())
            continue
        root = Path(str(package.__file__)).resolve().parent
        for f in sorted(root.rglob('*.py')):
            h.update(str(f.relative_to(root)).encode())
            h.update(f.read_bytes())
    return h.hexdigest()


@contextlib.contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None):
    """A connected ``distributed.Client``: to ``scheduler`` or to a LocalCluster it starts and stops."""
    from distributed import Client, LocalCluster

    if scheduler:
        client = Client(scheduler, timeout='30s')
        try:
            yield client
        finally:
            client.close()
        return
    n = workers or os.cpu_count() or 1
    if n < 1:
        raise ValueError('--workers must be positive')
    cluster = LocalCluster(
        n_workers=n,
        threads_per_worker=1,
        processes=True,
        host='127.0.0.1',
        dashboard_address='127.0.0.1:0',
        silence_logs=logging.CRITICAL,
    )
    client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


def check_worker_code(client) -> None:
    """Raise RuntimeError if a worker runs other study code than this client."""
    ours = code_fingerprint()
    theirs = client.run(code_fingerprint)
    other = sorted(w for w, fp in theirs.items() if fp != ours)
    if other:
        raise RuntimeError(
            f'workers {other} run other altitude_control/quad_sim sources than this client: '
            f'start them from a checkout of the same commit (make build, then ./tools/with_env '
            f'dask worker ...)'
        )


class MemoryStore:
    """The records of a run without --out, kept in memory."""

    def __init__(self):
        self.done, self.columns = set(), {}

    def add(self, task, columns):
        if task in self.done:
            return
        self.done.add(task)
        for k, v in columns.items():
            self.columns.setdefault(k, []).extend(v)

    def finish(self):
        pass

    def table(self):
        import pyarrow as pa

        return pa.table(self.columns).sort_by('sample') if self.columns else None


def run_study(
    spec: StudySpec,
    store=None,
    client=None,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: bool | None = None,
    on_task=None,
    task_function=evaluate_task,
) -> dict:
    """Run every task of ``spec`` not yet in ``store`` (a :class:`ResultStore` or MemoryStore).

    ``spec``: anything with ``n_tasks``, ``task_range(task)``, ``fingerprint()`` and ``to_dict()``
    (a StudySpec, or nav_fsm's delay study); ``task_function(spec_dict, task)`` returns
    {'columns': {name: list}, 'compute_s': float} (default: :func:`evaluate_task`).

    ``client``: an existing Client (else one from :func:`dask_client`); ``progress``: a bar on
    stderr (default: only on a terminal); ``on_task(task, done_count)``: called after each task is
    stored. Returns the run's figures: tasks (total / computed / resumed), workers, wall times,
    compute time, samples/s and the task overhead 1 − Σ compute / (workers · wall).
    """
    store = store if store is not None else MemoryStore()
    resumed = set(store.done)
    todo = [t for t in range(spec.n_tasks) if t not in resumed]
    t0 = time.perf_counter()
    with contextlib.nullcontext(client) if client is not None else dask_client(scheduler, workers) as c:
        started = time.perf_counter()
        if scheduler:
            check_worker_code(c)
        n_workers = (
            len(c.scheduler_info(n_workers=-1)['workers']) if _has_n_workers(c) else len(c.scheduler_info()['workers'])
        )
        compute, vectorised = 0.0, set()
        computed = 0
        bar = None
        if progress if progress is not None else sys.stderr.isatty():
            from tqdm import tqdm

            bar = tqdm(total=spec.n_tasks, initial=len(resumed), unit='task', desc='robustness', file=sys.stderr)
        t_submit = time.perf_counter()
        if todo:
            from distributed import as_completed

            prefix = f'{getattr(spec, "key_prefix", "robustness")}-{spec.fingerprint()[:16]}'
            spec_dict = spec.to_dict()
            futures = c.map(
                task_function, [spec_dict] * len(todo), todo, key=[f'{prefix}-{t}' for t in todo], retries=3, pure=False
            )
            task_of = {f.key: t for f, t in zip(futures, todo)}
            for future in as_completed(futures):
                out = future.result()
                task = task_of[future.key]
                store.add(task, out['columns'])
                compute += out['compute_s']
                vectorised.add(bool(out.get('vectorised', False)))
                computed += 1
                future.release()
                if bar is not None:
                    bar.update(1)
                if on_task is not None:
                    on_task(task, len(store.done))
        t_end = time.perf_counter()
        if bar is not None:
            bar.close()
    store.finish()
    run_wall = t_end - t_submit
    computed_samples = sum(spec.task_range(t)[1] - spec.task_range(t)[0] for t in todo)
    return {
        'tasks': spec.n_tasks,
        'tasks_computed': computed,
        'tasks_resumed': len(resumed),
        'samples_per_task': spec.samples_per_task,
        'workers': n_workers,
        'wall_time_s': time.perf_counter() - t0,
        'cluster_start_s': started - t0,
        'run_time_s': run_wall,
        'compute_time_s': compute,
        'samples_per_s': computed_samples / run_wall if run_wall > 0 and computed_samples else 0.0,
        'task_overhead': (1.0 - compute / (n_workers * run_wall)) if run_wall > 0 and computed and n_workers else None,
        'vectorised': (vectorised.pop() if len(vectorised) == 1 else None) if vectorised else None,
    }


def _has_n_workers(client) -> bool:
    import inspect

    return 'n_workers' in inspect.signature(client.scheduler_info).parameters

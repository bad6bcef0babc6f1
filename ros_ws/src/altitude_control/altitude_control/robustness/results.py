"""Result files of a study: every sample's record, written as the tasks finish.

* ``FILE.parquet``: while the study runs, each finished task is one Parquet file in the directory
  ``FILE.parquet.parts/`` (written to a temporary name, then renamed: a part is complete or absent),
  next to the study description ``study.json``. A run killed midway leaves that directory, which
  Parquet readers open as one table (``pyarrow.parquet.read_table(dir)``, ``pandas.read_parquet``)
  and :func:`read_records` reads. When the last task is in, the parts are merged into
  ``FILE.parquet`` (sorted by sample, the study in its key-value metadata) and removed.
* ``FILE.csv``: each finished task's rows are appended and flushed (one header line); the study
  description is ``FILE.csv.study.json``. A killed run leaves a CSV whose last line may be torn;
  ``--resume`` keeps only complete tasks.

``--resume`` reopens the partial state, checks that it belongs to the same study (SHA-256 of the
spec), and reports the finished tasks, which are not computed again.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.csv as pacsv
import pyarrow.parquet as pq

STUDY_KEY = b'altitude_control.robustness.study'


def _table(columns: dict) -> pa.Table:
    return pa.table({k: pa.array(v) for k, v in columns.items()})


def _format(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix not in ('.parquet', '.csv'):
        raise ValueError(f'--out must end in .parquet or .csv, got {path}')
    return suffix[1:]


class ResultStore:
    """Incremental writer of one study's records (see the module docstring)."""

    def __init__(self, path, study: dict, fingerprint: str, task_sizes: dict, resume: bool = False):
        self.path = Path(path)
        self.format = _format(self.path)
        self.study = {'fingerprint': fingerprint, 'spec': study}
        self.task_sizes = task_sizes  # task id → number of samples
        self.done: set[int] = set()
        self.parts = self.path.with_name(self.path.name + '.parts')
        self.meta = (
            self.parts / 'study.json'
            if self.format == 'parquet'
            else self.path.with_name(self.path.name + '.study.json')
        )
        if resume:
            self._reopen()
        else:
            if self.path.exists() or self.parts.exists():
                raise ValueError(
                    f'{self.path} (or its partial state) exists: pass --resume to complete it, or remove it'
                )
            self._start()

    # -- state -----------------------------------------------------------------------------------
    def _start(self):
        if self.format == 'parquet':
            self.parts.mkdir(parents=True)
        else:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        self._write_meta()

    def _write_meta(self):
        tmp = self.meta.with_name(self.meta.name + '.tmp')
        tmp.write_text(json.dumps(self.study, indent=1, sort_keys=True))
        os.replace(tmp, self.meta)

    def _check_meta(self, found: dict, where):
        if found.get('fingerprint') != self.study['fingerprint']:
            raise ValueError(
                f'{where} belongs to a different study (other arguments or seed); '
                f'remove it or rerun the original command'
            )

    def _reopen(self):
        if self.format == 'parquet' and self.path.exists() and not self.parts.exists():
            meta = pq.read_schema(self.path).metadata or {}
            self._check_meta(json.loads(meta.get(STUDY_KEY, b'{}')), self.path)
            tasks = pq.read_table(self.path, columns=['task']).column('task').to_pylist()
            self.done = {t for t in set(tasks) if tasks.count(t) == self.task_sizes.get(t)}
            self.complete_file = True
            return
        self.complete_file = False
        if not self.meta.exists():
            raise ValueError(f'nothing to resume: {self.meta} not found')
        self._check_meta(json.loads(self.meta.read_text()), self.meta)
        if self.format == 'parquet':
            for part in sorted(self.parts.glob('task-*.parquet')):
                task = int(part.stem.split('-')[1])
                try:
                    rows = pq.read_metadata(part).num_rows
                except (OSError, pa.ArrowInvalid):
                    rows = -1
                if rows == self.task_sizes.get(task):
                    self.done.add(task)
                else:
                    part.unlink()
            return
        if not self.path.exists():
            return
        table = _read_csv(self.path)
        if table is None:
            self.path.unlink()
            return
        tasks = table.column('task').to_pylist()
        counts = {t: tasks.count(t) for t in set(tasks)}
        self.done = {t for t, c in counts.items() if c == self.task_sizes.get(t)}
        if len(self.done) != len(counts) or not self.path.read_bytes().endswith(b'\n'):
            keep = pc.is_in(table.column('task'), value_set=pa.array(sorted(self.done), pa.int64()))
            _write_csv_atomic(table.filter(keep), self.path)

    # -- writing ---------------------------------------------------------------------------------
    def add(self, task: int, columns: dict) -> None:
        """Persist one finished task's records (a task already stored is ignored)."""
        if task in self.done:
            return
        table = _table(columns)
        if self.format == 'parquet':
            part = self.parts / f'task-{task:06d}.parquet'
            tmp = part.with_name(part.name + '.tmp')
            pq.write_table(table, tmp)
            os.replace(tmp, part)
        else:
            header = not self.path.exists() or self.path.stat().st_size == 0
            with open(self.path, 'ab') as f:
                pacsv.write_csv(table, f, pacsv.WriteOptions(include_header=header))
                f.flush()
                os.fsync(f.fileno())
        self.done.add(task)

    def finish(self) -> None:
        """All tasks are in: write the final file sorted by sample (atomically)."""
        if getattr(self, 'complete_file', False):
            return
        table = read_records(self.path)
        table = table.sort_by('sample')
        if self.format == 'parquet':
            meta = dict(table.schema.metadata or {})
            meta[STUDY_KEY] = json.dumps(self.study, sort_keys=True).encode()
            tmp = self.path.with_name(self.path.name + '.tmp')
            pq.write_table(table.replace_schema_metadata(meta), tmp)
            os.replace(tmp, self.path)
            shutil.rmtree(self.parts)
        else:
            _write_csv_atomic(table, self.path)


def _read_csv(path: Path):
    """The CSV's complete rows (a torn last line is dropped); None if it has no header yet."""
    data = path.read_bytes()
    if b'\n' not in data:
        return None
    data = data[: data.rfind(b'\n') + 1]
    try:
        return pacsv.read_csv(pa.BufferReader(data))
    except pa.ArrowInvalid:
        lines = data.split(b'\n')
        return pacsv.read_csv(pa.BufferReader(b'\n'.join(lines[:-2]) + b'\n'))


def _write_csv_atomic(table: pa.Table, path: Path) -> None:
    tmp = path.with_name(path.name + '.tmp')
    pacsv.write_csv(table, tmp)
    os.replace(tmp, path)


def read_records(path) -> pa.Table:
    """Every record of a study file: the final Parquet/CSV, or the partial state of a killed run."""
    path = Path(path)
    fmt = _format(path)
    parts = path.with_name(path.name + '.parts')
    if fmt == 'parquet':
        if parts.exists():
            files = sorted(parts.glob('task-*.parquet'))
            if not files:
                raise ValueError(f'{parts} holds no finished task yet')
            return pa.concat_tables([pq.read_table(f) for f in files])
        if not path.exists():
            raise FileNotFoundError(f'{path} not found')
        return pq.read_table(path)
    if not path.exists():
        raise FileNotFoundError(f'{path} not found')
    table = _read_csv(path)
    if table is None:
        raise ValueError(f'{path} holds no record yet')
    return table

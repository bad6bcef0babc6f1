"""Where a study run's records go, for every CLI that runs a study on the engine.

``altitude_analyze robustness`` and nav_fsm's delay study both write to the file named by
``--out`` (completed with ``--resume``) or keep the records in memory.
"""

from __future__ import annotations

from typing import Protocol

from .engine import MemoryStore
from .results import ResultStore


class TaskedStudy(Protocol):
    """What a study offers the store: its tasks, its description and its fingerprint."""

    @property
    def n_tasks(self) -> int: ...

    def task_range(self, task: int) -> tuple[int, int]: ...

    def to_dict(self) -> dict: ...

    def fingerprint(self) -> str: ...


def open_store(spec: TaskedStudy, out: str | None, resume: bool = False) -> ResultStore | MemoryStore:
    """A :class:`ResultStore` writing ``spec``'s records to ``out``, or a :class:`MemoryStore` without it.

    Returns the store; raises ValueError as ResultStore does (an existing ``out`` without
    ``resume``, a partial file that does not belong to ``spec``).
    """
    if not out:
        return MemoryStore()
    sizes = {t: spec.task_range(t)[1] - spec.task_range(t)[0] for t in range(spec.n_tasks)}
    return ResultStore(out, spec.to_dict(), spec.fingerprint(), sizes, resume=resume)

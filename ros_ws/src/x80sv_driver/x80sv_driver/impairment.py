"""Seeded datagram impairments for the emulator: loss, duplication, reordering, delay, corruption."""

from __future__ import annotations

import heapq
import itertools
import math
import random
from dataclasses import dataclass


@dataclass(frozen=True)
class ImpairmentSpec:
    loss: float = 0.0          # probability a datagram is dropped
    duplicate: float = 0.0     # probability it is sent twice
    reorder: float = 0.0       # probability it is held back and sent after the next one
    delay: float = 0.0         # constant one-way delay [s]
    jitter: float = 0.0        # extra uniform delay in [0, jitter] s
    corrupt: float = 0.0       # probability that 1–3 of its bytes are replaced

    def __post_init__(self):
        for name in ('loss', 'duplicate', 'reorder', 'corrupt'):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0.0 <= value <= 1.0):
                raise ValueError(f'{name} must be a probability in [0, 1], got {value}')
        for name in ('delay', 'jitter'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f'{name} must be >= 0 s, got {value}')


class ImpairedChannel:
    """Queue of outgoing datagrams: :meth:`submit` at ``now``, :meth:`due` returns what to send."""

    def __init__(self, spec: ImpairmentSpec = ImpairmentSpec(), seed: int = 0):
        self.spec = spec
        self.rng = random.Random(seed)
        self._queue: list = []
        self._order = itertools.count()
        self._held: bytes | None = None
        self.stats = {'submitted': 0, 'lost': 0, 'duplicated': 0, 'reordered': 0, 'corrupted': 0}

    def submit(self, datagram: bytes, now: float):
        s, rng = self.spec, self.rng
        self.stats['submitted'] += 1
        if rng.random() < s.loss:
            self.stats['lost'] += 1
            return
        if rng.random() < s.corrupt and datagram:
            data = bytearray(datagram)
            for _ in range(rng.randint(1, 3)):
                data[rng.randrange(len(data))] = rng.randrange(256)
            datagram = bytes(data)
            self.stats['corrupted'] += 1
        copies = 2 if rng.random() < s.duplicate else 1
        if copies == 2:
            self.stats['duplicated'] += 1
        if self._held is None and rng.random() < s.reorder:
            self._held = datagram            # goes out right after the next datagram
            self.stats['reordered'] += 1
            return
        for _ in range(copies):
            self._push(datagram, now)
        if self._held is not None:
            self._push(self._held, now)
            self._held = None

    def _push(self, datagram: bytes, now: float):
        release = now + self.spec.delay + (self.rng.uniform(0.0, self.spec.jitter) if self.spec.jitter else 0.0)
        heapq.heappush(self._queue, (release, next(self._order), datagram))

    def due(self, now: float) -> list[bytes]:
        out = []
        while self._queue and self._queue[0][0] <= now:
            out.append(heapq.heappop(self._queue)[2])
        return out

    def next_release(self) -> float | None:
        return self._queue[0][0] if self._queue else None

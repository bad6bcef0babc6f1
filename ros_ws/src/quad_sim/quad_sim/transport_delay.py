"""Transport delay e^{-s Td}, the way Simulink's *Transport Delay* block does it (§3.2.3.5.5).

A time-stamped buffer of (t, value) pairs; the output at time t is the input at t - Td,
linearly interpolated between the two stored samples that bracket it. Before the first stored
sample at or before t - Td the output is ``initial_value``. The delay can be changed at run
time (up to ``max_delay``, the history kept). Delay 0 is an exact pass-through of the latest
pushed value. Values may be floats or numpy arrays (interpolated element-wise).
"""

from __future__ import annotations

import bisect
import math


class TransportDelay:
    def __init__(self, delay: float = 0.0, initial_value=0.0, max_delay: float = 10.0):
        if not (math.isfinite(max_delay) and max_delay >= 0):
            raise ValueError(f'max_delay must be finite and >= 0, got {max_delay}')
        self.max_delay = float(max_delay)
        self.initial_value = initial_value
        self._times: list[float] = []
        self._values: list = []
        self._start = 0  # index of the oldest live sample (amortised pruning)
        self.delay = delay

    @property
    def delay(self) -> float:
        return self._delay

    @delay.setter
    def delay(self, value: float):
        value = float(value)
        if not (math.isfinite(value) and 0.0 <= value <= self.max_delay):
            raise ValueError(f'delay must be within [0, {self.max_delay}] s, got {value}')
        self._delay = value

    def reset(self, initial_value=None):
        """Forget the history (e.g. after a simulator reset)."""
        if initial_value is not None:
            self.initial_value = initial_value
        self._times.clear()
        self._values.clear()
        self._start = 0

    def push(self, t: float, value):
        """Store the input at time t (non-decreasing; an equal time replaces the last sample)."""
        times = self._times
        if len(times) > self._start:
            last = times[-1]
            if t < last:
                raise ValueError(f'transport delay input times must not decrease ({t} < {last})')
            if t == last:
                self._values[-1] = value
                return
        times.append(t)
        self._values.append(value)
        # keep one sample older than the longest delay for interpolation
        horizon = t - self.max_delay
        start = self._start
        while start + 1 < len(times) and times[start + 1] <= horizon:
            start += 1
        self._start = start
        if start > 4096 and start > len(times) // 2:
            del times[:start]
            del self._values[:start]
            self._start = 0

    def sample(self, t: float):
        """The input at t - delay (linear interpolation; the latest value when delay is 0)."""
        times, values, start = self._times, self._values, self._start
        if len(times) == start:
            return self.initial_value
        if self._delay == 0.0:
            return values[-1]
        target = t - self._delay
        if target >= times[-1]:
            return values[-1]
        i = bisect.bisect_right(times, target, lo=start)
        if i == start:
            return self.initial_value
        t0, t1 = times[i - 1], times[i]
        v0, v1 = values[i - 1], values[i]
        return v0 + (v1 - v0) * ((target - t0) / (t1 - t0))

    def __len__(self):
        return len(self._times) - self._start

"""Transport delay e^{-s Td}, the way Simulink's *Transport Delay* block does it (§3.2.3.5.5).

A time-stamped buffer of (t, value) pairs; the output at time t is the input at t - Td,
linearly interpolated between the two stored samples that bracket it. Before the first stored
sample at or before t - Td the output is ``initial_value``. The delay can be changed at run
time (up to ``max_delay``, the history kept). Delay 0 is an exact pass-through of the latest
pushed value. Values may be floats or numpy arrays (interpolated element-wise).
"""

from __future__ import annotations

import bisect

from robot_common.validation import require_number


class TransportDelay:
    def __init__(self, delay: float = 0.0, initial_value=0.0, max_delay: float = 10.0, name: str = 'delay'):
        """``name`` is the setting the delay comes from, for the error lines (e.g. ``sensor_delay``)."""
        self.name = name
        self.max_delay = require_number('max_delay', max_delay, 0.0, unit='seconds')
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
        self._delay = self.checked(value)

    def checked(self, delay: float) -> float:
        """``delay`` as a float when this line can apply it (finite, within [0, max_delay] s);
        raises ValueError naming the line otherwise."""
        return require_number(self.name, delay, 0.0, self.max_delay, unit='seconds')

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


class ActuatorSensorDelays:
    """The run-time delay controls of a simulator whose commands pass through ``self._actuator``
    and whose measurements through ``self._sensor`` (both :class:`TransportDelay`)."""

    _actuator: TransportDelay
    _sensor: TransportDelay

    def set_delays(self, actuator: float | None = None, sensor: float | None = None) -> None:
        """Change the actuator and/or the sensor delay [s] (None: keep it). Raises ValueError for a
        value the delay line cannot apply; then neither delay changes."""
        changes = [
            (line, line.checked(value))
            for line, value in ((self._actuator, actuator), (self._sensor, sensor))
            if value is not None
        ]
        for line, delay in changes:
            line.delay = delay

    @property
    def actuator_delay(self) -> float:
        return self._actuator.delay

    @property
    def sensor_delay(self) -> float:
        return self._sensor.delay

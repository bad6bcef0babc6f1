"""The discrete PID-feedback law u = PID(e) of (2.4) / (3.4), as used by the behaviours."""

from __future__ import annotations

import math


class PID:
    """u = Kp e + Ki ∫e dt + Kd de/dt, with a clamp on the integral (anti-windup).

    The derivative acts on the error; on the first sample (no previous error) it is zero so
    that a step in the set-point does not kick. ``dt <= 0`` updates nothing but the output.
    """

    def __init__(self, kp: float, ki: float = 0.0, kd: float = 0.0, integral_limit: float = math.inf):
        for name, value in (('kp', kp), ('ki', ki), ('kd', kd)):
            if not math.isfinite(value):
                raise ValueError(f'PID gain {name} must be finite, got {value}')
        if not integral_limit > 0:
            raise ValueError(f'integral_limit must be positive, got {integral_limit}')
        self.kp, self.ki, self.kd = float(kp), float(ki), float(kd)
        self.integral_limit = float(integral_limit)
        self.reset()

    def reset(self):
        self.integral = 0.0
        self._previous_error = None

    def __call__(self, error: float, dt: float) -> float:
        derivative = 0.0
        if dt > 0:
            self.integral = max(-self.integral_limit, min(self.integral_limit, self.integral + error * dt))
            if self._previous_error is not None:
                derivative = (error - self._previous_error) / dt
        self._previous_error = error
        return self.kp * error + self.ki * self.integral + self.kd * derivative

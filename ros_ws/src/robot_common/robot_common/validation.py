"""Checks of named numeric arguments (delays, periods, timeouts) shared by the simulators and the
drivers: one rule and one error line for "this setting must be a finite number in this range".

A simulator must never integrate a NaN or an infinite delay, and a driver must never arm a link
with one, so the check refuses non-finite values even where the range is open-ended.
"""

from __future__ import annotations

import math
import numbers
from typing import Mapping


def _requirement(low: float, high: float, low_open: bool, unit: str) -> str:
    kind = f'a finite number of {unit}' if unit else 'a finite number'
    if math.isfinite(low) and math.isfinite(high):
        return f'{kind} in {"(" if low_open else "["}{low:g}, {high:g}]'
    if math.isfinite(low):
        return f'{kind} {">" if low_open else ">="} {low:g}'
    if math.isfinite(high):
        return f'{kind} <= {high:g}'
    return kind


def require_number(
    name: str, value: object, low: float = -math.inf, high: float = math.inf, *, low_open: bool = False, unit: str = ''
) -> float:
    """``value`` as a float when it is a finite real number within [``low``, ``high``] (``(low,
    high]`` with ``low_open``).

    Raises ValueError with one line naming ``name``, the requirement (``unit`` is a plural word,
    e.g. ``seconds``) and the value; a bool is not a number here.
    """
    ok = isinstance(value, numbers.Real) and not isinstance(value, bool)
    number = float(value) if ok else math.nan  # type: ignore[arg-type]
    if ok and math.isfinite(number) and (low < number if low_open else low <= number) and number <= high:
        return number
    raise ValueError(f'{name} must be {_requirement(low, high, low_open, unit)}, got {value!r}')


def require_numbers(
    values: Mapping[str, object],
    low: float = -math.inf,
    high: float = math.inf,
    *,
    low_open: bool = False,
    unit: str = '',
) -> list[float]:
    """:func:`require_number` for each ``name → value`` of ``values``; returns the floats in the
    mapping's order. Raises ValueError for the first value that fails (nothing is half-applied
    by a caller that assigns only after this returns)."""
    return [require_number(name, value, low, high, low_open=low_open, unit=unit) for name, value in values.items()]

"""Planar geometry shared by the behaviours and the navigator."""

from __future__ import annotations

import math

import numpy as np
from robot_common.angles import wrap_angle  # noqa: F401 (re-exported)


def rotation(phi: float) -> np.ndarray:
    """The rotation matrix R(phi) (3.25)."""
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s], [s, c]])


def rotate(vector, phi: float) -> np.ndarray:
    """R(phi) @ vector for a 2-vector, without building the matrix."""
    c, s = math.cos(phi), math.sin(phi)
    x, y = float(vector[0]), float(vector[1])
    return np.array([c * x - s * y, s * x + c * y])


def saturate(value: float, limit: float) -> float:
    """Clip ``value`` to [-limit, limit]; an infinite limit passes the value through."""
    return max(-limit, min(limit, value))

"""Reference rotation matrices for tests: the elementary rotations about x, y and z written out
from their definition, independent of every package's own rotation code, and their ZYX product
R = Rz(yaw) Ry(pitch) Rx(roll) (the dissertation's (3.57); the URDF's fixed-axis roll-pitch-yaw).

Importable by every package's tests (``test/`` is on pytest's ``pythonpath``): ``import elementary_rotations``.
"""

from __future__ import annotations

import math

import numpy as np


def rx(angle: float) -> np.ndarray:
    """Rotation by ``angle`` [rad] about x (3×3)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def ry(angle: float) -> np.ndarray:
    """Rotation by ``angle`` [rad] about y (3×3)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rz(angle: float) -> np.ndarray:
    """Rotation by ``angle`` [rad] about z (3×3)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def zyx(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Rz(yaw) @ Ry(pitch) @ Rx(roll): body to world for ZYX Euler angles / URDF rpy [rad]."""
    return rz(yaw) @ ry(pitch) @ rx(roll)

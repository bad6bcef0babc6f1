"""Closed-loop simulation of one behaviour on quad_sim's unicycle (3.2) (Figures 4.1–4.5)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from quad_sim.unicycle import integrate_unicycle


@dataclass
class Trajectory:
    time: np.ndarray  # (N,)
    pose: np.ndarray  # (N, 3) x, y, phi
    command: np.ndarray  # (N, 2) v, omega applied over [t_k, t_k+1) (last row repeats)

    @property
    def final_pose(self):
        return tuple(float(v) for v in self.pose[-1])


def simulate_behaviour(behaviour, start, duration: float, dt: float = 0.01) -> Trajectory:
    """Sample the behaviour every ``dt`` and integrate the exact unicycle arc in between
    (a zero-order hold, as a discrete controller on the robot)."""
    if not (dt > 0 and duration > 0):
        raise ValueError('duration and dt must be positive')
    steps = int(round(duration / dt))
    time = np.arange(steps + 1) * dt
    poses = np.empty((steps + 1, 3))
    commands = np.empty((steps + 1, 2))
    pose = tuple(float(v) for v in start)
    poses[0] = pose
    for k in range(steps):
        v, omega = behaviour.command(pose, time[k], dt)
        commands[k] = (v, omega)
        pose = tuple(integrate_unicycle(pose, v, omega, dt))
        poses[k + 1] = pose
    commands[-1] = commands[-2] if steps else (0.0, 0.0)
    return Trajectory(time, poses, commands)

"""Payload disturbance study (§5.6.2, §7.7.2): PV versus PV-MRAC with a step payload.

Each run flies from the ground to the setpoint (1 m), and at ``payload_time`` (after it has
settled, as in Case 3, §5.6.2.3) a mass is attached instantaneously. All masses and controllers
are simulated at once with :func:`quad_sim.batch.simulate_altitude_batch` (default plant: the
vertical rigid body with the onboard vertical-speed loop and rotor saturation, ``nonlinear``;
0.37 s actuator delay; ±1 m/s command). Per run: the sag (lowest altitude after the payload),
the final error (mean over the last ``tail`` s), whether it is *stable* (airborne, peak-to-peak
altitude over the tail ≤ ``tolerance``) and *on target* (also |final error| ≤ ``tolerance``),
and the recovery time back onto the target. The *bounds* of a controller are the largest masses
of the contiguous ranges, from the smallest, whose runs are stable / on target.

With the models here the payload is a constant input disturbance: the fixed-gain PV keeps a
steady offset proportional to the mass (no integral action) instead of losing stability as the
real drone did above 120–125 g, and the MRAC's θ1 ≠ θ2 acts as the missing integral action and
removes the offset at a rate set by γ.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from quad_sim.batch import simulate_altitude_batch

from .metrics import step_metrics
from .node_defaults import DEFAULTS, controller_from_parameters


class ControllerBank:
    """N independent scalar controllers as the vectorised callable quad_sim.batch expects."""

    def __init__(self, controllers):
        self.controllers = list(controllers)

    def __call__(self, t, y, r):
        return np.array([c.update(float(yi), float(ri)) for c, yi, ri in zip(self.controllers, y, r)])


@dataclass
class PayloadRun:
    controller: str
    mass: float
    sag: float             # lowest altitude after the payload [m]
    final_error: float     # mean altitude − setpoint over the tail [m]
    stable: bool           # airborne and peak-to-peak ≤ tolerance over the tail
    on_target: bool        # stable and |final error| ≤ tolerance
    recovery_time: float   # s after the payload until back within tolerance for good (NaN: never)


def payload_study(controllers=('pv', 'pv_mrac'), masses=(0.0, 0.05, 0.1, 0.125, 0.135, 0.15, 0.2),
                  plant='nonlinear', delay=0.37, setpoint=1.0, payload_time=10.0, duration=40.0,
                  tolerance=0.05, tail=5.0, overrides=None, step=0.005):
    """(runs: kind → [PayloadRun], bounds: kind → {'stable', 'on_target'} kg, results: kind → BatchResult)."""
    masses = np.asarray(masses, float)
    if masses.ndim != 1 or masses.size == 0 or np.any(masses < 0) or not np.all(np.isfinite(masses)):
        raise ValueError('masses must be a non-empty list of non-negative numbers [kg]')
    if not (0 < payload_time < duration - tail):
        raise ValueError('need 0 < payload_time < duration - tail')
    overrides = overrides or {}
    runs, bounds, results = {}, {}, {}
    for kind in controllers:
        params = dict(DEFAULTS, controller=kind, **overrides.get(kind, {}))
        bank = ControllerBank(controller_from_parameters(params) for _ in masses)
        for c in bank.controllers:
            c.reset(0.0, setpoint)
        res = simulate_altitude_batch(bank, setpoint, duration, plant=plant, payload=masses,
                                      payload_time=payload_time, actuator_delay=delay, z0=0.0, step=step)
        results[kind] = res
        after = res.time >= payload_time
        in_tail = res.time >= duration - tail
        rows = []
        for i, m in enumerate(masses):
            z = res.altitude[i]
            err = np.abs(z - setpoint)
            final = float(np.mean(z[in_tail]) - setpoint)
            stable = bool(np.all(np.isfinite(z)) and z[after].min() > 0.05 and np.ptp(z[in_tail]) <= tolerance)
            on_target = stable and abs(final) <= tolerance
            outside = np.nonzero(after & (err > tolerance))[0]
            if not on_target:
                recovery = math.nan
            elif outside.size == 0:
                recovery = 0.0
            else:
                recovery = float(res.time[min(outside[-1] + 1, len(res.time) - 1)] - payload_time)
            rows.append(PayloadRun(kind, float(m), float(z[after].min()), final, stable, on_target, recovery))
        runs[kind] = rows
        bounds[kind] = {'stable': _bound(masses, [r.stable for r in rows]),
                        'on_target': _bound(masses, [r.on_target for r in rows])}
    return runs, bounds, results


def _bound(masses, ok):
    bound = math.nan
    for i in np.argsort(masses):
        if not ok[i]:
            break
        bound = float(masses[i])
    return bound


def nominal_step_metrics(result, index=0, setpoint=1.0, payload_time=10.0):
    """Step metrics of run ``index`` before the payload (the take-off to the setpoint)."""
    before = result.time < payload_time
    return step_metrics(result.time[before], result.altitude[index, before], setpoint,
                        result.command[index, before], initial_value=0.0)

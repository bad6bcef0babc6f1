"""One task of a study: a chunk of samples simulated at once by :mod:`quad_sim.batch`, judged one
by one.

**Controllers.** The scalar classes of :mod:`altitude_control.controllers`, built per sample by
:func:`altitude_control.node_defaults.controller_from_parameters`, are the source of truth. For
speed the bank *stacks* the samples' controllers into one instance whose differing numeric
attributes (gains, filter coefficients and states, θ) are arrays, and steps it with the classes'
own ``_law``/``_after`` methods (the MIT rule's conditional integration gets its array form,
:func:`_adapt_array`). Before it is trusted, every bank is checked against the scalar
controllers sample by sample on a probe sequence; a law that does not vectorise (or disagrees)
runs as N scalar controllers instead — slower, same numbers, and new controller types work
without any change here.

**Stability criterion** (per sample, on its own trajectory, so it cannot depend on the chunk):
let e = z − r be the true altitude error at the control instants and P₂, P₃ its peak-to-peak
over the third and the last quarter of the run. The sample is *stable* iff its trajectory stayed
finite and bounded (|e| < 10⁶ |r|), it is not on the ground at the end (z > 1 % of r over the
last quarter, for r > 0), and P₃ ≤ max(0.98 P₂, 0.02 |r| + 6 σ_n): the error still decays or
has settled (to any offset) within the ±2 % band, widened by the noise σ_n. A growing motion or a
limit cycle (saturation, ground contact) is unstable unless its swing stays inside that band. It
*meets the spec* iff stable, overshoot ≤ the spec and 2 % settling time ≤ the spec.

**Metrics** (:func:`altitude_control.metrics.step_metrics` on the response at T_s = 0.065 s):
overshoot [%], 10–90 % rise time, 2 % settling time, peak time; RMS error and RMS / peak
control over the run at the control instants; saturation fraction (|u| at the limit).
"""

from __future__ import annotations

import copy
import math
import time
import types

import numpy as np
from quad_sim.altitude_plants import ARDRONE_SAMPLE_TIME
from quad_sim.batch import simulate_altitude_batch

from .. import controllers
from ..metrics import step_metrics
from ..node_defaults import controller_from_parameters
from .study import GAIN_AXES, PLANTS, StudySpec

DIVERGED = 1e6  # |e| / |r| beyond which a sample counts as diverged (and is frozen)
DECAY = 0.98  # E₃ ≤ DECAY · E₂: the envelope still decays
BAND = 0.02  # the settling band (fraction of the step)
GROUND = 0.01  # z <= 1 % of the setpoint over the last quarter: on the ground

RECORD_COLUMNS = (
    'sample',
    'task',
    'stable',
    'meets_spec',
    'overshoot',
    'rise_time',
    'settling_time',
    'peak_time',
    'rms_error',
    'rms_control',
    'peak_control',
    'saturation_fraction',
)


class NotVectorisable(Exception):
    """The controllers differ in something that cannot become an array."""


def _stack_into(target, objects) -> None:
    for name, value in list(vars(target).items()):
        values = [vars(o)[name] for o in objects]
        if isinstance(value, bool) or value is None or isinstance(value, (str, tuple, list, np.ndarray)):
            if any(not np.array_equal(np.asarray(v, dtype=object), np.asarray(value, dtype=object)) for v in values):
                raise NotVectorisable(name)
        elif isinstance(value, (int, float)):
            if any(v != value for v in values):
                setattr(target, name, np.array(values, dtype=float))
        elif hasattr(value, '__dict__') and not callable(value):
            _stack_into(value, values)
        elif any(v is not value for v in values) and not callable(value):
            raise NotVectorisable(name)


def _adapt_array(self, r, y, saturated_high, saturated_low):
    """Array form of the MIT rule's forward-Euler step (3.105) with conditional integration
    (the scalar ``_MITRule.adapt`` decides per sample with ``if``; here ``np.where``)."""
    d1 = -self.gamma * self._phi1 * self.error
    d2 = self.gamma * self._phi2 * self.error
    du = d1 * r - d2 * y
    frozen = (saturated_high & (du > 0)) | (saturated_low & (du < 0))
    self.theta1 = np.where(frozen, self.theta1, self.theta1 + self.sample_time * d1)
    self.theta2 = np.where(frozen, self.theta2, self.theta2 + self.sample_time * d2)


class StackedController:
    """N controllers of one class as one instance with array attributes (see the module docstring)."""

    def __init__(self, scalars):
        self.controller = copy.deepcopy(scalars[0])
        _stack_into(self.controller, scalars)
        for obj in _walk(self.controller):
            if isinstance(obj, controllers._MITRule):
                obj.adapt = types.MethodType(_adapt_array, obj)  # type: ignore[method-assign]  # vectorised

    def update(self, y: np.ndarray, r: np.ndarray) -> np.ndarray:
        """One sample of every law (AltitudeController.update on arrays, HPF velocity)."""
        c = self.controller
        v = c._velocity_filter(y)
        raw = np.asarray(c._law(y, r, v), dtype=float)
        lim = c.output_limit
        u = raw if lim is None else np.clip(raw, -lim, lim)
        c._after(y, r, raw, u)
        return np.broadcast_to(u, y.shape).astype(float)


class ScalarBank:
    """N scalar controllers stepped one by one (the reference, and the fallback)."""

    def __init__(self, scalars):
        self.controllers = list(scalars)

    def update(self, y: np.ndarray, r: np.ndarray) -> np.ndarray:
        return np.array([c.update(float(a), float(b)) for c, a, b in zip(self.controllers, y, r)])


def _walk(obj, seen=None):
    seen = set() if seen is None else seen
    if id(obj) in seen or not hasattr(obj, '__dict__'):
        return
    seen.add(id(obj))
    yield obj
    for v in vars(obj).values():
        if hasattr(v, '__dict__') and not callable(v):
            yield from _walk(v, seen)


def build_controllers(spec: StudySpec, values: dict, count: int, setpoint: float, z0: float = 0.0):
    """The scalar controllers of ``count`` samples (gains from ``values``), reset at z0."""
    base = spec.base_parameters()
    out, built = [], {}
    for i in range(count):
        p = dict(base)
        for name in GAIN_AXES:
            if name in values:
                p[f'{spec.controller}.{name}'] = float(values[name][i])
        key = tuple(sorted((k, str(v)) for k, v in p.items()))
        if key not in built:  # a design (LQR's Riccati equation) once per distinct parameter set
            built[key] = controller_from_parameters(p)
        c = copy.deepcopy(built[key])
        c.reset(z0, setpoint)
        out.append(c)
    return out


def probe_agrees(make_scalars, steps: int = 120) -> bool:
    """Whether the stacked bank equals the scalar controllers sample by sample on a probe
    sequence that saturates and adapts (fresh controllers from ``make_scalars()`` each side)."""
    try:
        stacked = StackedController(make_scalars())
    except NotVectorisable:
        return False
    ref = ScalarBank(make_scalars())
    n = len(ref.controllers)
    phase = np.arange(n) * 0.37
    for k in range(steps):
        y = 0.6 * np.sin(0.21 * k + phase) + 0.002 * k + (k > 40) * 0.8
        r = np.full(n, 1.0 if k < 60 else 0.4)
        try:
            a = stacked.update(y, r)
        except (TypeError, ValueError, AttributeError):
            return False
        b = ref.update(y, r)
        if not np.allclose(a, b, rtol=0.0, atol=1e-12):
            return False
    return True


class StudyLoop:
    """The vectorised controller callable of quad_sim.batch for one chunk: adds each sample's
    noise, freezes diverged samples (their command becomes 0, so a non-finite value never reaches
    the integrator) and counts control instants."""

    def __init__(self, bank, noise: np.ndarray, setpoint: float):
        self.bank, self.noise, self.k = bank, noise, 0
        self.diverged = np.zeros(noise.shape[0], dtype=bool)
        self.limit = DIVERGED * abs(setpoint)

    def __call__(self, t, measured, setpoint):
        y = measured + self.noise[:, min(self.k, self.noise.shape[1] - 1)]
        self.k += 1
        self.diverged |= ~np.isfinite(y) | (np.abs(y - setpoint) > self.limit)
        y = np.where(self.diverged, setpoint, y)
        u = np.asarray(self.bank.update(y, np.asarray(setpoint, float)), dtype=float)
        self.diverged |= ~np.isfinite(u)
        return np.where(self.diverged, 0.0, u)


def make_bank(spec: StudySpec, values: dict, count: int):
    """(bank, vectorised?) for ``count`` samples: stacked when the probe agrees, else scalar."""
    make = lambda: build_controllers(spec, values, count, spec.setpoint)  # noqa: E731
    probe_n = min(count, 4)
    probe_values = {k: v[:probe_n] for k, v in values.items()}
    if probe_agrees(lambda: build_controllers(spec, probe_values, probe_n, spec.setpoint)):
        try:
            return StackedController(make()), True
        except NotVectorisable:
            pass
    return ScalarBank(make()), False


def is_stable(error: np.ndarray, setpoint: float, noise_std: float, diverged: bool) -> bool:
    """The stability criterion of the module docstring for one sample's error e[k] = z − r."""
    if diverged or not np.all(np.isfinite(error)):
        return False
    n = error.size
    last = error[(3 * n) // 4 :]
    if setpoint > 0 and np.all(last + setpoint <= GROUND * setpoint):
        return False  # on the ground: the altitude was lost
    p2 = np.ptp(error[n // 2 : (3 * n) // 4])
    p3 = np.ptp(last)
    return bool(p3 <= max(DECAY * p2, BAND * abs(setpoint) + 6.0 * noise_std))


def _step_metrics(t, z, setpoint) -> dict:
    """step_metrics, or for a response that never reaches 90 % of the step (where python-control's
    step_info has no rise time): no rise / settling time, overshoot 0, peak time of the largest sample."""
    try:
        return step_metrics(t, z, setpoint, initial_value=0.0)
    except IndexError:
        sign = math.copysign(1.0, setpoint)
        return {
            'overshoot_percent': 0.0,
            'rise_time': math.nan,
            'settling_time': math.nan,
            'peak_time': float(t[int(np.argmax(sign * z))] - t[0]),
        }


def criterion_text(spec: StudySpec) -> str:
    return (
        f'stable = finite, off the ground at the end, and P3 <= max({DECAY} P2, {BAND:g}|r| + 6 noise_std), '
        f'P2/P3 = peak-to-peak of z - r over the 3rd/4th quarter of the {spec.duration:g} s run; '
        f'meets_spec = stable, overshoot <= '
        f'{spec.spec_overshoot:g} % and 2 % settling <= {spec.spec_settling:g} s'
    )


def evaluate_task(spec_dict: dict, task: int) -> dict:
    """Simulate and judge task ``task`` of the study; returns {'columns': {name: list}, 'compute_s',
    'vectorised'} (the records in sample order, the task's compute time)."""
    t_start = time.perf_counter()
    spec = StudySpec.from_dict(spec_dict)
    k0, k1 = spec.task_range(task)
    n = k1 - k0
    values = spec.sample_values(k0, k1)
    par = {
        name: np.asarray(values.get(name, np.full(n, spec.nominal_value(name))), float)
        for name in ('delay', 'plant_gain', 'time_constant', 'payload', 'noise_std')
    }
    noise = np.array([spec.noise(k, s) for k, s in zip(range(k0, k1), par['noise_std'])]).reshape(n, -1)
    bank, vectorised = make_bank(spec, values, n)
    loop = StudyLoop(bank, noise, spec.setpoint)
    limit = spec.saturation if spec.saturation > 0 else math.inf
    with np.errstate(over='ignore', invalid='ignore'):
        res = simulate_altitude_batch(
            loop,
            spec.setpoint,
            spec.duration,
            plant=PLANTS[spec.plant],
            n=n,
            Kg=par['plant_gain'],
            tau=par['time_constant'],
            payload=par['payload'],
            actuator_delay=par['delay'],
            z0=0.0,
            control_period=spec.control_period,
            step=spec.integration_step,
            u_limit=(-limit, limit),
        )
    cols: dict[str, list] = {name: [] for name in RECORD_COLUMNS}
    cols.update({a.name: values[a.name].tolist() for a in spec.axes})
    stride = max(1, int(round(ARDRONE_SAMPLE_TIME / spec.control_period)))
    t_m = res.time[::stride]
    for i in range(n):
        z, u = res.altitude[i], res.command[i]
        e = z - spec.setpoint
        stable = is_stable(e, spec.setpoint, par['noise_std'][i], bool(loop.diverged[i]))
        finite = np.all(np.isfinite(z))
        m = _step_metrics(t_m, z[::stride], spec.setpoint) if finite else {}
        overshoot = m.get('overshoot_percent', math.nan)
        settling = m.get('settling_time', math.nan)
        meets = bool(stable and overshoot <= spec.spec_overshoot and settling <= spec.spec_settling)
        with np.errstate(over='ignore', invalid='ignore'):
            row = (
                k0 + i,
                task,
                stable,
                meets,
                overshoot,
                m.get('rise_time', math.nan),
                settling,
                m.get('peak_time', math.nan),
                float(np.sqrt(np.mean(e * e))),
                float(np.sqrt(np.mean(u * u))),
                float(np.max(np.abs(u))),
                float(np.mean(np.abs(u) >= limit * (1 - 1e-9))) if math.isfinite(limit) else 0.0,
            )
        for name, value in zip(RECORD_COLUMNS, row):
            cols[name].append(value)
    return {'columns': cols, 'compute_s': time.perf_counter() - t_start, 'vectorised': vectorised}

"""What a robustness study is: the controller, the plant, the varied axes, and sample k's parameters.

A study is a :class:`StudySpec` (a plain, JSON-serialisable description built from the command
line). Everything a worker computes is a function of the spec and a sample index k alone:

* ``--grid N``: N points per varied axis, sample k is the k-th point of the row-major grid;
* ``--samples N --sampling-design lhs`` (Latin hypercube): on axis j sample k lies in stratum
  π_j(k) of N equal strata, π_j a permutation drawn from (seed, j), jittered inside the stratum
  by the generator of (seed, k);
* ``--samples N --sampling-design uniform``: independent uniform draws from the generator of
  (seed, k).

Sample k's measurement noise is drawn from the generator of (seed, k, 1), so neither its
parameters nor its noise depend on the task it ran in, the number of workers or the order of
completion. Tasks are contiguous ranges of samples whose size depends on the spec alone.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import math
from dataclasses import dataclass, field

import numpy as np
from quad_sim.altitude_plants import ARDRONE_LOOP_DELAY, ARDRONE_SAMPLE_TIME, NOMINAL_KG, NOMINAL_TAU

from .. import controllers

#: Plants of the study (the names of ``altitude_design``) → the batch engine's plant.
PLANTS = {
    'first_order': 'first_order',
    'reduced': 'reduced2',
    'black_box': 'black_box',
    'white_box': 'double_integrator',
    'nonlinear': 'nonlinear',
}
#: Plant parameters that can be varied, with their nominal values.
PLANT_AXES = {
    'delay': ARDRONE_LOOP_DELAY,
    'plant_gain': NOMINAL_KG,
    'time_constant': NOMINAL_TAU,
    'payload': 0.0,
    'noise_std': 0.0,
}
#: Controller gains that can be varied (each maps to the node parameter ``<controller>.<name>``).
GAIN_AXES = ('kp', 'kv', 'kd', 'ki', 'gamma')
SAMPLINGS = ('continuous', 'sampled')
DESIGNS = ('lhs', 'uniform')
#: Memory bound of one task's trajectories (six [samples × instants] arrays of float64).
TASK_MEMORY_BYTES = 96e6


@dataclass(frozen=True)
class Axis:
    name: str
    low: float
    high: float


def parse_axis(text: str) -> Axis:
    """``NAME=LO:HI`` → :class:`Axis`; raises ValueError with a one-line reason."""
    name, sep, rng = text.partition('=')
    lo, sep2, hi = rng.partition(':')
    if not (sep and sep2):
        raise ValueError(f'--vary expects NAME=LO:HI, got {text!r}')
    name = name.strip()
    try:
        low, high = float(lo), float(hi)
    except ValueError:
        raise ValueError(f'--vary {text!r}: LO and HI must be numbers') from None
    if not (math.isfinite(low) and math.isfinite(high) and high > low):
        raise ValueError(f'--vary {text!r}: need finite LO < HI')
    return Axis(name, low, high)


def parse_spec_text(text: str) -> dict:
    """``overshoot=5,settling=4`` → {'overshoot': 5.0, 'settling': 4.0} (percent, seconds)."""
    out = {}
    for part in filter(None, (p.strip() for p in text.split(','))):
        key, sep, value = part.partition('=')
        if not sep or key not in ('overshoot', 'settling'):
            raise ValueError(f'--spec expects overshoot=PERCENT,settling=SECONDS, got {text!r}')
        try:
            out[key] = float(value)
        except ValueError:
            raise ValueError(f'--spec {part!r}: not a number') from None
        if not out[key] > 0:
            raise ValueError(f'--spec {part!r}: must be positive')
    return out


@dataclass
class StudySpec:
    """One study (see the module docstring); every field is plain data."""

    controller: str = 'pv'
    plant: str = 'reduced'
    axes: list = field(default_factory=list)  # [Axis]
    grid: int | None = None
    samples: int | None = None
    design: str = 'lhs'
    seed: int = 0
    sampling: str = 'sampled'
    sample_time: float = ARDRONE_SAMPLE_TIME
    step: float | None = None  # integration step [s]; None: by sampling
    saturation: float = 1.0  # ±limit of the command; 0 = none
    duration: float = 20.0
    setpoint: float = 1.0
    spec_overshoot: float = 5.0  # percent
    spec_settling: float = 4.0  # s
    nominal: dict = field(default_factory=dict)  # fixed plant values (PLANT_AXES names)
    parameters: dict = field(default_factory=dict)  # node parameters (node_defaults names)
    task_size: int | None = None

    def __post_init__(self):
        self.axes = [a if isinstance(a, Axis) else Axis(*a) for a in self.axes]
        self.validate()

    # -- validation -------------------------------------------------------------------------
    def validate(self) -> None:
        """Raise ValueError (one line) on anything a worker could not run."""
        from ..node_defaults import PARAMETERS

        if self.controller not in controllers.CONTROLLER_TYPES:
            raise ValueError(
                f'unknown controller {self.controller!r}; choose one of {", ".join(controllers.CONTROLLER_TYPES)}'
            )
        if self.plant not in PLANTS:
            raise ValueError(f'unknown plant {self.plant!r}; choose one of {", ".join(PLANTS)}')
        if self.sampling not in SAMPLINGS or self.design not in DESIGNS:
            raise ValueError(f'sampling must be one of {SAMPLINGS} and the design one of {DESIGNS}')
        if not self.axes:
            raise ValueError('vary at least one parameter (--vary NAME=LO:HI)')
        names = [a.name for a in self.axes]
        if len(set(names)) != len(names):
            raise ValueError(f'an axis is varied twice: {names}')
        for a in self.axes:
            if a.name in GAIN_AXES:
                if f'{self.controller}.{a.name}' not in PARAMETERS:
                    raise ValueError(f'--vary {a.name} does not apply to the {self.controller} controller')
            elif a.name not in PLANT_AXES:
                raise ValueError(f'cannot vary {a.name!r}; names: {", ".join((*PLANT_AXES, *GAIN_AXES))}')
            if a.name in ('delay', 'payload', 'noise_std') and a.low < 0:
                raise ValueError(f'--vary {a.name}: must be >= 0')
            if a.name in ('plant_gain', 'time_constant') and a.low <= 0:
                raise ValueError(f'--vary {a.name}: must be > 0')
        if 'time_constant' in names and self.plant in ('black_box', 'first_order'):
            raise ValueError(f'the {self.plant} model has no time constant to vary')
        if (self.grid is None) == (self.samples is None):
            raise ValueError('give exactly one of --grid N and --samples N')
        if self.grid is not None and not 1 <= self.grid <= 100000:
            raise ValueError('--grid must be a positive number of points per axis')
        if self.samples is not None and not 1 <= self.samples <= 10**9:
            raise ValueError('--samples must be positive')
        for name in ('duration', 'sample_time'):
            if not (getattr(self, name) > 0 and math.isfinite(getattr(self, name))):
                raise ValueError(f'{name} must be positive')
        if not (math.isfinite(self.setpoint) and self.setpoint != 0):
            raise ValueError('the setpoint must be a non-zero altitude step (the run starts at 0 m)')
        if not (self.saturation >= 0 and math.isfinite(self.saturation)):
            raise ValueError('--saturation must be >= 0 (0 = no limit)')
        if self.step is not None and not self.step > 0:
            raise ValueError('--step must be positive')
        if self.integration_step > self.control_period + 1e-12:
            raise ValueError('the integration step must not exceed the control period')
        if self.duration < 8 * self.control_period:
            raise ValueError('the run is too short for the stability criterion (need >= 8 control periods)')
        if self.task_size is not None and not self.task_size >= 1:
            raise ValueError('--task-size must be positive')
        for k, v in self.nominal.items():
            if k not in PLANT_AXES or not math.isfinite(float(v)):
                raise ValueError(f'bad nominal value {k}={v!r}')
        unknown = set(self.parameters) - set(PARAMETERS)
        if unknown:
            raise ValueError(f'unknown controller parameters {sorted(unknown)}')

    # -- derived quantities -----------------------------------------------------------------
    @property
    def control_period(self) -> float:
        """The controller's period: T_s (sampled) or the integration step (continuous)."""
        return self.integration_step if self.sampling == 'continuous' else self.sample_time

    @property
    def integration_step(self) -> float:
        if self.step is not None:
            return self.step
        return 0.001 if self.sampling == 'continuous' else self.sample_time / 13

    @property
    def n_samples(self) -> int:
        if self.grid is not None:
            return self.grid ** len(self.axes)
        assert self.samples is not None  # a study has a grid or a sample count
        return self.samples

    @property
    def n_control(self) -> int:
        hold = max(1, int(round(self.control_period / self.integration_step)))
        return int(math.ceil(self.duration / (hold * self.integration_step) - 1e-9))

    @property
    def samples_per_task(self) -> int:
        """Samples per task: ``task_size``, or as many as keep the task's trajectories under
        TASK_MEMORY_BYTES (at most 2048, at least 16, at most a quarter of the study), from the
        spec alone (never the worker count). A task then computes for seconds, while Dask's
        per-task cost is milliseconds."""
        if self.task_size is not None:
            return int(self.task_size)
        by_memory = TASK_MEMORY_BYTES / (48.0 * self.n_control)
        size = int(max(16, min(2048, by_memory)))
        return max(1, min(size, int(math.ceil(self.n_samples / 4))))

    @property
    def n_tasks(self) -> int:
        return int(math.ceil(self.n_samples / self.samples_per_task))

    def task_range(self, task: int) -> tuple[int, int]:
        if not 0 <= task < self.n_tasks:
            raise ValueError(f'task {task} out of range 0..{self.n_tasks - 1}')
        k0 = task * self.samples_per_task
        return k0, min(self.n_samples, k0 + self.samples_per_task)

    def nominal_value(self, name: str) -> float:
        return float(self.nominal.get(name, PLANT_AXES[name]))

    def base_parameters(self) -> dict:
        """Node parameters of the controller (node_defaults names): defaults, the study's gains,
        the sample time of the sampling mode and the saturation."""
        from ..node_defaults import DEFAULTS

        p = dict(DEFAULTS, **self.parameters)
        p['controller'] = self.controller
        p['sample_time'] = self.control_period
        p['output_limit'] = self.saturation if self.saturation > 0 else 1e9
        return p

    # -- serialisation ------------------------------------------------------------------------
    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d['axes'] = [[a.name, a.low, a.high] for a in self.axes]
        return d

    @classmethod
    def from_dict(cls, d: dict) -> 'StudySpec':
        d = dict(d)
        d['axes'] = [Axis(*a) for a in d.get('axes', [])]
        return cls(**d)

    def fingerprint(self) -> str:
        """SHA-256 of the canonical JSON of the spec (a resumed run must have the same)."""
        return hashlib.sha256(json.dumps(self.to_dict(), sort_keys=True).encode()).hexdigest()

    # -- sampling -----------------------------------------------------------------------------
    def unit_points(self, k0: int, k1: int) -> np.ndarray:
        """[k1 − k0, d] points in the unit cube for samples k0..k1−1 (see the module docstring)."""
        d = len(self.axes)
        ks = np.arange(k0, k1)
        if self.grid is not None:
            idx = np.array(np.unravel_index(ks, (self.grid,) * d)).T.astype(float)
            return idx / (self.grid - 1) if self.grid > 1 else np.full((ks.size, d), 0.5)
        jitter = np.array([np.random.default_rng([self.seed, int(k), 0]).random(d) for k in ks])
        if self.design == 'uniform':
            return jitter.reshape(ks.size, d)
        strata = np.column_stack([_lhs_permutation(self.seed, j, self.samples)[ks] for j in range(d)])
        return (strata + jitter) / self.samples

    def sample_values(self, k0: int, k1: int) -> dict:
        """{axis name: values [k1 − k0]} of samples k0..k1−1."""
        u = self.unit_points(k0, k1)
        return {a.name: a.low + (a.high - a.low) * u[:, j] for j, a in enumerate(self.axes)}

    def noise(self, k: int, std: float) -> np.ndarray:
        """Sample k's measurement noise at its control instants [n_control]."""
        if std <= 0:
            return np.zeros(self.n_control)
        return std * np.random.default_rng([self.seed, int(k), 1]).standard_normal(self.n_control)


@functools.lru_cache(maxsize=8)
def _lhs_permutation(seed: int, axis: int, n: int) -> np.ndarray:
    return np.random.default_rng([seed, 0x4C4853, axis]).permutation(n)

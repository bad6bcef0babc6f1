"""Payload study (§5.6.2, §7.7.2): the largest payload PV and PV-MRAC still hold at 1 m.

The dissertation flew the AR.Drone 2.0 (0.37 s loop delay, ±1 m/s vertical-speed command) with
masses taped on top and found the *stability bounds* (§7.7.2.1, §7.7.2.3, Chapter 8):

==============  =====================  ==========================
controller      Case 1: attached        Case 3: instantaneous step
==============  =====================  ==========================
PV              120 g                   125 g
PV-MRAC         130 g                   135 g
==============  =====================  ==========================

and Case 2, a 100 g mass on a ≈ 45 cm rope, which both controllers held (PV-MRAC with the
smaller oscillation, Figure 7.44). "Holding 1 m" there meant: rising to / staying at the 1 m
setpoint with bounded oscillation; beyond the bound the oscillations grew and the drone crashed.

Cases simulated here (quad_sim's ``ardrone2`` preset, 0.453 kg, rotor limit 250 rad/s):

* ``attached`` (Case 1) — the mass is on board from t = 0; the run starts on the ground and the
  controller takes the drone up to the setpoint (:func:`quad_sim.batch.simulate_altitude_batch`
  with ``payload_time = 0``, ``z0 = 0``; the ground carries the vehicle until the thrust lifts it);
* ``instantaneous`` (Case 3) — the drone takes off without payload, settles at 1 m and at
  ``payload_time`` the mass is added as a step;
* ``hanging`` (Case 2) — :class:`quad_sim.drone_sim.DroneSimulator` (full 12-state model)
  takes off to ``lift_off_altitude`` (0.5 m > the 0.45 m rope: the mass has left the floor),
  then the rope goes taut (:meth:`DroneSimulator.attach_hanging_payload`, deflected by
  ``deflection`` rad to start the swing) and the altitude controller takes over for 1 m.

Plant of the sweeps: ``nonlinear`` — vertical rigid body, the onboard vertical-speed loop tuned
for the nominal mass, rotor-speed saturation at ω_max (max thrust 4 a ω_max² = 10.8 N), the true
mass, the ground; 0.37 s actuator delay; the controllers of :mod:`node_defaults` with their ±1 m/s
command limit, sampled at 0.065 s. Every saturation of the real loop is in it: the command limit,
the rotor limit, the ground.

**Hold criterion** (:class:`HoldCriterion`, all thresholds stated in the output). A run *holds
1 m* if, over the evaluation window (the last ``window`` s of the run):

1. *airborne* — the drone took off (Case 1: climbed above 2 × ``floor``) and, after that /
   after the payload step (Case 3), its altitude never went below ``floor`` (ground contact);
2. *not saturated* — the command sat at its ±limit for at most ``saturation`` of the window
   (a drone that sinks with the command pinned at +1 m/s has lost the fight);
3. *bounded oscillation* — peak-to-peak altitude ≤ ``oscillation``;
4. *not growing* — peak-to-peak over the second half of the window ≤ ``growth`` × that over the
   first half + 1 cm;
5. *at 1 m* — |mean altitude − setpoint| ≤ ``band``.

A run is *stable* if it passes 1–4 (the dissertation's sense of "stability bound"). The limit of
a controller and case is the largest mass m such that every mass ≤ m holds (contiguous from 0),
found by a vectorised search: a coarse grid in one batch, then refinement grids inside the
bracketing interval until it is narrower than ``resolution``. The coarse grid must bracket the
limit (a held largest mass is reported as censored, never as the limit).

**What the model predicts** (:func:`analytic_limits`). With the identified vertical-speed loop
z̈ = (m/(m+Δm)) (g + (Kg u − ż)/τ) − g a payload is a constant input disturbance: hovering needs
u = τ g Δm / (m Kg) = 0.299 m/s per 100 g. The loop's stability hardly depends on Δm (only τ
scales by (m+Δm)/m), so the drone stays stable until the ±1 m/s command cannot supply that u:
Δm = u_max m Kg/(τ g) ≈ 335 g (the rotors would saturate only at 4 a ω_max²/g − m ≈ 650 g).
The PV has no integral action and keeps the offset u/K_p (0.149 m per 100 g), so with the band it
holds to band·K_p·m Kg/(τ g); PV-MRAC's θ1 ≠ θ2 acts as slow integral action (rate γ). The model
therefore does not reproduce the drone's 120–135 g loss of stability: the real drone ran out of
thrust/command authority at about 30 % of its mass, the preset has 2.4× its weight in thrust and
a command authority worth 74 % of its mass (see :func:`thrust_for_limit`).
"""

from __future__ import annotations

import dataclasses
import math
import sys
import textwrap
from dataclasses import dataclass, field

import numpy as np
from quad_sim.altitude_plants import ARDRONE_LOOP_DELAY, NOMINAL_KG, NOMINAL_TAU
from quad_sim.batch import simulate_altitude_batch
from quad_sim.quadrotor import resolve_params

from . import dissertation
from .metrics import step_metrics
from .node_defaults import DEFAULTS, controller_from_parameters

CASES = ('attached', 'instantaneous')
#: §7.7.2.1 (Case 1), §7.7.2.3 (Case 3) and Chapter 8: the dissertation's stability bounds [kg].
DISSERTATION_LIMITS = dissertation.PAYLOAD_LIMITS
#: Case 2 (§7.7.2.2): both controllers rose to and held 1 m with the 100 g hanging mass.
DISSERTATION_HANGING = dissertation.PAYLOAD_HANGING

REDUCED_COARSE = (0.0, 0.1, 0.2, 0.3, 0.4)
FULL_COARSE = tuple(np.round(np.arange(0.0, 1.0001, 0.025), 3))


class ControllerBank:
    """N independent scalar controllers as the vectorised callable quad_sim.batch expects.

    ``progress``: an object with ``update(n)`` (a tqdm bar) advanced once per control instant.
    """

    def __init__(self, controllers, progress=None):
        self.controllers = list(controllers)
        self.progress = progress

    def __call__(self, t, y, r):
        if self.progress is not None:
            self.progress.update(1)
        return np.array([c.update(float(yi), float(ri)) for c, yi, ri in zip(self.controllers, y, r)])


@dataclass(frozen=True)
class HoldCriterion:
    """When a run "holds 1 m" (see the module docstring)."""

    band: float = 0.2  # m, |mean altitude − setpoint| over the window
    oscillation: float = 0.2  # m, peak-to-peak altitude over the window
    growth: float = 1.5  # ptp(2nd half) ≤ growth·ptp(1st half) + 0.01 m
    floor: float = 0.1  # m, lowest altitude allowed once airborne (ground contact below)
    saturation: float = 0.5  # largest fraction of the window with the command at its limit
    window: float = 10.0  # s, evaluation window at the end of the run

    def __post_init__(self):
        for name in ('band', 'oscillation', 'floor', 'window'):
            if not getattr(self, name) > 0:
                raise ValueError(f'hold criterion: {name} must be positive')
        if not self.growth >= 1.0 or not 0.0 <= self.saturation <= 1.0:
            raise ValueError('hold criterion: need growth >= 1 and 0 <= saturation <= 1')

    def describe(self, setpoint: float = 1.0) -> str:
        return (
            f'held = over the last {self.window:g} s: mean altitude within {setpoint:g} ± {self.band:g} m, '
            f'peak-to-peak ≤ {self.oscillation:g} m and not growing (2nd half ≤ {self.growth:g}× 1st half '
            f'+ 0.01 m), never below {self.floor:g} m once airborne (above {2 * self.floor:g} m) / after the '
            f'payload, command at its '
            f'limit ≤ {100 * self.saturation:g} % of the time; stable = the same without the band'
        )


@dataclass(frozen=True)
class Judgement:
    """The hold criterion applied to one run (:func:`judge`)."""

    held: bool
    stable: bool  # held, ignoring the band
    reason: str  # first failed check ('' if held): diverged, no take-off, ground, saturated,
    # oscillation, growing, offset
    mean_error: float  # mean altitude − setpoint over the window [m]
    peak_to_peak: float  # over the window [m]
    lowest: float  # lowest altitude once airborne / after the payload [m]
    saturated_fraction: float


@dataclass
class RunVerdict:
    controller: str
    mass: float  # kg
    held: bool
    stable: bool  # held, ignoring the band
    reason: str  # first failed check ('' if held): ground, saturated, oscillation, growing, offset
    mean_error: float  # mean altitude − setpoint over the window [m]
    peak_to_peak: float  # over the window [m]
    lowest: float  # lowest altitude once airborne / after the payload [m]
    saturated_fraction: float


def judge(
    time, altitude, command, *, setpoint=1.0, start_time=0.0, criterion=HoldCriterion(), u_limit=1.0, from_ground=False
):
    """Apply the hold criterion to one run.

    Returns a :class:`Judgement`; a non-finite altitude gives reason ``'diverged'`` (never raises on
    the data).
    """
    z = np.asarray(altitude, float)
    c = criterion
    win = time >= time[-1] - c.window + 1e-9
    if not np.all(np.isfinite(z)):
        return Judgement(False, False, 'diverged', math.nan, math.nan, math.nan, math.nan)
    zw = z[win]
    mean_error = float(zw.mean() - setpoint)
    ptp = float(np.ptp(zw))
    sat = float(np.mean(np.abs(np.asarray(command, float)[win]) >= u_limit - 1e-9))
    after = time >= start_time
    if from_ground:
        reached = np.nonzero(after & (z >= 2 * c.floor))[0]
        if reached.size == 0:
            return Judgement(False, False, 'no take-off', mean_error, ptp, float(z.max()), sat)
        after = np.arange(z.size) >= reached[0]
    lowest = float(z[after].min())
    half = zw.size // 2
    growing = np.ptp(zw[half:]) > c.growth * np.ptp(zw[:half]) + 0.01
    reason = (
        'ground'
        if lowest < c.floor
        else 'saturated'
        if sat > c.saturation
        else 'oscillation'
        if ptp > c.oscillation
        else 'growing'
        if growing
        else 'offset'
        if abs(mean_error) > c.band
        else ''
    )
    return Judgement(reason == '', reason in ('', 'offset'), reason, mean_error, ptp, lowest, sat)


@dataclass(frozen=True)
class CaseTiming:
    """One case's sweep: the simulated duration and the time the payload is added [s] (0: on board
    from the start, the ``attached`` case)."""

    duration: float
    payload_time: float


@dataclass
class CaseSetup:
    """Timing of the sweeps per case, and the integration step [s] (defaults: the full study;
    :meth:`reduced` for CI)."""

    attached: CaseTiming = CaseTiming(duration=40.0, payload_time=0.0)
    instantaneous: CaseTiming = CaseTiming(duration=50.0, payload_time=10.0)
    step: float = 0.005

    @classmethod
    def reduced(cls) -> 'CaseSetup':
        return cls(attached=CaseTiming(20.0, 0.0), instantaneous=CaseTiming(24.0, 6.0))

    @property
    def payload_time(self) -> float:
        """When the ``instantaneous`` case adds its payload [s]."""
        return self.instantaneous.payload_time

    def timing(self, case: str) -> CaseTiming:
        """The timing of ``case`` (one of :data:`CASES`); raises ValueError for another name."""
        if case not in CASES:
            raise ValueError(f'unknown case {case!r}; choose one of {CASES}')
        return self.attached if case == 'attached' else self.instantaneous


@dataclass
class StudyConfig:
    setpoint: float = 1.0
    delay: float = ARDRONE_LOOP_DELAY
    criterion: HoldCriterion = field(default_factory=HoldCriterion)
    setup: CaseSetup = field(default_factory=CaseSetup)
    overrides: dict = field(default_factory=dict)  # kind → {parameter: value}
    rotor_speed_max: float | None = None  # rad/s; None: the preset's 250 rad/s
    preset: str = 'ardrone2'
    vz_max: float = 1.0  # m/s, the drone's own vertical-speed command limit (control_vz_max)
    progress: bool = False

    def params(self):
        p = resolve_params(self.preset)
        if self.rotor_speed_max is not None:
            if not self.rotor_speed_max > 0:
                raise ValueError('rotor_speed_max must be positive')
            p = dataclasses.replace(p, rotor_speed_max=float(self.rotor_speed_max))
        return p

    def controller(self, kind):
        params = dict(DEFAULTS, controller=kind, **self.overrides.get(kind, {}))
        return controller_from_parameters(params)

    def u_limit(self, kind):
        """The effective command limit: the controller's output limit or the drone's, whichever is smaller."""
        return min(float(dict(DEFAULTS, **self.overrides.get(kind, {}))['output_limit']), self.vz_max)


def _stderr_is_terminal() -> bool:
    """Whether progress bars make sense: stderr is an interactive terminal, not a log or a pipe."""
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):
        return False


def simulate_case(pairs, case, config: StudyConfig, label=''):
    """One batch: run every (controller kind, mass [kg]) pair of ``pairs`` in ``case``.

    Returns (BatchResult, [RunVerdict] in the order of ``pairs``).
    """
    if case not in CASES:
        raise ValueError(f'unknown case {case!r}; choose one of {CASES}')
    pairs = [(k, float(m)) for k, m in pairs]
    masses = np.array([m for _, m in pairs])
    if masses.size == 0 or np.any(masses < 0) or not np.all(np.isfinite(masses)):
        raise ValueError('masses must be a non-empty list of non-negative numbers [kg]')
    timing = config.setup.timing(case)
    duration, start = timing.duration, timing.payload_time
    if case == 'instantaneous' and not (0 < start < duration - config.criterion.window):
        raise ValueError('need 0 < payload_time < duration - window')
    if case == 'attached' and not duration > config.criterion.window:
        raise ValueError('need duration > window')
    bar = None
    if config.progress:
        desc = f'{case} {label}'.strip()
        if _stderr_is_terminal():
            from tqdm import tqdm

            bar = tqdm(total=int(math.ceil(duration / 0.065 - 1e-9)), desc=desc, unit='sample', leave=False)
        else:  # a log: one line per batch, no carriage-return redraws
            print(f'payload study: {desc}: {len(pairs)} runs', file=sys.stderr, flush=True)
    bank = ControllerBank((config.controller(k) for k, _ in pairs), progress=bar)
    for c in bank.controllers:
        c.reset(0.0, config.setpoint)
    try:
        res = simulate_altitude_batch(
            bank,
            config.setpoint,
            duration,
            plant='nonlinear',
            payload=masses,
            payload_time=start,
            actuator_delay=config.delay,
            z0=0.0,
            step=config.setup.step,
            preset=config.params(),
            u_limit=(-config.vz_max, config.vz_max),
        )
    finally:
        if bar is not None:
            bar.close()
    verdicts = []
    for i, (k, m) in enumerate(pairs):
        v = judge(
            res.time,
            res.altitude[i],
            res.command[i],
            setpoint=config.setpoint,
            start_time=start,
            criterion=config.criterion,
            u_limit=config.u_limit(k),
            from_ground=case == 'attached',
        )
        verdicts.append(RunVerdict(k, m, **dataclasses.asdict(v)))
    return res, verdicts


@dataclass
class Limit:
    """Largest mass [kg] that holds (``held``) / stays stable (``stable``), bracketed to ``resolution``."""

    controller: str
    case: str
    held: float  # NaN: not even the smallest mass tried held
    held_bracket: tuple  # (largest held, smallest failed) [kg]; failed = inf if censored
    held_reason: str  # why the smallest failed mass failed
    stable: float
    stable_bracket: tuple
    stable_reason: str
    runs: int = 0  # simulated runs spent on this controller and case

    @property
    def censored(self) -> bool:
        return math.isinf(self.held_bracket[1]) or math.isinf(self.stable_bracket[1])


def _bracket(points):
    """points: sorted [(mass, ok, reason)] → (largest contiguous ok mass or NaN, first failing mass, reason)."""
    lo, hi, why = math.nan, math.inf, ''
    for m, ok, reason in points:
        if not ok:
            hi, why = m, reason
            break
        lo = m
    return lo, hi, why


def find_limits(kinds, case, config: StudyConfig, coarse=REDUCED_COARSE, resolution=0.001, refine_points=9):
    """Vectorised search of the held and stable limits of every controller in ``case``.

    Round 0 runs the coarse grid for all controllers in one batch; every further round runs, in one
    batch, ``refine_points`` masses inside each bracket wider than ``resolution``.
    Returns {kind: Limit}.
    """
    coarse = sorted({float(m) for m in coarse})
    if not coarse or coarse[0] < 0:
        raise ValueError('coarse grid must hold non-negative masses')
    if not (resolution > 0 and refine_points >= 1):
        raise ValueError('need resolution > 0 and refine_points >= 1')
    seen: dict[str, dict] = {k: {} for k in kinds}  # kind → mass → RunVerdict
    grid = [(k, m) for k in kinds for m in coarse]
    rnd = 0
    while grid:
        _, verdicts = simulate_case(grid, case, config, label=f'{",".join(kinds)} round {rnd}')
        for v in verdicts:
            seen[v.controller][v.mass] = v
        grid = []
        for k in kinds:
            for key in ('held', 'stable'):
                lo, hi, _ = _bracket([(m, getattr(v, key), v.reason) for m, v in sorted(seen[k].items())])
                if math.isnan(lo) or math.isinf(hi) or hi - lo <= resolution:
                    continue
                inner = np.linspace(lo, hi, refine_points + 2)[1:-1]
                grid += [(k, round(float(m), 6)) for m in inner if round(float(m), 6) not in seen[k]]
        grid = sorted(set(grid))
        rnd += 1
    out = {}
    for k in kinds:
        pts = sorted(seen[k].items())
        h = _bracket([(m, v.held, v.reason) for m, v in pts])
        s = _bracket([(m, v.stable, v.reason) for m, v in pts])
        out[k] = Limit(k, case, h[0], (h[0], h[1]), h[2], s[0], (s[0], s[1]), s[2], runs=len(pts))
    return out


@dataclass(frozen=True)
class AnalyticLimits:
    """What the model implies from its steady state (module docstring); masses in kg."""

    hover_command_per_100g: float  # vertical-speed command that hovers 100 g more [m/s]
    pv_offset_per_100g: float  # PV's steady altitude offset per 100 g (u / K_p) [m]
    command_authority: float  # payload the ±u_max command can carry with an onboard vz loop sized
    # for the unloaded drone, without integral action
    thrust: float  # payload the rotors can carry at ω_max: the limit of an onboard loop
    # with integral action (or sized for the true mass)
    max_thrust_newton: float  # 4 a ω_max²
    pv_band: float  # payload at which PV's offset reaches the hold band

    def grams(self) -> dict:
        """The fields as a dict, masses in grams."""
        d = dataclasses.asdict(self)
        return {n: (1000.0 * v if n in ('command_authority', 'thrust', 'pv_band') else v) for n, v in d.items()}


def analytic_limits(config: StudyConfig, kind='pv') -> AnalyticLimits:
    """The limits the model implies, from its steady state (module docstring) [kg].

    Raises ValueError from the controller configuration (unknown ``kind``).
    """
    p = config.params()
    m, g = p.mass, p.gravity
    per_command = m * NOMINAL_KG / (NOMINAL_TAU * g)  # kg of payload per m/s of hover command
    u_max = config.u_limit(kind)
    ctl = config.controller(kind)
    kp = getattr(ctl, 'kp', math.nan)
    return AnalyticLimits(
        hover_command_per_100g=0.1 / per_command,
        pv_offset_per_100g=0.1 / per_command / kp,
        command_authority=u_max * per_command,
        thrust=4 * p.thrust_coefficient * p.rotor_speed_max**2 / g - m,
        max_thrust_newton=4 * p.thrust_coefficient * p.rotor_speed_max**2,
        pv_band=config.criterion.band * kp * per_command,
    )


def thrust_for_limit(limit_kg, config: StudyConfig):
    """Rotor limit ω_max [rad/s] and thrust [N] at which a payload ``limit_kg`` exactly needs all of it."""
    p = config.params()
    thrust = (p.mass + limit_kg) * p.gravity
    return math.sqrt(thrust / (4 * p.thrust_coefficient)), thrust


@dataclass
class HangingRun:
    controller: str
    mass: float
    length: float
    held: bool
    stable: bool
    reason: str
    mean_error: float
    peak_to_peak: float
    lowest: float
    saturated_fraction: float
    max_swing_deg: float
    oscillation_amplitude: float = math.nan  # half peak-to-peak over the window, linear drift removed [m]
    drift: float = math.nan  # slope of the altitude over the window [m/s] (MRAC adapting)
    time: np.ndarray | None = field(repr=False, default=None)
    altitude: np.ndarray | None = field(repr=False, default=None)
    command: np.ndarray | None = field(repr=False, default=None)
    swing_deg: np.ndarray | None = field(repr=False, default=None)


def hanging_payload_run(
    kind, config: StudyConfig, mass=0.1, length=0.45, duration=30.0, deflection=0.15, lift_off_altitude=0.5, step=0.002
):
    """Case 2 on the full 12-state model with the rope pendulum (see the module docstring)."""
    from quad_sim.drone_sim import DroneSimulator
    from robot_common.ardrone_interface import FlightState

    if not lift_off_altitude > length:
        raise ValueError('lift_off_altitude must exceed the rope length (the mass must be off the floor)')
    if not duration > config.criterion.window:
        raise ValueError('need duration > window')
    sim = DroneSimulator(
        preset=config.params(),
        actuator_delay=config.delay,
        step=step,
        takeoff_altitude=lift_off_altitude,
        control_vz_max=config.vz_max,
    )
    sim.takeoff()
    while sim.flight_state != FlightState.HOVERING:
        sim.advance(0.065)
        if sim.time > 20.0:
            raise RuntimeError('the take-off to the lift-off altitude did not finish')
    rope = sim.attach_hanging_payload(mass=mass, length=length)
    rope.deflect(deflection, 0.0)
    ctl = config.controller(kind)
    ctl.reset(sim.observation().sonar_altitude, config.setpoint)
    t0 = sim.time
    n = int(math.ceil(duration / ctl.sample_time))
    t, z, u, swing = (np.empty(n) for _ in range(4))
    for i in range(n):
        obs = sim.observation()
        cmd = ctl.update(obs.sonar_altitude, config.setpoint)
        sim.set_command(0.0, 0.0, cmd, 0.0)
        t[i], z[i], u[i], swing[i] = obs.time - t0, obs.position[2], cmd, math.degrees(rope.swing_angle)
        sim.advance(ctl.sample_time)
    v = judge(t, z, u, setpoint=config.setpoint, criterion=config.criterion, u_limit=config.u_limit(kind))
    amplitude, drift = detrended_amplitude(t, z, config.criterion.window)
    return HangingRun(
        kind,
        mass,
        length,
        **dataclasses.asdict(v),
        max_swing_deg=float(swing.max()),
        oscillation_amplitude=amplitude,
        drift=drift,
        time=t,
        altitude=z,
        command=u,
        swing_deg=swing,
    )


def detrended_amplitude(time, altitude, window):
    """(half peak-to-peak of the altitude minus its least-squares line, slope) over the last ``window`` s."""
    time, altitude = np.asarray(time, float), np.asarray(altitude, float)
    w = time >= time[-1] - window + 1e-9
    slope, offset = np.polyfit(time[w], altitude[w], 1)
    return float(np.ptp(altitude[w] - (slope * time[w] + offset)) / 2), float(slope)


def nominal_step_metrics(result, index=0, setpoint=1.0, payload_time=10.0):
    """Step metrics of run ``index`` before the payload (the take-off to the setpoint)."""
    before = result.time < payload_time
    return step_metrics(
        result.time[before], result.altitude[index, before], setpoint, result.command[index, before], initial_value=0.0
    )


@dataclass
class StudyPlan:
    """How much to search: the reduced form (CI) or the full study (``--full``)."""

    coarse: tuple = REDUCED_COARSE
    resolution: float = 0.01
    refine_points: int = 4
    hanging_duration: float = 15.0
    sensitivity: bool = False  # also search with the rotor limit that puts the thrust limit at 135 g

    @classmethod
    def full(cls) -> 'StudyPlan':
        return cls(coarse=FULL_COARSE, resolution=0.0005, refine_points=9, hanging_duration=30.0, sensitivity=True)


def display_masses(limits, kind, case):
    """Masses for the response plots: 0, 100 g, the dissertation's bounds (of every controller, so
    that the panels comparing PV and PV-MRAC at 130 g / 135 g exist), ours and 5 g above them."""
    ms = {0.0, 0.1, *(m for bounds in DISSERTATION_LIMITS.values() for m in bounds.values())}
    lim = limits[kind]
    for v in (lim.held, lim.stable):
        if math.isfinite(v):
            ms |= {v, v + 0.005}
    return sorted(round(m, 6) for m in ms)


@dataclass
class DisplayRuns:
    """The runs shown in the response plots of one case, in the order of ``pairs``."""

    result: object  # quad_sim.batch.BatchResult
    verdicts: list  # [RunVerdict]
    pairs: list  # [(controller kind, mass [kg])]

    def index(self, kind: str, mass: float) -> int:
        """Row of (kind, mass) in ``result``; raises StopIteration if that run is not displayed."""
        return next(i for i, (k, m) in enumerate(self.pairs) if k == kind and abs(m - mass) < 1e-9)


@dataclass
class Sensitivity:
    """The limits again with the rotor limit that puts the thrust limit at 135 g."""

    rotor_speed_max: float  # rad/s
    max_thrust_newton: float
    limits: dict  # case → {kind: Limit}


@dataclass
class Study:
    """Everything :func:`run_study` computed."""

    kinds: tuple
    config: StudyConfig
    plan: StudyPlan
    limits: dict  # case → {kind: Limit}
    display: dict  # case → DisplayRuns
    hanging: dict  # kind → HangingRun
    analytic: dict  # kind → AnalyticLimits
    sensitivity: Sensitivity | None
    runs: int  # simulated runs in total
    runtime: float  # wall seconds


def run_study(
    kinds=('pv', 'pv_mrac'), config: StudyConfig | None = None, plan: StudyPlan | None = None, hanging=True
) -> Study:
    """The whole study: limits per case, the hanging mass, display runs for the plots, the model's
    analytic limits and (``plan.sensitivity``) the limits with a rotor limit matched to 135 g.

    Raises ValueError on an invalid configuration or search plan."""
    import time as _time

    config = config or StudyConfig()
    plan = plan or StudyPlan()
    t_start = _time.perf_counter()
    limits, display, runs = {}, {}, 0
    for case in CASES:
        limits[case] = find_limits(kinds, case, config, plan.coarse, plan.resolution, plan.refine_points)
        runs += sum(lim.runs for lim in limits[case].values())
        pairs = [(k, m) for k in kinds for m in display_masses(limits[case], k, case)]
        res, verdicts = simulate_case(pairs, case, config, label='display')
        runs += len(pairs)
        display[case] = DisplayRuns(res, verdicts, pairs)
    hanging_runs = {}
    if hanging:
        for k in kinds:
            hanging_runs[k] = hanging_payload_run(k, config, duration=plan.hanging_duration)
            runs += 1
    sensitivity = None
    if plan.sensitivity:
        w, thrust = thrust_for_limit(0.135, config)
        sens_config = dataclasses.replace(config, rotor_speed_max=w)
        sensitivity = Sensitivity(w, thrust, {})
        for case in CASES:
            lims = find_limits(kinds, case, sens_config, plan.coarse, plan.resolution, plan.refine_points)
            sensitivity.limits[case] = lims
            runs += sum(lim.runs for lim in lims.values())
    return Study(
        tuple(kinds),
        config,
        plan,
        limits,
        display,
        hanging_runs,
        {k: analytic_limits(config, k) for k in kinds},
        sensitivity,
        runs,
        _time.perf_counter() - t_start,
    )


def _g(kg):
    return math.nan if kg is None or not math.isfinite(kg) else 1000.0 * kg


def verdict_note(study: Study) -> str:
    """Whether the model reproduces the dissertation's bounds, and the physical reason."""
    a = study.analytic[study.kinds[0]]
    lims = study.limits
    stable = [lims[c][k].stable for c in CASES for k in study.kinds if math.isfinite(lims[c][k].stable)]
    w, thrust = thrust_for_limit(0.135, study.config)
    lo = _g(min(stable)) if stable else math.nan
    hi = _g(max(stable)) if stable else math.nan
    return (
        f'NOT REPRODUCED: in this model the drone stays stable up to {lo:.0f}–{hi:.0f} g (dissertation: '
        f'loss of stability at 120–135 g). The payload is a constant input disturbance of the onboard '
        f'vertical-speed loop; hovering needs u = τ g Δm/(m Kg) = {a.hover_command_per_100g:.3f} m/s per '
        f'100 g, so the limit is the ±1 m/s command authority, {_g(a.command_authority):.0f} g '
        f'(the rotors, {a.max_thrust_newton:.1f} N at ω_max, would only saturate at {_g(a.thrust):.0f} g); '
        f'the delayed loop is not destabilised by the mass. The "held" limits are set by the band: PV keeps '
        f'the offset {a.pv_offset_per_100g:.3f} m per 100 g (no integral action) and leaves the band at '
        f'{_g(a.pv_band):.0f} g, PV-MRAC adapts part of it away (γ sets how fast). The real drone ran '
        f'out of authority at about 30 % of its mass: a rotor limit of {w:.0f} rad/s ({thrust:.2f} N, '
        f'{thrust / (study.config.params().mass * 9.81):.2f}× its weight) would put the hover limit at 135 g.'
    )


def headline(study: Study) -> list[str]:
    """The study's answer in three lines, like compared with like.

    1. The dissertation's 120–135 g were a "held" judgement (oscillation about 1 m became obvious,
       §7.7.2.1, §7.7.2.3): the study's own "held" limits (± band) beside them.
    2. The "stable" limit (the same criterion without the band) and the assumption it rests on.
    3. The limit under the other assumption about the onboard vertical-speed loop, computed from
       the model's thrust balance.
    """
    cfg = study.config
    band = cfg.criterion.band
    held = []
    for k in study.kinds:
        for case in CASES:
            ref = DISSERTATION_LIMITS.get(k, {}).get(case)
            ours = study.limits[case][k].held
            held.append(f'{k} {case} {_g(ours):.0f} g' + ('' if ref is None else f' (dissertation {_g(ref):.0f} g)'))
    stable = [study.limits[c][k].stable for c in CASES for k in study.kinds if math.isfinite(study.limits[c][k].stable)]
    a = study.analytic[study.kinds[0]]
    p = cfg.params()
    lo, hi = (_g(min(stable)), _g(max(stable))) if stable else (math.nan, math.nan)
    return [
        f'held (mean altitude within {cfg.setpoint:g} ± {band:g} m, bounded oscillation; the dissertation\'s '
        f'bounds are this kind of judgement): ' + '; '.join(held),
        f'stable (the same without the band): {lo:.0f}–{hi:.0f} g; this assumes an onboard vertical-speed '
        f'loop sized for the unloaded drone, without integral action: the payload is then a constant input '
        f'disturbance and the ±{cfg.vz_max:g} m/s command carries at most {_g(a.command_authority):.0f} g',
        f'with integral action in the onboard loop (or a loop sized for the loaded drone) the onboard loop '
        f'compensates the weight and the limit is the rotors\' thrust: {_g(a.thrust):.0f} g '
        f'(4 a ω_max² = {a.max_thrust_newton:.2f} N at ω_max = {p.rotor_speed_max:g} rad/s, drone {p.mass:.3f} kg)',
    ]


def limits_table(study: Study) -> list[str]:
    """The table of our limits next to the dissertation's, as text lines."""
    lines = [
        f'{"case":<14}{"controller":<10}{"held [g]":>15}{"stable [g]":>15}{"dissertation [g]":>18}'
        f'   fails above because'
    ]

    def span(lo, hi):  # largest mass that passed – smallest that failed
        return f'{_g(lo):.1f}–' + ('?' if math.isinf(hi) else f'{_g(hi):.1f}')

    for case in CASES:
        for k in study.kinds:
            lim = study.limits[case][k]
            ref = DISSERTATION_LIMITS.get(k, {}).get(case)
            lines.append(
                f'{case:<14}{k:<10}{span(*lim.held_bracket):>15}{span(*lim.stable_bracket):>15}'
                f'{("-" if ref is None else f"{_g(ref):.0f}"):>18}'
                f'   held: {lim.held_reason or "-"}, stable: {lim.stable_reason or "-"}'
            )
    for k, h in study.hanging.items():
        ref = DISSERTATION_HANGING.get(k)
        lines.append(
            f'{"hanging 100 g":<14}{k:<10}{("yes" if h.held else "no"):>15}{("yes" if h.stable else "no"):>15}'
            f'{("-" if ref is None else "held"):>18}   mean error {h.mean_error:+.3f} m, oscillation '
            f'±{h.oscillation_amplitude * 1000:.2f} mm (drift {h.drift * 1000:+.2f} mm/s), '
            f'swing ≤ {h.max_swing_deg:.1f}°'
        )
    return lines


def study_json(study: Study) -> dict:
    """JSON-ready summary (masses in grams)."""
    cfg = study.config

    def lim_dict(lim, ref=None):
        return {
            'held_g': _g(lim.held),
            'held_bracket_g': [_g(x) if math.isfinite(x) else None for x in lim.held_bracket],
            'held_reason': lim.held_reason,
            'stable_g': _g(lim.stable),
            'stable_bracket_g': [_g(x) if math.isfinite(x) else None for x in lim.stable_bracket],
            'stable_reason': lim.stable_reason,
            'censored': lim.censored,
            'runs': lim.runs,
            'dissertation_g': None if ref is None else _g(ref),
        }

    out = {
        'criterion': dict(dataclasses.asdict(cfg.criterion), text=cfg.criterion.describe(cfg.setpoint)),
        'model': {
            'plant': 'quad_sim.batch nonlinear (vertical rigid body, onboard vz loop, rotor saturation)',
            'preset': cfg.preset,
            'mass_kg': cfg.params().mass,
            'delay_s': cfg.delay,
            'rotor_speed_max': cfg.params().rotor_speed_max,
            'vz_max': cfg.vz_max,
            'setpoint': cfg.setpoint,
            'setup': dataclasses.asdict(cfg.setup),
            'overrides': cfg.overrides,
        },
        'plan': dataclasses.asdict(study.plan),
        'analytic_g': {k: a.grams() for k, a in study.analytic.items()},
        'headline': headline(study),
        'limits': {
            case: {k: lim_dict(lim, DISSERTATION_LIMITS.get(k, {}).get(case)) for k, lim in study.limits[case].items()}
            for case in CASES
        },
        'hanging': {
            k: {
                'held': h.held,
                'stable': h.stable,
                'reason': h.reason,
                'mean_error': h.mean_error,
                'peak_to_peak': h.peak_to_peak,
                'oscillation_amplitude': h.oscillation_amplitude,
                'drift': h.drift,
                'lowest': h.lowest,
                'max_swing_deg': h.max_swing_deg,
                'mass_kg': h.mass,
                'rope_m': h.length,
                'dissertation_held': DISSERTATION_HANGING.get(k),
            }
            for k, h in study.hanging.items()
        },
        'reproduced': False,
        'note': verdict_note(study),
        'runs': study.runs,
        'runtime_s': study.runtime,
    }
    if study.sensitivity:
        s = study.sensitivity
        out['sensitivity'] = {
            'rotor_speed_max': s.rotor_speed_max,
            'max_thrust_newton': s.max_thrust_newton,
            'limits': {
                c: {k: lim_dict(lim, DISSERTATION_LIMITS.get(k, {}).get(c)) for k, lim in s.limits[c].items()}
                for c in CASES
            },
        }
    return out


def _legend_below(ax) -> None:
    """The panel's legend under its axes, where it covers no data."""
    ax.legend(fontsize=6, loc='upper center', bbox_to_anchor=(0.5, -0.14), ncol=3, frameon=False)


def plot_study(study, path):
    """Altitude responses like Figures 7.41-7.48 (two rows of four panels)."""
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 4, figsize=(18, 11), sharey=True, layout='constrained')
    kinds = study.kinds
    sp = study.config.setpoint

    def runs_of(case, kind=None, mass=None):
        d = study.display[case]
        for i, (k, m) in enumerate(d.pairs):
            if (kind is None or k == kind) and (mass is None or abs(m - mass) < 1e-9):
                yield i, k, m, d.verdicts[i]

    def panel(ax, case, title, kind=None, mass=None):
        res = study.display[case].result
        for i, k, m, v in runs_of(case, kind, mass):
            label = f'{k} ' if kind is None else ''
            ax.plot(
                res.time,
                res.altitude[i],
                lw=1,
                label=f'{label}{1000 * m:.1f} g ({"held" if v.held else "stable" if v.stable else v.reason})',
            )
        if case == 'instantaneous':
            ax.axvline(study.config.setup.payload_time, color='k', lw=0.8, ls='--', label='payload step')
        ax.set_title(title, fontsize=9)
        _legend_below(ax)

    ordered = [k for k in ('pv_mrac', 'pv') if k in kinds] or list(kinds)
    top = [(ax, k) for ax, k in zip(axes[0][:2], ordered)]
    for ax, k in top:
        panel(ax, 'attached', f'{k}: varying attached mass (cf. Fig. {7.41 if k == "pv_mrac" else 7.42})', kind=k)
    panel(axes[0][2], 'attached', '130 g attached (cf. Fig. 7.43)', mass=0.13)
    ax = axes[0][3]
    for k, h in study.hanging.items():
        ax.plot(h.time, h.altitude, lw=1, label=f'{k} (oscillation ±{h.oscillation_amplitude * 1000:.2f} mm)')
    ax.set_title('100 g hanging on 0.45 m (cf. Fig. 7.44)', fontsize=9)
    panel(axes[1][0], 'instantaneous', '100 g instantaneous (cf. Fig. 7.45)', mass=0.1)
    panel(axes[1][1], 'instantaneous', '135 g instantaneous (cf. Fig. 7.46)', mass=0.135)
    for ax, k in zip(axes[1][2:], [k for k in ('pv', 'pv_mrac') if k in kinds] or list(kinds)):
        panel(ax, 'instantaneous', f'{k}: varying instantaneous mass (cf. Fig. {7.47 if k == "pv" else 7.48})', kind=k)
    for ax in axes.flat:
        ax.axhline(sp, color='k', lw=0.5, ls=':', label='setpoint')
        ax.axhspan(
            sp - study.config.criterion.band,
            sp + study.config.criterion.band,
            color='0.9',
            zorder=0,
            label=f'held band ±{study.config.criterion.band:g} m',
        )
        ax.grid(True)
        ax.set_xlabel('t [s]')
    _legend_below(axes[0][3])
    for row in axes:
        row[0].set_ylabel('altitude [m]')
    fig.suptitle(textwrap.fill(study.config.criterion.describe(sp), 200), fontsize=8)
    fig.savefig(path, dpi=90)
    plt.close(fig)

"""Vectorised simulation of N altitude loops at once (parameter sweeps, Monte Carlo).

Every run r has its own plant parameters (Kg, τ, payload mass and time, delays, ...), given as
scalars (shared) or arrays of length N. The controller is one vectorised callable

    u = controller(t, measured_altitude[N], setpoint[N])  ->  array [N]

evaluated every ``control_period`` (the AR.Drone's T_s = 0.065 s by default) with
sample-and-hold; the plants are integrated with fixed-step RK4 at ``step`` (numpy over N).

Plants (``plant``), all z up, ground at z = 0:

* ``reduced2`` — the AR.Drone's vertical-speed loop: z̈ = (Kg (u + d) - ż) / τ, i.e.
  Kg / (τ s² + s) (3.116) from the vz command u [m/s];
* ``first_order`` — ż = Kg (u + d), (3.122) without the delay;
* ``black_box`` — the identified ARX model (3.112), (b1 s + b0)/(s² + a1 s + a0) from u + d, its
  input scaled by Kg / NOMINAL_KG (``Kg`` is the gain relative to the nominal plant; ``tau`` is
  not used), observable canonical states (z, w): ż = −a1 z + w + b1 u', ẇ = −a0 z + b0 u'. It is
  an identified linear model: no ground contact;
* ``double_integrator`` — z̈ = 8 a ω_o Δω / (m + Δm) - g Δm / (m + Δm), (3.85)-(3.87), u = Δω
  [rad/s] (the dissertation saturates it at ±50 rad/s: pass ``u_limit=(-50, 50)``);
* ``nonlinear`` — vertical rigid-body motion with the onboard vertical-speed loop of
  :mod:`quad_sim.flight_controller` (nominal mass), rotor-speed saturation and the true mass:
  z̈ = 4 a ω² / (m + Δm) - g with ω = clip(sqrt(m (g + (Kg u - ż)/τ) / 4a), 0, ω_max).

A payload Δm (from ``payload_time`` on) enters the vz-command plants as the input disturbance
d = -τ g Δm / (m Kg), the sink the vertical-speed loop develops (see ``drone_sim``).

Delays: ``actuator_delay`` shifts the held controller output (exactly, per run: the command
applied at t is the one computed at the last controller instant ≤ t - Td); ``sensor_delay``
shifts the altitude the controller sees (linear interpolation of the RK4 trajectory, like a
transport delay on the sensor path). ``noise_std`` adds seeded Gaussian noise to measurements.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from .altitude_plants import ARDRONE_SAMPLE_TIME, ARX2_DENOMINATOR, ARX2_NUMERATOR, NOMINAL_KG, NOMINAL_TAU
from .quadrotor import hover_rotor_speed, resolve_params

PLANTS = ('reduced2', 'first_order', 'double_integrator', 'nonlinear', 'black_box')


@dataclass
class BatchResult:
    time: np.ndarray  # [K] controller instants [s]
    altitude: np.ndarray  # [N, K] true altitude at those instants [m]
    vertical_speed: np.ndarray  # [N, K] [m/s]
    measured: np.ndarray  # [N, K] altitude the controller saw (delayed, noisy) [m]
    setpoint: np.ndarray  # [N, K]
    command: np.ndarray  # [N, K] controller output (after u_limit)

    @property
    def n(self) -> int:
        return self.altitude.shape[0]


def _per_run(value, n, name):
    a = np.asarray(value, dtype=float)
    if a.ndim == 0:
        a = np.full(n, float(a))
    if a.shape != (n,):
        raise ValueError(f'{name} must be a scalar or an array of length {n}, got shape {a.shape}')
    return a


def _run_count(*values):
    sizes = {np.asarray(v).shape[0] for v in values if np.ndim(v) == 1}
    if len(sizes) > 1:
        raise ValueError(f'per-run arrays disagree in length: {sorted(sizes)}')
    return sizes.pop() if sizes else 1


def simulate_altitude_batch(
    controller: Callable,
    setpoint,
    duration: float,
    *,
    plant: str = 'reduced2',
    n: int | None = None,
    Kg=NOMINAL_KG,
    tau=NOMINAL_TAU,
    payload=0.0,
    payload_time=0.0,
    actuator_delay=0.0,
    sensor_delay=0.0,
    z0=0.0,
    noise_std=0.0,
    seed: int = 0,
    control_period: float = ARDRONE_SAMPLE_TIME,
    step: float = 0.001,
    u_limit=(-1.0, 1.0),
    preset='ardrone2',
) -> BatchResult:
    """Simulate N closed altitude loops for ``duration`` s; see the module docstring."""
    if plant not in PLANTS:
        raise ValueError(f'unknown plant {plant!r}; choose one of {PLANTS}')
    if not (duration > 0 and step > 0 and control_period >= step):
        raise ValueError('need duration > 0 and control_period >= step > 0')
    sp_const = None if callable(setpoint) else setpoint
    if n is None:
        n = _run_count(
            Kg, tau, payload, payload_time, actuator_delay, sensor_delay, z0, *(() if sp_const is None else (sp_const,))
        )
    Kg, tau, payload, payload_time, actuator_delay, sensor_delay, z = (
        _per_run(v, n, name)
        for v, name in (
            (Kg, 'Kg'),
            (tau, 'tau'),
            (payload, 'payload'),
            (payload_time, 'payload_time'),
            (actuator_delay, 'actuator_delay'),
            (sensor_delay, 'sensor_delay'),
            (z0, 'z0'),
        )
    )
    if np.any(Kg <= 0) or np.any(tau <= 0) or np.any(payload < 0):
        raise ValueError('Kg and tau must be positive and payload >= 0')
    if np.any(actuator_delay < 0) or np.any(sensor_delay < 0):
        raise ValueError('delays must be >= 0')
    params = resolve_params(preset)
    m, g, a = params.mass, params.gravity, params.thrust_coefficient
    w0 = hover_rotor_speed(params)
    w_max, w_min = params.rotor_speed_max, params.rotor_speed_min
    rng = np.random.default_rng(seed)

    hold = max(1, int(round(control_period / step)))
    control_period = hold * step
    n_ctrl = int(math.ceil(duration / control_period - 1e-9))
    # sensor history ring over the longest sensor delay (+2 samples for interpolation)
    ring_len = int(math.ceil(sensor_delay.max() / step)) + 2
    ring = np.repeat(z[None, :], ring_len, axis=0)
    ring_pos = 0  # index of the newest row
    d_steps = sensor_delay / step
    d_floor = np.floor(d_steps).astype(int)
    d_frac = d_steps - d_floor
    cols = np.arange(n)

    # controller outputs by instant; the actuator delay picks one per run and integration step
    history = np.zeros((n_ctrl, n))
    v = np.zeros(n)

    def accel(zz, vv, u, dm_on):
        if plant == 'reduced2':
            return (Kg * (u + dm_on * dist) - vv) / tau
        if plant == 'double_integrator':
            mass = m + dm_on * payload
            return 8 * a * w0 / mass * u - g * dm_on * payload / mass
        # nonlinear
        thrust_ref = m * (g + (Kg * u - vv) / tau)
        w = np.clip(np.sqrt(np.maximum(thrust_ref, 0.0) / (4 * a)), w_min, w_max)
        return 4 * a * w * w / (m + dm_on * payload) - g

    dist = -NOMINAL_TAU * g * payload / (m * Kg)
    (xb1, xb0), (_, xa1, xa0) = ARX2_NUMERATOR, ARX2_DENOMINATOR
    w = np.zeros(n)  # second observable-canonical state of black_box

    out_t = np.arange(n_ctrl) * control_period
    out_z = np.empty((n, n_ctrl))
    out_v = np.empty((n, n_ctrl))
    out_y = np.empty((n, n_ctrl))
    out_r = np.empty((n, n_ctrl))
    out_u = np.empty((n, n_ctrl))
    lo, hi = u_limit
    k_step = 0
    for k in range(n_ctrl):
        t = k * control_period
        # measured altitude: z(t - Td_s), linear interpolation in the ring
        i0 = (ring_pos - d_floor) % ring_len
        i1 = (i0 - 1) % ring_len
        measured = ring[i0, cols] * (1 - d_frac) + ring[i1, cols] * d_frac
        if noise_std > 0:
            measured = measured + rng.normal(0.0, noise_std, n)
        sp = np.broadcast_to(np.asarray(setpoint(t) if sp_const is None else sp_const, float), (n,))
        u = np.clip(np.asarray(controller(t, measured, sp), dtype=float), lo, hi)
        if u.shape != (n,):
            u = np.broadcast_to(u, (n,)).copy()
        history[k] = u
        out_t[k], out_z[:, k], out_v[:, k], out_y[:, k], out_r[:, k], out_u[:, k] = t, z, v, measured, sp, u
        for _ in range(hold):
            ts = k_step * step
            # index of the controller instant whose output is applied now (per run)
            src = np.floor((ts - actuator_delay) / control_period + 1e-9).astype(int)
            ua = np.where(src >= 0, history[np.clip(src, 0, k), cols], 0.0)
            on = (ts >= payload_time).astype(float)
            if plant == 'first_order':
                z = z + step * Kg * (ua + on * dist)
                v = Kg * (ua + on * dist)
            elif plant == 'black_box':
                ub = Kg / NOMINAL_KG * (ua + on * dist)
                h2 = 0.5 * step
                dz1, dw1 = -xa1 * z + w + xb1 * ub, -xa0 * z + xb0 * ub
                dz2, dw2 = -xa1 * (z + h2 * dz1) + w + h2 * dw1 + xb1 * ub, -xa0 * (z + h2 * dz1) + xb0 * ub
                dz3, dw3 = -xa1 * (z + h2 * dz2) + w + h2 * dw2 + xb1 * ub, -xa0 * (z + h2 * dz2) + xb0 * ub
                dz4, dw4 = -xa1 * (z + step * dz3) + w + step * dw3 + xb1 * ub, -xa0 * (z + step * dz3) + xb0 * ub
                z = z + step / 6 * (dz1 + 2 * dz2 + 2 * dz3 + dz4)
                w = w + step / 6 * (dw1 + 2 * dw2 + 2 * dw3 + dw4)
                v = -xa1 * z + w + xb1 * ub
            else:
                h2 = 0.5 * step
                a1 = accel(z, v, ua, on)
                z2, v2 = z + h2 * v, v + h2 * a1
                a2 = accel(z2, v2, ua, on)
                z3, v3 = z + h2 * v2, v + h2 * a2
                a3 = accel(z3, v3, ua, on)
                z4, v4 = z + step * v3, v + step * a3
                a4 = accel(z4, v4, ua, on)
                z = z + step / 6 * (v + 2 * v2 + 2 * v3 + v4)
                v = v + step / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
            below = z < 0.0
            if plant != 'black_box' and below.any():
                z = np.where(below, 0.0, z)
                v = np.where(below, np.maximum(v, 0.0), v)
            ring_pos = (ring_pos + 1) % ring_len
            ring[ring_pos] = z
            k_step += 1
    return BatchResult(out_t, out_z, out_v, out_y, out_r, out_u)


def proportional_velocity_controller(kp, kv, vertical_speed_limit=1.0):
    """A vectorised PV law u = Kp (r - y) - Kv ẏ (ẏ by backward difference of y at the control
    rate), the baseline of §3.2.5; handy for sweeps and tests of this module."""
    state = {'y': None, 't': None}

    def controller(t, y, r):
        if state['y'] is None or t <= state['t']:
            dy = np.zeros_like(y)
        else:
            dy = (y - state['y']) / (t - state['t'])
        state['y'], state['t'] = y.copy(), t
        return np.clip(kp * (r - y) - kv * dy, -vertical_speed_limit, vertical_speed_limit)

    return controller

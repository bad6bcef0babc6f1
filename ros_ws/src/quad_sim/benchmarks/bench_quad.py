"""Benchmark of the quad_sim air side (prints figures; no assertions).

1. single nonlinear run at a 1 ms RK4 step: the bare 12-state model (plain-float derivative) and
   the full DroneSimulator (onboard controller, delays, flight states), as multiples of real
   time; baseline: the same RK4 with a numpy-array derivative, measured here.
2. batch of 1000 altitude loops (P control at T_s = 0.065 s, per-run delays / payloads),
   simulated seconds per wall-clock second; baseline: the same loop, one run, through
   python-control's input_output_response.

Figures are given per wall-clock second and per CPU second of this process (the machine is
shared; the CPU figure is the code's own speed, the wall figure what a run saw).

Run: ./tools/with_env .venv/bin/python ros_ws/src/quad_sim/benchmarks/bench_quad.py
"""

import time

import control
import numpy as np

from quad_sim.batch import simulate_altitude_batch
from quad_sim.drone_sim import DroneSimulator
from quad_sim.quadrotor import PRESETS, QuadrotorModel, hover_state, rotation_matrix, euler_rate_matrix


class Timer:
    """Wall and CPU seconds of a block."""

    def __enter__(self):
        self.w, self.c = time.perf_counter(), time.process_time()
        return self

    def __exit__(self, *exc):
        self.wall = time.perf_counter() - self.w
        self.cpu = time.process_time() - self.c


def fmt(sim_seconds, timer, unit='x real time'):
    return f'{sim_seconds / timer.wall:9.1f} {unit} (wall), {sim_seconds / timer.cpu:9.1f} (CPU)'


def numpy_derivative(params):
    """The same equations with small numpy arrays (the baseline the float version replaces)."""
    m, g = params.mass, params.gravity
    J = np.diag(params.inertia)
    Jinv = np.linalg.inv(J)

    def f(s, thrust, torque):
        s = np.asarray(s)
        R = rotation_matrix(*s[3:6])
        v, w = s[6:9], s[9:12]
        acc = -np.cross(w, v) + R.T @ np.array([0.0, 0.0, -g]) + np.array([0.0, 0.0, thrust / m])
        wdot = Jinv @ (np.asarray(torque) - np.cross(w, J @ w))
        return np.concatenate([R @ v, euler_rate_matrix(s[3], s[4]) @ w, acc, wdot])

    return f


def rk4_numpy(f, s, thrust, torque, dt):
    k1 = f(s, thrust, torque)
    k2 = f(s + 0.5 * dt * k1, thrust, torque)
    k3 = f(s + 0.5 * dt * k2, thrust, torque)
    k4 = f(s + dt * k3, thrust, torque)
    return s + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def bench_single():
    p = PRESETS['ardrone2']
    model = QuadrotorModel(p)
    sim_seconds = 10.0
    n = int(sim_seconds / 0.001)
    s = hover_state(1.0)
    with Timer() as floats:
        for _ in range(n):
            s = model.step_rk4(s, p.weight, (1e-5, -1e-5, 1e-6), 0.001)

    f = numpy_derivative(p)
    s = np.array(hover_state(1.0))
    with Timer() as arrays:
        for _ in range(n // 10):
            s = rk4_numpy(f, s, p.weight, (1e-5, -1e-5, 1e-6), 0.001)

    sim = DroneSimulator(model='nonlinear', actuator_delay=0.1, sensor_delay=0.05, noise_std=0.005)
    sim.takeoff()
    with Timer() as drone:
        sim.advance(5.0)
        sim.set_command(0.3, -0.2, 0.4, 0.5)
        sim.advance(5.0)
        sim.hover()
        sim.advance(10.0)
    print('single nonlinear run, RK4 step 1 ms')
    print(f'  12-state model, plain-float derivative : {fmt(sim_seconds, floats)}')
    print(f'  12-state model, numpy-array derivative : {fmt(sim_seconds / 10, arrays)}  (baseline)')
    ratio = (sim_seconds / floats.cpu) / (sim_seconds / 10 / arrays.cpu)
    print(f'  ratio float / numpy (CPU)              : {ratio:9.1f}')
    print(f'  DroneSimulator (controller+delays)     : {fmt(20.0, drone)}  (target >= 50)')


def bench_batch():
    n, duration, kp = 1000, 20.0, 1.31
    rng = np.random.default_rng(0)
    delays = rng.uniform(0.0, 0.5, n)
    payloads = rng.uniform(0.0, 0.15, n)

    def ctrl(t, y, r):
        return kp * (r - y)

    results = {}
    for plant in ('reduced2', 'nonlinear'):
        with Timer() as timer:
            simulate_altitude_batch(
                ctrl, 1.0, duration, plant=plant, actuator_delay=delays, payload=payloads, payload_time=5.0
            )
        results[plant] = timer

    # baseline: the same loop (Kg/(τs²+s), P control with saturation, no delay) as one
    # python-control interconnection, evaluated on the same 1 ms grid
    plant = control.nlsys(
        lambda t, x, u, params: [x[1], (0.9451 * u[0] - x[1]) / 0.1304],
        lambda t, x, u, params: [x[0]],
        inputs=1,
        outputs=1,
        states=2,
        name='plant',
    )
    controller = control.nlsys(
        None, lambda t, x, u, params: [np.clip(kp * (1.0 - u[0]), -1, 1)], inputs=1, outputs=1, name='controller'
    )
    loop = control.interconnect(
        [plant, controller],
        connections=[['plant.u[0]', 'controller.y[0]'], ['controller.u[0]', 'plant.y[0]']],
        inplist=[],
        outlist=['plant.y[0]'],
    )
    t = np.arange(0.0, duration, 0.001)
    with Timer() as baseline:
        control.input_output_response(loop, t, 0.0, [0.0, 0.0])
    unit = 'sim s per s'
    print(f'batch of {n} altitude loops, {duration:.0f} s each, T_s = 0.065 s, RK4 1 ms, per-run delay/payload')
    for plant, timer in results.items():
        print(f'  {plant:10s}: {fmt(n * duration, timer, unit)}  (target >= 1000)')
    print(f'  python-control input_output_response, one run: {fmt(duration, baseline, unit)}  (baseline)')
    ratio = (n * duration / results['reduced2'].cpu) / (duration / baseline.cpu)
    print(f'  ratio batch(reduced2) / input_output_response (CPU): {ratio:9.0f}')


if __name__ == '__main__':
    bench_single()
    bench_batch()

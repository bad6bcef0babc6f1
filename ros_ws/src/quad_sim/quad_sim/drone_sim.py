"""The AR.Drone 2.0 emulator core: plant + onboard flight controller + delays + flight states.

``DroneSimulator`` is what ``quad_sim_node`` and the AR.Drone protocol emulator drive. It
accepts the drone's command semantics (tilt fractions, vertical speed m/s, yaw rate, hover),
take-off / land / emergency toggling, payload steps, and reports a :class:`DroneObservation`.

Plants (``model``):

* ``nonlinear`` — the 12-state rigid body (3.39)-(3.58) with the onboard controller of
  :mod:`quad_sim.flight_controller` running at ``control_period`` (sample-and-hold of the
  rotor speeds), rotor saturation, fixed-step RK4 at ``step``.
* ``double_integrator`` — (3.89) in Δω with the same vertical-speed loop, Δω saturated at
  ±50 rad/s (§3.2.3.5.4); with a payload, B and the weight imbalance follow (3.85).
* ``first_order`` (3.122, K = 1), ``reduced2`` (3.116), ``arx2`` (3.112) — vertical-speed
  command → altitude. A payload Δm enters these black-box models as the input disturbance
  -τ g Δm / (m Kg) that the nonlinear model's vertical-speed loop produces (steady sink rate
  τ g Δm / m).

Linear plants move only vertically (x, y, attitude stay at the hover values; yaw integrates the
yaw-rate command). They are integrated with their exact zero-order-hold discretisation at
``step``. The command enters through the actuator ``TransportDelay`` and everything the drone
reports through the sensor one; the sonar altitude gets seeded Gaussian noise ``noise_std``.

Flight states (ardrone_autonomy names): landed, taking_off (climb to ``takeoff_altitude`` ≈ 1 m),
hovering (all-zero command: hold position), flying, landing (descend at ``landing_speed`` until
on the ground), emergency (motors off).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from . import altitude_plants as plants
from .flight_controller import Command, OnboardFlightController, wrap_angle
from .payload import HangingPayload, PayloadSchedule
from .quadrotor import (
    QuadrotorModel,
    hover_rotor_speed,
    hover_state,
    resolve_params,
    rotor_speeds_for_wrench,
    wrench_from_rotor_speeds,
)
from .transport_delay import ActuatorSensorDelays, TransportDelay
from robot_common.ardrone_interface import FlightState as FS

MODELS = ('nonlinear', 'double_integrator', 'first_order', 'arx2', 'reduced2')
FLIGHT_STATES = (FS.LANDED, FS.TAKING_OFF, FS.HOVERING, FS.FLYING, FS.LANDING, FS.EMERGENCY)  # the ones simulated
BATTERY_FLIGHT_TIME = 900.0  # s of flight on a full battery ("about fifteen minutes", §5.2.2)
BATTERY_IDLE_TIME = 3 * 3600.0
_OBS_SIZE = 20  # pos3 vel3 bodyvel3 euler3 rates3 acc3 sonar1 thrust1


@dataclass
class DroneObservation:
    time: float
    position: tuple  # x, y, z [m]; z = altitude above ground
    velocity: tuple  # world frame [m/s]
    body_velocity: tuple  # body FLU [m/s]
    euler: tuple  # roll, pitch, yaw [rad]
    angular_velocity: tuple  # body FLU [rad/s]
    linear_acceleration: tuple  # body specific force [m/s²] (+g on z at rest)
    sonar_altitude: float  # [m], through the sensor delay, with noise
    battery_percent: float
    rotor_speeds: tuple  # [rad/s]
    flight_state: FS = FS.LANDED
    payload_mass: float = 0.0


def world_velocity(s):
    """World-frame velocity (3.56)/(3.57) of a 12-state vector."""
    roll, pitch, yaw, u, v, w = s[3], s[4], s[5], s[6], s[7], s[8]
    sf, cf, st, ct = math.sin(roll), math.cos(roll), math.sin(pitch), math.cos(pitch)
    sp, cp = math.sin(yaw), math.cos(yaw)
    return (
        ct * cp * u + (sf * st * cp - cf * sp) * v + (cf * st * cp + sf * sp) * w,
        ct * sp * u + (sf * st * sp + cf * cp) * v + (cf * st * sp - sf * cp) * w,
        -st * u + sf * ct * v + cf * ct * w,
    )


class DroneSimulator(ActuatorSensorDelays):
    _x: np.ndarray  # state of the linear plant models, made by _setup_linear

    def __init__(
        self,
        preset='ardrone2',
        model='nonlinear',
        actuator_delay=0.0,
        sensor_delay=0.0,
        noise_std=0.0,
        seed=0,
        step=0.001,
        control_vz_max=1.0,
        euler_angle_max=0.21,
        control_yaw=1.75,
        control_period=0.005,
        takeoff_altitude=1.0,
        landing_speed=0.5,
        max_delay=10.0,
        gains=None,
    ):
        if model not in MODELS:
            raise ValueError(f'unknown model {model!r}; choose one of {MODELS}')
        if not (step > 0 and math.isfinite(step)):
            raise ValueError(f'step must be positive, got {step}')
        if not (control_period >= step):
            raise ValueError('control_period must be at least one integration step')
        if not (noise_std >= 0):
            raise ValueError('noise_std must be >= 0')
        self.nominal = resolve_params(preset)
        self.model = model
        self.step = float(step)
        self.control_steps = max(1, int(round(control_period / step)))
        self.control_period = self.control_steps * self.step
        self.takeoff_altitude = float(takeoff_altitude)
        self.landing_speed = float(landing_speed)
        self.noise_std = float(noise_std)
        self.rng = np.random.default_rng(seed)
        self.controller = OnboardFlightController(
            self.nominal, gains, euler_angle_max=euler_angle_max, control_vz_max=control_vz_max, control_yaw=control_yaw
        )
        self.body = QuadrotorModel(self.nominal)
        self.payload_mass = 0.0
        self.pendulum: HangingPayload | None = None
        self.schedule = PayloadSchedule()
        self._actuator = TransportDelay(
            actuator_delay, np.array([0.0, 0.0, 0.0, 0.0, 1.0]), max_delay, 'actuator_delay'
        )
        self._sensor = TransportDelay(sensor_delay, None, max_delay, 'sensor_delay')
        self._command = np.array([0.0, 0.0, 0.0, 0.0, 1.0])
        self._actuator.push(0.0, self._command)
        self._last_push = 0.0
        self._k = 0
        self._target = 0.0
        self.flight_state = FS.LANDED
        self.battery_percent = 100.0
        self.state = hover_state(0.0)
        self.rotor_speeds = (0.0, 0.0, 0.0, 0.0)
        self._thrust = 0.0
        self._torque = (0.0, 0.0, 0.0)
        self._force = (0.0, 0.0, 0.0)
        self._noise = 0.0
        self._yaw_lin = 0.0
        self._lin_input = 0.0
        self._fall = None  # [z, vz] while a linear-model drone falls with motors off
        self._setup_linear()
        self._push_sensor()

    # ----- commands ---------------------------------------------------------------------------
    @property
    def time(self) -> float:
        return self._k * self.step

    def takeoff(self):
        if self.flight_state == FS.LANDED:
            self.flight_state = FS.TAKING_OFF
            self.controller.reset()

    def land(self):
        if self.flight_state in (FS.TAKING_OFF, FS.HOVERING, FS.FLYING):
            self.flight_state = FS.LANDING

    def toggle_emergency(self):
        """The AR.Drone's reset: enter emergency (motors off) or leave it (→ landed)."""
        self.flight_state = FS.LANDED if self.flight_state == FS.EMERGENCY else FS.EMERGENCY

    def set_command(self, tilt_forward=0.0, tilt_left=0.0, vertical_speed=0.0, yaw_rate=0.0):
        """A non-hover command (fractions of euler_angle_max, m/s, rad/s); NaN → ValueError."""
        values = [float(tilt_forward), float(tilt_left), float(vertical_speed), float(yaw_rate)]
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f'non-finite command {values}')
        self._set_command(np.array(values + [0.0]))

    def hover(self):
        """The all-zero command: hover holding position."""
        self._set_command(np.array([0.0, 0.0, 0.0, 0.0, 1.0]))

    def _set_command(self, command):
        # The command is piecewise constant: feeding the delay line only at changes, as
        # (t - step, old) and (t, new), gives exactly what pushing it at every step would.
        if np.array_equal(command, self._command):
            return
        t = self.time
        if t - self.step > self._last_push:
            self._actuator.push(t - self.step, self._command)
        self._actuator.push(t, command)
        self._last_push = t
        self._command = command

    def add_payload(self, kg: float):
        """Add (or with kg < 0 remove) rigidly attached mass as a step now."""
        self.set_payload(self.payload_mass + kg)

    def set_payload(self, kg: float):
        """Set the total rigidly attached payload mass [kg] as a step now."""
        kg = float(kg)
        if not (math.isfinite(kg) and kg >= 0):
            raise ValueError(f'payload mass must be finite and >= 0, got {kg}')
        self.payload_mass = kg
        self.body.params = self.nominal.with_payload(kg)
        self._setup_linear()

    def schedule_payload(self, events):
        """Total payload steps [(t, kg), ...] at simulated times."""
        merged = self.schedule.events + [(float(t), float(kg)) for t, kg in events]
        self.schedule = PayloadSchedule(merged)

    def attach_hanging_payload(self, mass=0.1, length=0.45, **kw) -> HangingPayload:
        """Case 2 of §5.6.2: hang a mass on a rope under the vehicle (nonlinear model only)."""
        if self.model != 'nonlinear':
            raise ValueError('a hanging payload needs the nonlinear model')
        self.pendulum = HangingPayload(mass=mass, length=length, **kw)
        return self.pendulum

    # ----- simulation -------------------------------------------------------------------------
    def advance(self, dt: float):
        """Advance simulated time by dt seconds (in whole integration steps, remainder carried)."""
        if not (dt >= 0 and math.isfinite(dt)):
            raise ValueError(f'dt must be finite and >= 0, got {dt}')
        self._target += dt
        n = int(math.floor(self._target / self.step + 1e-9)) - self._k
        for _ in range(n):
            self._step_once()

    def _step_once(self):
        t = self.time
        if self._k % self.control_steps == 0:
            for _, kg in self.schedule.due(t):
                self.set_payload(kg)
            self._control(t)
            flying = self.flight_state not in (FS.LANDED, FS.EMERGENCY)
            self.battery_percent = max(
                0.0,
                self.battery_percent
                - 100.0 * self.control_period / (BATTERY_FLIGHT_TIME if flying else BATTERY_IDLE_TIME),
            )
        if self.model == 'nonlinear':
            self._step_nonlinear()
        else:
            self._step_linear()
        self._k += 1
        if self._k % self.control_steps == 0:
            self._push_sensor()

    def _delayed_command(self, t) -> Command:
        c = self._actuator.sample(t)
        return Command(float(c[0]), float(c[1]), float(c[2]), float(c[3]), bool(c[4] >= 0.5))

    def _altitude(self) -> float:
        return self.state[2] if self.model == 'nonlinear' else self._lin_z()

    def _vertical_speed(self) -> float:
        return self._world_velocity()[2]

    def _flight_logic(self, command: Command):
        """Flight-state transitions; returns the vertical-speed override (or None)."""
        z = self._altitude()
        fs = self.flight_state
        if fs == FS.TAKING_OFF:
            if abs(z - self.takeoff_altitude) < 0.05 and abs(self._vertical_speed()) < 0.1:
                self.flight_state = FS.HOVERING
                self.controller.capture_hold(self.state, self.takeoff_altitude)
            else:
                return None
        if self.flight_state in (FS.HOVERING, FS.FLYING):
            self.flight_state = FS.HOVERING if command.hover else FS.FLYING
            return None
        if fs == FS.LANDING:
            if z <= 0.0 and self._on_ground:
                self.flight_state = FS.LANDED
                return None
            return -self.landing_speed
        return None

    def _control(self, t):
        command = self._delayed_command(t)
        override = self._flight_logic(command)
        fs = self.flight_state
        if fs in (FS.LANDED, FS.EMERGENCY):
            self._thrust, self._torque = 0.0, (0.0, 0.0, 0.0)
            self.rotor_speeds = (0.0, 0.0, 0.0, 0.0)
            self._lin_input = 0.0
            return
        if fs == FS.TAKING_OFF:
            command = Command(hover=True)
            if self.controller.hold is None:
                self.controller.capture_hold(self.state, self.takeoff_altitude)
        elif fs == FS.LANDING:
            command = Command(hover=True)
        if self.model == 'nonlinear':
            thrust, torque = self.controller.update(self.state, command, self.control_period, override)
            self.rotor_speeds = rotor_speeds_for_wrench(self.body.params, thrust, torque)
            self._thrust, *tq = wrench_from_rotor_speeds(self.body.params, self.rotor_speeds)
            self._torque = tuple(tq)
        else:
            self._control_linear(command, override)

    def _world_velocity(self):
        if self.model != 'nonlinear':
            return (0.0, 0.0, self._lin_vz())
        return world_velocity(self.state)

    def _thrust_world(self):
        s = self.state
        sf, cf, st, ct = math.sin(s[3]), math.cos(s[3]), math.sin(s[4]), math.cos(s[4])
        sp, cp = math.sin(s[5]), math.cos(s[5])
        T = self._thrust
        return (T * (cf * st * cp + sf * sp), T * (cf * st * sp - sf * cp), T * cf * ct)

    @property
    def _on_ground(self) -> bool:
        return self._altitude() <= 1e-9

    def _step_nonlinear(self):
        force = (0.0, 0.0, 0.0)
        if self.pendulum is not None:
            thrust_world = self._thrust_world()
            force = self.pendulum.force_on_vehicle(thrust_world, self.body.params.mass)
            self.pendulum.step(thrust_world, self.body.params.mass, self.step)
        self._force = force
        s = self.body.step_rk4(self.state, self._thrust, self._torque, self.step, force)
        if s[2] <= 0.0:
            # ground contact: the ground carries the vehicle; it lifts off only under net upward force
            p = self.body.params
            weight = p.weight + (self.pendulum.mass * p.gravity if self.pendulum is not None else 0.0)
            lifting = self._thrust_world()[2] + force[2] > weight
            if lifting and world_velocity(s)[2] > 0.0:
                s[2] = 0.0
            else:
                s = [s[0], s[1], 0.0, 0.0, 0.0, s[5]] + [0.0] * 6
        self.state = s

    # ----- linear plants ----------------------------------------------------------------------
    def _setup_linear(self):
        """Continuous (A, B_u, B_d) of the chosen linear plant and its ZOH discretisation."""
        if self.model == 'nonlinear':
            return
        p = self.nominal
        dm = self.payload_mass
        g = p.gravity
        if self.model == 'double_integrator':
            total = p.mass + dm
            b = 8.0 * p.thrust_coefficient * hover_rotor_speed(p) / total  # (3.86) with m + Δm
            A = np.array([[0.0, 1.0], [0.0, 0.0]])
            Bu = np.array([[0.0], [b]])
            Bd = np.array([[0.0], [-g * dm / total]])
            C = np.array([[1.0, 0.0]])
            Cv = np.array([[0.0, 1.0]])
            Dv = 0.0
        else:
            kg = plants.NOMINAL_KG
            disturbance = -plants.NOMINAL_TAU * g * dm / (p.mass * kg)
            if self.model == 'first_order':
                sys = plants.first_order_delay()
                disturbance *= kg  # K = 1: same steady sink rate
            elif self.model == 'reduced2':
                sys = plants.reduced_second_order()
            else:
                sys = plants.arx2(dt=0)
            ss = plants.control.ss(sys)
            A, Bu, C, D = (np.asarray(x, float) for x in (ss.A, ss.B, ss.C, ss.D))
            Bd = Bu * disturbance
            Cv = C @ A
            Dv = float((C @ Bu)[0, 0])
        n = A.shape[0]
        M = np.zeros((n + 2, n + 2))
        M[:n, :n], M[:n, n : n + 1], M[:n, n + 1 : n + 2] = A, Bu, Bd
        E = scipy.linalg.expm(M * self.step)
        self._lin = dict(Ad=E[:n, :n], Bu=E[:n, n], Bd=E[:n, n + 1], C=C[0], Cv=Cv[0], Dv=Dv)
        self._lin_dv_d = float((C @ Bd)[0, 0]) if self.model != 'double_integrator' else 0.0
        if not hasattr(self, '_x') or self._x.shape != (n,):
            self._x = np.zeros(n)

    def _lin_z(self) -> float:
        if self._fall is not None:
            return self._fall[0]
        return float(self._lin['C'] @ self._x)

    def _lin_vz(self) -> float:
        if self._fall is not None:
            return self._fall[1]
        if self.model == 'double_integrator':
            return float(self._x[1])
        if self.flight_state in (FS.LANDED, FS.EMERGENCY) and self._lin_z() <= 1e-9:
            return 0.0
        return float(self._lin['Cv'] @ self._x + self._lin['Dv'] * self._lin_input + self._lin_dv_d)

    def _control_linear(self, command: Command, override):
        c = self.controller
        z = self._lin_z()
        if command.hover:
            if c.hold is None or c.hold[2] is None:
                c.hold = (0.0, 0.0, z)
            vz_ref = max(-c.control_vz_max, min(c.control_vz_max, c.gains.altitude_hold_gain * (c.hold[2] - z)))
            yaw_rate = 0.0
        else:
            c.hold = None
            vz_ref = max(-c.control_vz_max, min(c.control_vz_max, command.vertical_speed))
            yaw_rate = max(-c.control_yaw, min(c.control_yaw, command.yaw_rate))
        if override is not None:
            vz_ref = override
        self._yaw_lin = wrap_angle(self._yaw_lin + yaw_rate * self.control_period)
        if self.model == 'double_integrator':
            b = plants.double_integrator_gain(self.nominal)
            dw = (c.gains.vz_gain * vz_ref - self._x[1]) / (c.gains.vz_time_constant * b)
            lim = plants.ROTOR_SPEED_CHANGE_LIMIT
            self._lin_input = max(-lim, min(lim, dw))
            w = hover_rotor_speed(self.nominal) + self._lin_input
        else:
            self._lin_input = vz_ref
            w = hover_rotor_speed(self.nominal)
        self.rotor_speeds = (w, w, w, w)

    def _step_linear(self):
        L = self._lin
        if self.flight_state in (FS.LANDED, FS.EMERGENCY):
            # motors off: the linear models do not cover it; fall ballistically to the ground
            if self._fall is None:
                if self._lin_z() <= 1e-9:
                    self._x[:] = 0.0
                    return
                self._fall = [self._lin_z(), self._lin_vz()]
            z, vz = self._fall
            vz -= self.nominal.gravity * self.step
            z += vz * self.step
            self._fall = [z, vz] if z > 0.0 else None
            if self._fall is None:
                self._x[:] = 0.0
            return
        if self._fall is not None:
            # motors back on in the air: restart the linear model at the current altitude
            self._x = L['C'] * (self._fall[0] / float(L['C'] @ L['C']))
            self._fall = None
        self._x = L['Ad'] @ self._x + L['Bu'] * self._lin_input + L['Bd']
        if self._lin_z() < 0.0:
            self._x[:] = 0.0

    # ----- observation ------------------------------------------------------------------------
    def _true_vector(self) -> np.ndarray:
        g = self.nominal.gravity
        if self.model == 'nonlinear':
            s = self.state
            vel = self._world_velocity()
            m = self.body.params.mass
            if self._on_ground and self.flight_state in (FS.LANDED, FS.EMERGENCY):
                sf, cf, st, ct = math.sin(s[3]), math.cos(s[3]), math.sin(s[4]), math.cos(s[4])
                acc = (-st * -g, sf * ct * g, cf * ct * g)
            else:
                # specific force: (thrust + external force) / m in the body frame
                f = self._force
                sf, cf, st, ct = math.sin(s[3]), math.cos(s[3]), math.sin(s[4]), math.cos(s[4])
                sp, cp = math.sin(s[5]), math.cos(s[5])
                fb = (
                    ct * cp * f[0] + ct * sp * f[1] - st * f[2],
                    (sf * st * cp - cf * sp) * f[0] + (sf * st * sp + cf * cp) * f[1] + sf * ct * f[2],
                    (cf * st * cp + sf * sp) * f[0] + (cf * st * sp - sf * cp) * f[1] + cf * ct * f[2],
                )
                acc = (fb[0] / m, fb[1] / m, (self._thrust + fb[2]) / m)
            vec = [s[0], s[1], s[2], *vel, s[6], s[7], s[8], s[3], s[4], s[5], s[9], s[10], s[11], *acc]
        else:
            z, vz = self._lin_z(), self._lin_vz()
            hx, hy = 0.0, 0.0
            on_ground = self._on_ground and self.flight_state in (FS.LANDED, FS.EMERGENCY)
            az = g if on_ground else g + self._lin_accel()
            vec = [hx, hy, z, 0.0, 0.0, vz, 0.0, 0.0, vz, 0.0, 0.0, self._yaw_lin, 0.0, 0.0, 0.0, 0.0, 0.0, az]
        vec.append(vec[2])
        vec.append(0.0)
        return np.array(vec)

    def _lin_accel(self) -> float:
        if self.model == 'double_integrator':
            total = self.nominal.mass + self.payload_mass
            b = 8.0 * self.nominal.thrust_coefficient * hover_rotor_speed(self.nominal) / total
            return b * self._lin_input - self.nominal.gravity * self.payload_mass / total
        x = self._x
        if self.model == 'reduced2' or self.model == 'arx2':
            L = self._lin
            # ż = Cv x + Dv u, z̈ ≈ numerical via the continuous model is not stored; use finite
            # difference of one step of the discrete model instead
            x1 = L['Ad'] @ x + L['Bu'] * self._lin_input + L['Bd']
            v0 = L['Cv'] @ x + L['Dv'] * self._lin_input + self._lin_dv_d
            v1 = L['Cv'] @ x1 + L['Dv'] * self._lin_input + self._lin_dv_d
            return float(v1 - v0) / self.step
        return 0.0

    def _push_sensor(self):
        vec = self._true_vector()
        if self.noise_std > 0.0:
            self._noise = float(self.rng.normal(0.0, self.noise_std))
        vec[18] = max(0.0, vec[18]) + self._noise
        self._sensor.push(self.time, vec)

    def observation(self) -> DroneObservation:
        v = self._sensor.sample(self.time)
        if v is None:
            v = self._true_vector()
        return DroneObservation(
            time=self.time,
            position=tuple(v[0:3]),
            velocity=tuple(v[3:6]),
            body_velocity=tuple(v[6:9]),
            euler=tuple(v[9:12]),
            angular_velocity=tuple(v[12:15]),
            linear_acceleration=tuple(v[15:18]),
            sonar_altitude=float(v[18]),
            battery_percent=self.battery_percent,
            rotor_speeds=tuple(self.rotor_speeds),
            flight_state=self.flight_state,
            payload_mass=self.payload_mass + (self.pendulum.mass if self.pendulum else 0.0),
        )

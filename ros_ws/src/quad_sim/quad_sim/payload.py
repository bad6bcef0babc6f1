"""Payload events: rigidly attached mass steps and a mass hanging on a rope (§5.6.2).

* :class:`PayloadSchedule` — (time, total payload mass) steps, e.g. from the node's flat
  ``payload_schedule`` parameter [t0, kg0, t1, kg1, ...].
* :class:`HangingPayload` — Case 2: a point mass m_p on a taut massless rope of length L hooked
  at the vehicle's centre of gravity, a spherical pendulum coupled to the vehicle. With
  r = p_p - p_v (world frame) and rope tension λ ≥ 0 along r̂:

      m   a_v = F + m g⃗ + λ r̂            (F: rotor thrust in the world frame)
      m_p a_p =     m_p g⃗ - λ r̂
      r·r̈ + ṙ·ṙ = 0   ⇒   λ = (ṙ·ṙ - r·F/m + Baumgarte terms) / (L (1/m + 1/m_p))

  A slack rope (λ < 0) transmits no force. Hook torques are neglected (hook at the CoG).
"""

from __future__ import annotations

import math
from dataclasses import dataclass


class PayloadSchedule:
    """Steps of the total attached payload mass [kg] at given simulated times [s]."""

    def __init__(self, events=()):
        events = [(float(t), float(kg)) for t, kg in events]
        for t, kg in events:
            if not (math.isfinite(t) and math.isfinite(kg) and kg >= 0):
                raise ValueError(f'payload event ({t}, {kg}): need finite time and mass >= 0')
        self.events = sorted(events)

    @classmethod
    def from_flat(cls, flat) -> 'PayloadSchedule':
        flat = list(flat)
        if len(flat) % 2:
            raise ValueError('payload_schedule must be a flat list [t0, kg0, t1, kg1, ...] of even length')
        return cls(zip(flat[0::2], flat[1::2]))

    def due(self, t: float):
        """Pop and return the events with time <= t, in order."""
        out = []
        while self.events and self.events[0][0] <= t + 1e-12:
            out.append(self.events.pop(0))
        return out


@dataclass
class HangingPayload:
    mass: float = 0.1  # kg (Case 2: 100 g)
    length: float = 0.45  # m  (Case 2: about 45 cm of rope)
    damping: float = 0.0  # 1/s, relative velocity damping of the swing (air drag), optional
    baumgarte: float = 20.0  # 1/s, constraint stabilisation

    def __post_init__(self):
        if not (self.mass > 0 and self.length > 0):
            raise ValueError('hanging payload needs mass > 0 and length > 0')
        self.r = [0.0, 0.0, -self.length]  # hanging straight down
        self.rdot = [0.0, 0.0, 0.0]

    def deflect(self, angle_x: float = 0.0, angle_y: float = 0.0):
        """Start swinging: deflect the rope by small angles about the world y and x axes."""
        L = self.length
        sx, sy = math.sin(angle_x), math.sin(angle_y)
        self.r = [L * sx, L * sy, -L * math.sqrt(max(0.0, 1.0 - sx * sx - sy * sy))]
        self.rdot = [0.0, 0.0, 0.0]

    def tension(self, r, rdot, thrust_world, vehicle_mass):
        L, mp, m = self.length, self.mass, vehicle_mass
        rr = r[0] * r[0] + r[1] * r[1] + r[2] * r[2]
        rv = r[0] * rdot[0] + r[1] * rdot[1] + r[2] * rdot[2]
        vv = rdot[0] * rdot[0] + rdot[1] * rdot[1] + rdot[2] * rdot[2]
        rf = (r[0] * thrust_world[0] + r[1] * thrust_world[1] + r[2] * thrust_world[2]) / m
        a = self.baumgarte
        # r·r̈ = -ṙ·ṙ - 2a r·ṙ - a²(r·r - L²)/2 (stabilised constraint)
        target = -vv - 2.0 * a * rv - 0.5 * a * a * (rr - L * L)
        norm = math.sqrt(rr)
        lam = (-rf - target) / (norm * (1.0 / m + 1.0 / mp))
        return max(0.0, lam), norm

    def _derivative(self, r, rdot, thrust_world, m):
        lam, norm = self.tension(r, rdot, thrust_world, m)
        k = lam * (1.0 / m + 1.0 / self.mass) / norm
        c = self.damping
        acc = [-thrust_world[i] / m - k * r[i] - c * rdot[i] for i in range(3)]
        return rdot, acc

    def force_on_vehicle(self, thrust_world, vehicle_mass):
        """World-frame rope force on the vehicle [N] for the current swing state."""
        lam, norm = self.tension(self.r, self.rdot, thrust_world, vehicle_mass)
        return tuple(lam * x / norm for x in self.r)

    def step(self, thrust_world, vehicle_mass, dt):
        """Advance the relative swing (RK4, thrust held over the step)."""
        r0, v0 = self.r, self.rdot
        f = self._derivative
        k1r, k1v = f(r0, v0, thrust_world, vehicle_mass)
        r1 = [r0[i] + 0.5 * dt * k1r[i] for i in range(3)]
        v1 = [v0[i] + 0.5 * dt * k1v[i] for i in range(3)]
        k2r, k2v = f(r1, v1, thrust_world, vehicle_mass)
        r2 = [r0[i] + 0.5 * dt * k2r[i] for i in range(3)]
        v2 = [v0[i] + 0.5 * dt * k2v[i] for i in range(3)]
        k3r, k3v = f(r2, v2, thrust_world, vehicle_mass)
        r3 = [r0[i] + dt * k3r[i] for i in range(3)]
        v3 = [v0[i] + dt * k3v[i] for i in range(3)]
        k4r, k4v = f(r3, v3, thrust_world, vehicle_mass)
        h6 = dt / 6.0
        self.r = [r0[i] + h6 * (k1r[i] + 2 * k2r[i] + 2 * k3r[i] + k4r[i]) for i in range(3)]
        self.rdot = [v0[i] + h6 * (k1v[i] + 2 * k2v[i] + 2 * k3v[i] + k4v[i]) for i in range(3)]

    @property
    def swing_angle(self) -> float:
        """Angle of the rope from the downward vertical [rad]."""
        x, y, z = self.r
        return math.atan2(math.hypot(x, y), -z)

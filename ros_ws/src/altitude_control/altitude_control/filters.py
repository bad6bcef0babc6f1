"""Discrete second-order filters used inside the controllers (scalar, allocation-free).

Every continuous filter of the dissertation's Simulink diagrams is realised here at the
controller's sample time ``Ts`` by the bilinear (Tustin) transform
(``scipy.signal.bilinear``), which keeps a stable continuous filter stable at any ``Ts`` —
the high-pass filter's poles at −ω_f (ω_f = 38…100 rad/s) lie beyond the Nyquist frequency
π/Ts = 48 rad/s of the AR.Drone's 0.065 s loop, where an explicit fixed-step integration of the
continuous filter (the dissertation's Simulink ``ode8`` at a fixed step) loses stability; see
:func:`high_pass_filter`.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import signal


class Biquad:
    """``(b0 s² + b1 s + b2) / (s² + a1 s + a2)`` (or lower order), Tustin-discretised at ``Ts``.

    Direct form II transposed; :meth:`reset` puts it at the steady state of a constant input.
    """

    def __init__(self, num, den, sample_time: float):
        if not (sample_time > 0 and math.isfinite(sample_time)):
            raise ValueError(f'sample time must be positive, got {sample_time}')
        num = np.atleast_1d(np.asarray(num, dtype=float))
        den = np.atleast_1d(np.asarray(den, dtype=float))
        if len(den) > 3 or len(num) > len(den) or den[0] == 0:
            raise ValueError('a proper filter of at most second order is required')
        self.num, self.den, self.sample_time = num, den, float(sample_time)
        b, a = signal.bilinear(num, den, fs=1.0 / sample_time)
        # b and a have len(den) coefficients of z^0, z^-1, ...; a lower order pads with zeros.
        b = np.concatenate([b, np.zeros(3 - len(b))])
        a = np.concatenate([a, np.zeros(3 - len(a))])
        self.b0, self.b1, self.b2 = (float(v / a[0]) for v in b)
        self.a1, self.a2 = float(a[1] / a[0]), float(a[2] / a[0])
        self.dc_gain = float(num[-1] / den[-1]) if den[-1] != 0 else math.inf
        self.z1 = self.z2 = 0.0
        self.output = 0.0

    def reset(self, value: float = 0.0) -> None:
        """Steady state for the constant input ``value`` (output = dc gain · value)."""
        if math.isinf(self.dc_gain):
            raise ValueError('a filter with a pole at s = 0 has no steady state')
        y = self.dc_gain * value
        self.z2 = self.b2 * value - self.a2 * y
        self.z1 = self.b1 * value - self.a1 * y + self.z2
        self.output = y

    def __call__(self, x: float) -> float:
        y = self.b0 * x + self.z1
        self.z1 = self.b1 * x - self.a1 * y + self.z2
        self.z2 = self.b2 * x - self.a2 * y
        self.output = y
        return y


def high_pass_filter(natural_frequency: float, damping: float, sample_time: float) -> Biquad:
    """The velocity-channel high-pass filter of §5.2.1.4 / §5.4:

        H(s) = ω_f² s / (s² + 2 ξ_f ω_f s + ω_f²)

    — a derivative ``s`` rolled off by a second-order low-pass with damping ξ_f and natural
    frequency ω_f (poles at −ω_f repeated for ξ_f = 1, as in §7.4.1). Applied to the measured
    altitude it is the velocity estimate v̂ of the PV/PD feedback: it passes the high-frequency
    (changing) part of the altitude with the gain of a derivative and blocks its constant part.
    ``H(0) = 0`` and ``H(s) → s`` for ω ≪ ω_f.
    """
    if not (natural_frequency > 0 and damping > 0):
        raise ValueError('filter natural frequency and damping must be positive')
    w, z = float(natural_frequency), float(damping)
    return Biquad([w * w, 0.0], [1.0, 2.0 * z * w, w * w], sample_time)


def reference_model(natural_frequency: float, damping: float, sample_time: float) -> Biquad:
    """The MRAC reference model (3.98) ``G_m = a_0m / (s² + a_1m s + a_0m)``, a_0m = ω_n², a_1m = 2ξω_n."""
    if not (natural_frequency > 0 and damping > 0):
        raise ValueError('reference-model natural frequency and damping must be positive')
    a0, a1 = natural_frequency**2, 2.0 * damping * natural_frequency
    return Biquad([a0], [1.0, a1, a0], sample_time)


def sensitivity_filter(natural_frequency: float, damping: float, sample_time: float) -> Biquad:
    """The MIT-rule sensitivity filter of (3.105): ``(a_1m s + a_0m) / (s² + a_1m s + a_0m)``."""
    a0, a1 = natural_frequency**2, 2.0 * damping * natural_frequency
    return Biquad([a1, a0], [1.0, a1, a0], sample_time)

"""The dissertation's reported values that the analysis tools compare against: one module.

Every value is as printed in the dissertation (S. K. Armah, *Adaptive Control for Autonomous
Navigation of Mobile Robots Considering Time Delay and Uncertainty*, PhD dissertation, North
Carolina A&T State University, 2015), keyed by where it is printed. ``altitude_analyze``'s
subcommands (their ``dissertation`` fields) and ``altitude_analyze report`` (the verdict table)
both read them from here, so a value is written once.
"""

from __future__ import annotations

#: §7.3.2, (2.15) and (3.110): the measured step response (M_o = 2.3 %, t_p = 3.055 s at
#: K_P = 1.31), its damping, natural frequency, dominant root pair and the delay the
#: dissertation solved for (fsolve from 0.2 s).
LAMBERT_MEASUREMENT = {'overshoot_percent': 2.3, 'peak_time': 3.055, 'kp': 1.31}
LAMBERT = {'zeta': 0.7684, 'omega_n': 1.6069, 'delay': 0.374}
LAMBERT_DOMINANT_ROOTS = (-1.2347, 1.0284)  # -1.2347 ± 1.0284j

#: Table 7.9: the experimental delay 5.6646 T_s = 0.368 s and the simulated peak time there.
EXPERIMENTAL_DELAY = {'delay': 0.368, 'delay_samples': 5.6646, 'table_7_9_peak_time': 2.080}
#: Table 7.9 rows: (T_d in samples K, M_o %, t_p s).
TABLE_7_9 = (
    (4.0, 0.000, 6.955),
    (5.0, 0.419, 2.340),
    (5.6, 2.067, 2.080),
    (5.664, 2.298, 2.080),
    (5.6646, 2.300, 2.080),
    (5.7, 2.429, 2.080),
)

#: Table 7.11: rightmost root of the PV loop K_P = 2, T_d = 0.37 s, per K_v: (Re s, Im s).
TABLE_7_11_KP = 2.0
TABLE_7_11_TD = 0.37
TABLE_7_11 = {0.0: (-1.42, 3.07), 0.1: (-1.98, 3.25), 0.3: (-3.25, 24.75), 0.5: (-1.84, 6.98), 0.7: (-0.89, 7.47)}

#: §5.5.1 / §7.6.1: real stability radius r_R, the frequency ω* [rad/s] of the critical point and
#: γ*, per (preset, perturbed matrices).
STABILITY_RADII = {
    ('first-order', 'AB'): (0.8755, 2.8535, 0.0001),
    ('first-order', 'B'): (0.8755, 2.8535, 0.0001),
    ('second-order', 'A'): (0.7769, 17.3099, 0.9304),
    ('second-order', 'B'): (0.7769, 17.3099, 0.9415),
    ('second-order', 'AB'): (0.5494, 17.3918, 0.9421),
}

#: §7.7.2.1 / §7.7.2.3, Case 1: the largest payload [kg] each controller held at 1 m (a "held"
#: judgement: the oscillation about 1 m became obvious above it), attached before the take-off or
#: added in flight.
PAYLOAD_LIMITS = {
    'pv': {'attached': 0.120, 'instantaneous': 0.125},
    'pv_mrac': {'attached': 0.130, 'instantaneous': 0.135},
}
#: §7.7.2.2, Case 2: both controllers rose to and held 1 m with the 100 g hanging mass.
PAYLOAD_HANGING = {'pv': True, 'pv_mrac': True}


def table_7_11_root(kv: float) -> complex | None:
    """Table 7.11's rightmost root for ``kv`` (None if the table has no such row)."""
    row = TABLE_7_11.get(kv)
    return None if row is None else complex(*row)

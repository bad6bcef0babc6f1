"""PD altitude step responses of the nonlinear model vs. Tables 7.1 and 7.2 (z* = 4 m, 8 s).

The dissertation's Simulink model is z down, so its gains are negative; here (z up) the same
controller has K_P = -K_P(dissertation). The PD (3.63) acts on the average rotor speed with the
hover speed ω_o as feed-forward (3.64), see ``altitude_pd_rotor_speed``; 12-state model, RK4 at
1 ms, rotor speeds saturated at [0, 450] rad/s, dissertation_sim preset.

Table 7.1 (K_d/K_p = 1.0)         dissertation                 this model
  K_p     Mo %   ts s   tr s     Mo %    ts s   tr s
 -200.0   0.0000 3.3914 1.8278   0.000   3.75   2.03
 -150.0   0.0724 2.9407 1.7048   0.000   3.64   1.97
 -100.0   2.9775 4.0636 1.5818   0.000   3.41   1.85
  -80.0   6.0702 4.6391 1.5520   0.000   3.22   1.77

Table 7.2 (K_p = -100)
 K_d/K_p  Mo %    ts s   tr s     Mo %    ts s   tr s
  0.9     5.8473 4.2467 1.4405   0.000   2.93   1.59
  0.8     9.6776 4.2262 1.3252   0.000   2.38   1.33
  0.6    20.3730 5.8530 1.1580   3.40    2.37   0.89
  0.5    27.3765 7.2984 1.0993  10.01    2.47   0.75

Trends reproduced: rise time falls as K_p rises towards zero (Table 7.1) and as K_d/K_p falls
(Table 7.2); overshoot grows as K_d/K_p falls and never falls as K_p rises. The dissertation's
responses are less damped than this model at the same gains (about ζ_diss ≈ ζ_here / 1.7), so
the overshoot of Table 7.1 stays zero here; its trend is asserted as non-decreasing.
"""

import control
import pytest

from quad_sim.flight_controller import altitude_pd_step_response
from quad_sim.quadrotor import PRESETS


def _metrics(kp_dissertation, ratio):
    t, z = altitude_pd_step_response(PRESETS['dissertation_sim'], -kp_dissertation, ratio, z_ref=4.0,
                                     duration=8.0)
    info = control.step_info(z, T=t, yfinal=4.0)
    return info['Overshoot'], info['RiseTime'], abs(z[-1] - 4.0)


@pytest.fixture(scope='module')
def table_7_1():
    return [_metrics(kp, 1.0) for kp in (-200.0, -150.0, -100.0, -80.0)]


@pytest.fixture(scope='module')
def table_7_2():
    return [_metrics(-100.0, r) for r in (0.9, 0.8, 0.6, 0.5)]


def test_table_7_1_trend_raising_kp(table_7_1):
    overshoot = [m[0] for m in table_7_1]
    rise = [m[1] for m in table_7_1]
    assert all(b >= a - 1e-9 for a, b in zip(overshoot, overshoot[1:]))
    assert all(b < a for a, b in zip(rise, rise[1:]))
    assert 1.5 < rise[-1] < rise[0] < 2.3       # dissertation: 1.55 … 1.83 s
    assert all(m[2] < 0.01 for m in table_7_1)  # steady-state error (dissertation: < 0.0031 m)


def test_table_7_2_trend_lowering_kd_over_kp(table_7_2):
    overshoot = [m[0] for m in table_7_2]
    rise = [m[1] for m in table_7_2]
    assert all(b >= a - 1e-9 for a, b in zip(overshoot, overshoot[1:]))
    assert overshoot[-1] > overshoot[-2] > 1.0  # clearly underdamped at 0.6 and 0.5
    assert all(b < a for a, b in zip(rise, rise[1:]))
    assert 0.6 < rise[-1] < 1.2                 # dissertation: 1.10 s at K_d/K_p = 0.5


def test_thrust_domain_pd_is_overdamped_at_these_gains():
    """(3.63) read literally (thrust in N) with |K_P| = 100, K_D/K_P = 0.5 on 1.5 kg: ζ ≈ 2, no overshoot."""
    t, z = altitude_pd_step_response(PRESETS['dissertation_sim'], 100.0, 0.5, domain='thrust')
    info = control.step_info(z, T=t, yfinal=4.0)
    assert info['Overshoot'] == 0.0
    assert info['RiseTime'] > 1.0

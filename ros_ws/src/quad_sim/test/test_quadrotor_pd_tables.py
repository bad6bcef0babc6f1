"""PD altitude step responses of the nonlinear model vs. Tables 7.1 and 7.2 (z* = 4 m, 8 s).

How the tables were produced (reconstructed; it reproduces every printed figure of both tables,
48 numbers, to the printed digits):

* Controller (3.63)/(3.64) as wired in the Simulink altitude loop of [39], on which §5.1 says the
  models were built: ``w0 + K_P ((z* - z) - (K_D/K_P) ż)`` with w0 = ω_o = sqrt(m g / 4 a) the
  hover rotor speed, i.e. the PD output is a change of the average rotor speed [rad/s] (the
  tables list exactly that toolbox's two gains, P_z and D_z = K_D/K_P). z down, K_P < 0,
  z* = 4 m; derivative on the measured vertical speed, unfiltered, continuous time.
* Vehicle: the default quadrotor of [39]'s toolbox (M = 4 kg, b = C_T ρ π r⁴ = 1.3234e-5 N s²),
  which sl_quadrotor's InitFcn loads on every run - not the 1.5 kg / a = 4.3248e-5 printed in the
  dissertation's list of physical constants.
* Rotor speeds clamped to [700, 1000] rad/s by that toolbox's control mixer (ω_o = 861 rad/s);
  every row saturates at the start (|K_P|·4 m ≥ 320 rad/s).
* Start on the ground at rest, 8 s, altitude logged every 0.05 s; metrics as MATLAB's
  ``stepinfo(z, t, 4)``: overshoot (peak - 4)/4, rise time 10-90 % and 2 % settling time, both
  linearly interpolated between the logged samples; absolute steady-state error |z(8 s) - 4|.

Readings tried (vertical axis of the model, 1 ms output; max |ΔMo| / max |Δtr| over the 8 rows):
  PD as Δω on the printed 1.5 kg constants, rotors in [0, 450]   17.4 %  / 0.35 s (Mo 0 in 7.1)
  same, no rotor saturation                                       16.8 %  / 0.39 s
  PD as thrust in N (T = m g + PD), 1.5 kg                        27.4 %  / 0.60 s (never overshoots)
  PD in ω² units (T = 4a(ω_o² + PD)), 1.5 kg                      27.4 %  / 20 s (does not reach 4 m)
  PD as Δω, [39]'s 4 kg quadrotor, no saturation                  3.9 %  / 0.19 s
  PD as Δω, 4 kg, mixer [700, 1000], start 0.15 m ([39]'s x0)     0.86 % / 0.07 s
  PD as Δω, 4 kg, mixer [700, 1000], start on the ground          0.0000 % / 0.0000 s  <- this
Why the printed constants cannot work: the small-signal loop is Δz'' = B Δω with
B = 4 sqrt(g a / m) (3.87)-(3.90), so ζ = (K_D/K_P) sqrt(B |K_P|) / 2; B is 0.0673 for the
1.5 kg constants and 0.0228 for [39]'s quadrotor, a factor sqrt(0.0673/0.0228) = 1.72 in ζ.
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from quad_sim.flight_controller import (
    RVC_MIXER_LIMITS,
    RVC_QUADROTOR,
    altitude_pd_step_response,
    table_7_altitude_response,
)
from quad_sim.quadrotor import PRESETS, hover_rotor_speed

# (K_p, K_d/K_p): overshoot %, settling s, rise s, peak m, peak time s, |steady-state error| m
TABLE_7_1 = {
    (-200.0, 1.0): (0.0000, 3.3914, 1.8278, 3.9999, 8.0000, 0.000086),
    (-150.0, 1.0): (0.0724, 2.9407, 1.7048, 4.0029, 4.5500, 0.000007),
    (-100.0, 1.0): (2.9775, 4.0636, 1.5818, 4.1191, 3.3500, 0.000751),
    (-80.0, 1.0): (6.0702, 4.6391, 1.5520, 4.2428, 3.3000, 0.003100),
}
TABLE_7_2 = {
    (-100.0, 0.9): (5.8473, 4.2467, 1.4405, 4.2339, 3.0500, 0.000016),
    (-100.0, 0.8): (9.6776, 4.2262, 1.3252, 4.3871, 2.8500, 0.003200),
    (-100.0, 0.6): (20.3730, 5.8530, 1.1580, 4.8149, 2.6500, 0.021600),
    (-100.0, 0.5): (27.3765, 7.2984, 1.0993, 5.0951, 2.6000, 0.036100),
}
TABLES = {**TABLE_7_1, **TABLE_7_2}

# The same metrics for the dissertation's printed constants (dissertation_sim preset: 1.5 kg,
# a = 4.3248e-5, rotors in [0, 450] rad/s), everything else as above: the best the text's own
# numbers give. (overshoot %, rise s)
PRINTED_CONSTANTS = {
    (-200.0, 1.0): (0.0000, 2.0290),
    (-150.0, 1.0): (0.0000, 1.9712),
    (-100.0, 1.0): (0.0000, 1.8542),
    (-80.0, 1.0): (0.0000, 1.7682),
    (-100.0, 0.9): (0.0000, 1.5944),
    (-100.0, 0.8): (0.0000, 1.3317),
    (-100.0, 0.6): (3.3947, 0.8962),
    (-100.0, 0.5): (9.9827, 0.7554),
}

HALF_DIGIT = 6e-5  # half a unit of the tables' fourth decimal, plus rounding slack


def stepinfo(t, z, final=4.0, settle=0.02):
    """MATLAB ``stepinfo(z, t, final)`` for a response from 0: the interpolated metrics of the tables.

    (python-control's ``step_info`` snaps rise and settling times to samples, which at the
    tables' 0.05 s logging is too coarse to compare four decimals.)
    """
    i = int(np.argmax(z))

    def crossing(level):
        k = int(np.argmax(z >= level))
        return t[k - 1] + (level - z[k - 1]) * (t[k] - t[k - 1]) / (z[k] - z[k - 1])

    err, band = np.abs(z - final), settle * abs(final)
    k = int(np.nonzero(err > band)[0][-1])
    settling = t[k] + (err[k] - band) * (t[k + 1] - t[k]) / (err[k] - err[k + 1])
    return (
        max(0.0, (z[i] - final) / final * 100.0),
        settling,
        crossing(0.9 * final) - crossing(0.1 * final),
        z[i],
        t[i],
        abs(z[-1] - final),
    )


@pytest.fixture(scope='module')
def responses():
    return {row: table_7_altitude_response(*row) for row in TABLES}


@pytest.mark.parametrize('row', list(TABLES), ids=[f'Kp{k:g}_ratio{r:g}' for k, r in TABLES])
def test_reproduces_tables_7_1_and_7_2_row(responses, row):
    t, z = responses[row]
    assert t[1] - t[0] == pytest.approx(0.05) and t[-1] == pytest.approx(8.0)
    overshoot, settling, rise, peak, peak_time, sse = stepinfo(t, z)
    mo_d, ts_d, tr_d, pk_d, tp_d, sse_d = TABLES[row]
    assert overshoot == pytest.approx(mo_d, abs=HALF_DIGIT)
    assert settling == pytest.approx(ts_d, abs=HALF_DIGIT)
    assert rise == pytest.approx(tr_d, abs=HALF_DIGIT)
    assert peak == pytest.approx(pk_d, abs=HALF_DIGIT)
    assert peak_time == pytest.approx(tp_d, abs=1e-9)
    assert sse == pytest.approx(sse_d, abs=5e-5)  # printed with 2-3 significant digits


def test_independent_integration_of_the_vertical_axis(responses):
    """scipy's adaptive RK45 on z'' = 4 b ω²/M - g, ω = clamp(ω_o + PD) agrees with the 12-state RK4."""
    p = RVC_QUADROTOR
    w0 = hover_rotor_speed(p)
    low, high = RVC_MIXER_LIMITS
    for (kp_d, ratio), (t, z) in responses.items():
        kp = -kp_d

        def rhs(_, x, kp=kp, ratio=ratio):
            w = min(max(w0 + kp * ((4.0 - x[0]) - ratio * x[1]), low), high)
            return [x[1], 4.0 * p.thrust_coefficient * w * w / p.mass - p.gravity]

        ref = solve_ivp(rhs, (0.0, 8.0), [0.0, 0.0], t_eval=t, rtol=1e-10, atol=1e-12, max_step=0.005)
        assert np.max(np.abs(ref.y[0] - z)) < 2e-5


@pytest.mark.parametrize(
    'params, limits',
    [(RVC_QUADROTOR, RVC_MIXER_LIMITS), (PRESETS['dissertation_sim'], None)],
    ids=['rvc_4kg', 'printed_1.5kg'],
)
def test_small_step_overshoot_matches_linearised_damping(params, limits):
    """Unsaturated 1 cm step: overshoot = exp(-πζ/√(1-ζ²)) with the linearised (3.87)-(3.90) loop.

    ζ = (K_D/K_P)·sqrt(B |K_P|)/2, B = 4 sqrt(g a/m): the damping the simulated tables rest on.
    """
    b = 4.0 * math.sqrt(params.gravity * params.thrust_coefficient / params.mass)
    for kp, ratio in ((100.0, 0.5), (100.0, 0.6), (80.0, 1.0)):
        zeta = ratio * math.sqrt(b * kp) / 2.0
        expected = 100.0 * math.exp(-math.pi * zeta / math.sqrt(1.0 - zeta**2)) if zeta < 1.0 else 0.0
        t, z = altitude_pd_step_response(
            params, kp, ratio, z_ref=0.01, duration=6.0, control_period=0.0, mixer_limits=limits
        )
        assert max(0.0, (z.max() - 0.01) / 0.01 * 100.0) == pytest.approx(expected, abs=0.02)


def test_printed_constants_do_not_reproduce_the_tables():
    """The dissertation's 1.5 kg constants: ζ is 1.72 times too high, Table 7.1 never overshoots."""
    for row, (mo, tr) in PRINTED_CONSTANTS.items():
        kp_d, ratio = row
        t, z = altitude_pd_step_response(
            PRESETS['dissertation_sim'], -kp_d, ratio, control_period=0.0, output_period=0.05
        )
        overshoot, _, rise, *_ = stepinfo(t, z)
        assert overshoot == pytest.approx(mo, abs=2e-3)
        assert rise == pytest.approx(tr, abs=2e-3)
        assert abs(overshoot - TABLES[row][0]) > 2.0 or abs(rise - TABLES[row][2]) > 0.1


def test_thrust_domain_pd_is_overdamped_at_these_gains():
    """(3.63) read literally (thrust in N), |K_P| = 100, K_D/K_P = 0.5 on 1.5 kg: ζ ≈ 2, no overshoot."""
    t, z = altitude_pd_step_response(PRESETS['dissertation_sim'], 100.0, 0.5, domain='thrust')
    assert z.max() <= 4.0 + 1e-6
    assert stepinfo(t, z)[2] > 1.0


def test_step_response_rejects_bad_options():
    p = PRESETS['dissertation_sim']
    with pytest.raises(ValueError):
        altitude_pd_step_response(p, 100.0, 1.0, domain='omega_squared')
    with pytest.raises(ValueError):
        altitude_pd_step_response(p, 100.0, 1.0, mixer_limits=(1000.0, 700.0))
    with pytest.raises(ValueError):
        altitude_pd_step_response(p, 100.0, 1.0, output_period=0.0505)

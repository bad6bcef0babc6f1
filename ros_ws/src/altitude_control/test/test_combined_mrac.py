"""PV-MRAC and PD-MRAC are their fixed-gain law plus the MIT-rule MRAC, with their own defaults."""

import math

import pytest
from altitude_control import controllers as c
from altitude_control.node_defaults import DEFAULTS

REFERENCE = {'natural_frequency': 3.64, 'damping': 0.93}


@pytest.mark.parametrize(
    'cls, kind, second',
    [(c.PVMRACController, 'pv_mrac', 'kv'), (c.PDMRACController, 'pd_mrac', 'kd')],
)
def test_combined_laws_take_their_own_node_defaults_and_start_from_theta_zero(cls, kind, second):
    ctl = cls()
    assert ctl.kind == kind
    assert ctl.gains == [DEFAULTS[f'{kind}.kp'], DEFAULTS[f'{kind}.{second}'], DEFAULTS[f'{kind}.gamma']]
    assert ctl.theta == (0.0, 0.0)
    assert cls(theta_initial=(0.4, 0.2)).theta == (0.4, 0.2)  # an explicit θ(0) still wins


def test_the_plain_laws_keep_theirs():
    assert c.MRACController().gains == [DEFAULTS['mrac.gamma']]
    assert c.MRACController().theta == (DEFAULTS['mrac.theta1_initial'], DEFAULTS['mrac.theta2_initial'])
    assert c.PVController().gains == [DEFAULTS['pv.kp'], DEFAULTS['pv.kv']]
    assert c.PDController().gains == [DEFAULTS['pd.kp'], DEFAULTS['pd.kd']]
    assert c.LQRController(gains=(3.0, 2.0)).gains == [3.0, 2.0]


@pytest.mark.parametrize(
    'combined, fixed, second',
    [(c.PVMRACController, c.PVController, 'kv'), (c.PDMRACController, c.PDController, 'kd')],
)
def test_the_output_is_the_fixed_law_plus_the_mrac_part_at_every_sample(combined, fixed, second):
    """u = K_p e − K_v v + θ1 r − θ2 y (PV-MRAC), u = K_p e + K_d ė + θ1 r − θ2 y (PD-MRAC)."""
    gains = {'kp': 2.0, second: 0.3}
    both = combined(**gains, gamma=0.5, **REFERENCE, output_limit=None)
    alone = fixed(**gains, output_limit=None)
    mrac = c.MRACController(gamma=0.5, **REFERENCE, theta_initial=(0.0, 0.0), output_limit=None)
    for ctl in (both, alone, mrac):
        ctl.reset(0.2, 0.2)
    y = 0.2
    for k in range(80):
        r = 1.0 if k >= 5 else 0.2  # a step after five samples
        u = both.update(y, r)
        assert u == pytest.approx(alone.update(y, r) + mrac.update(y, r), abs=1e-12)
        y += 0.065 * 0.5 * u  # a crude integrator: any measurement sequence will do
    assert both.theta == mrac.theta and both.theta != (0.0, 0.0)
    assert all(math.isfinite(v) for v in (both.signals.theta1, both.signals.model_output))


def test_pd_mrac_reset_resets_the_setpoint_filter_too():
    ctl = c.PDMRACController(kp=2.0, kd=0.3, gamma=0.5)
    ctl.reset(0.0, 0.0)
    for _ in range(20):
        ctl.update(0.0, 1.0)
    ctl.reset(1.5, 1.5)  # at rest at a new setpoint: no derivative kick, no model error
    assert ctl.theta == (0.0, 0.0)
    assert ctl.update(1.5, 1.5) == pytest.approx(0.0, abs=1e-12)

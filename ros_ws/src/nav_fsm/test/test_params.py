"""The navigator's parameters are declared once (NavParams fields); PARAMETER_INFO and the node's
descriptors are derived from that declaration and keep the structure nav_fsm_node builds on."""

import math
from dataclasses import fields

import pytest

from nav_fsm.params import PARAMETER_INFO, NavParams

NON_NUMERIC = ('tracking', 'slow_when_turning')


def test_parameter_info_lists_every_field_in_field_order():
    assert list(PARAMETER_INFO) == [f.name for f in fields(NavParams)]
    assert len(PARAMETER_INFO) == 36


def test_parameter_info_entries_are_description_low_high():
    for name, entry in PARAMETER_INFO.items():
        assert isinstance(entry, tuple) and len(entry) == 3, name
        description, low, high = entry
        assert isinstance(description, str) and description, name
        if name in NON_NUMERIC:
            assert (low, high) == (None, None)
        else:
            assert isinstance(low, float) and isinstance(high, float) and low < high, name
    assert PARAMETER_INFO['heading_tolerance'] == ('goal heading tolerance [rad]', 1e-4, math.pi)
    assert PARAMETER_INFO['gtg_shape'][1:] == (1e-3, 100.0)
    assert PARAMETER_INFO['tracking'][0].startswith('how u_m is tracked')


def test_defaults_lie_in_their_ranges_and_keep_their_values():
    defaults = NavParams().to_dict()
    for name, (_, low, high) in PARAMETER_INFO.items():
        if name not in NON_NUMERIC:
            assert low <= defaults[name] <= high, name
    assert (defaults['cruise_speed'], defaults['heading_kp'], defaults['unsafe_distance']) == (0.3, 5.0, 0.08)
    assert defaults['tracking'] == 'heading_pid' and defaults['slow_when_turning'] is True
    assert [type(f.default) for f in fields(NavParams)].count(float) == 34


@pytest.mark.parametrize('name', [n for n in PARAMETER_INFO if n not in NON_NUMERIC])
def test_each_declared_range_is_enforced(name):
    _, low, high = PARAMETER_INFO[name]
    with pytest.raises(ValueError, match=name):
        NavParams(**{name: high + 1.0})
    with pytest.raises(ValueError, match=name):
        NavParams(**{name: low - 1.0})


def test_node_descriptors_are_built_from_the_declaration():
    from nav_fsm.nodes.nav_fsm_node import GAIN_PARAMETERS

    assert [spec.name for spec in GAIN_PARAMETERS] == list(PARAMETER_INFO)
    for spec in GAIN_PARAMETERS:
        description, low, high = PARAMETER_INFO[spec.name]
        assert spec.description == description
        assert spec.default == getattr(NavParams(), spec.name)
        if spec.name == 'tracking':
            assert spec.choices == ('heading_pid', 'look_ahead')
        elif spec.name != 'slow_when_turning':
            assert (spec.low, spec.high) == (low, high)

"""keywords_from / dataclass_from: options passed on by name, not one keyword line each."""

import argparse
from dataclasses import dataclass, field

import pytest

from robot_common.keywords import dataclass_from, keywords_from


@dataclass
class _Study:
    grid: int
    seed: int = 0
    workers: int | None = None
    axes: list = field(default_factory=list)


def _namespace(argv):
    p = argparse.ArgumentParser()
    p.add_argument('--grid', type=int, default=10)
    p.add_argument('--seed', type=int, default=0)
    p.add_argument('--vary', action='append', default=[])
    p.add_argument('--out')
    return p.parse_args(argv)


def test_keywords_from_takes_the_named_options_only():
    args = _namespace(['--grid', '7', '--seed', '3'])
    assert keywords_from(args, 'grid', 'seed') == {'grid': 7, 'seed': 3}
    assert keywords_from(args) == {}


def test_keywords_from_names_a_missing_option():
    with pytest.raises(AttributeError, match='gird'):
        keywords_from(_namespace([]), 'gird')


def test_dataclass_from_fills_fields_from_options_given_values_and_defaults():
    args = _namespace(['--grid', '7', '--vary', 'kp=1:2', '--out', 'x.csv'])
    study = dataclass_from(_Study, args, axes=['kp'], seed=5)
    # grid from the options, seed and axes as given (over the --seed option), workers by default;
    # --out and --vary are not fields and are not passed
    assert study == _Study(grid=7, seed=5, workers=None, axes=['kp'])


def test_dataclass_from_refuses_unknown_fields_missing_values_and_non_dataclasses():
    with pytest.raises(TypeError, match='_Study has no field nodes'):
        dataclass_from(_Study, _namespace([]), nodes=3)
    with pytest.raises(TypeError, match='grid'):
        dataclass_from(_Study, argparse.Namespace(seed=1))
    with pytest.raises(TypeError, match='not a dataclass'):
        dataclass_from(argparse.Namespace, _namespace([]))

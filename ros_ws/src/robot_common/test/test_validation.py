"""The shared check of named numeric settings: finite, in range, one line naming the setting."""

import math

import numpy as np
import pytest

from robot_common.validation import require_number, require_numbers


def test_accepted_values_come_back_as_floats():
    assert require_number('step', 1, 0.0, low_open=True) == 1.0
    assert isinstance(require_number('gain', np.float32(0.5)), float)
    assert require_numbers({'a': 0, 'b': 2.5}, 0.0, 10.0) == [0.0, 2.5]
    assert require_number('delay', 10.0, 0.0, 10.0) == 10.0  # both ends inclusive


@pytest.mark.parametrize(
    'value, kwargs, message',
    [
        (-0.1, {'low': 0.0}, 'noise_std must be a finite number >= 0, got -0.1'),
        (0.0, {'low': 0.0, 'low_open': True}, 'noise_std must be a finite number > 0, got 0.0'),
        (math.inf, {'low': 0.0}, 'noise_std must be a finite number >= 0, got inf'),
        (math.nan, {}, 'noise_std must be a finite number, got nan'),
        (11.0, {'low': 0.0, 'high': 10.0, 'unit': 'seconds'}, 'of seconds in [0, 10], got 11.0'),
        (5.0, {'high': 1.0}, 'must be a finite number <= 1, got 5.0'),
        (True, {}, 'got True'),
        ('1.0', {}, "got '1.0'"),
        (None, {'low': 0.0}, 'got None'),
    ],
)
def test_refusals_are_one_line_naming_the_setting(value, kwargs, message):
    with pytest.raises(ValueError) as error:
        require_number('noise_std', value, **kwargs)
    assert message in str(error.value) and '\n' not in str(error.value)
    assert str(error.value).startswith('noise_std must be')


def test_the_first_bad_value_of_a_mapping_is_named():
    with pytest.raises(ValueError, match='^keepalive_period must be a finite number of seconds > 0, got 0$'):
        require_numbers(
            {'link_timeout': 2.0, 'keepalive_period': 0, 'backoff_max': -1}, 0.0, low_open=True, unit='seconds'
        )

"""Lambert-W delay estimate (§3.2.4.1, §7.3.2)."""

import numpy as np
import pytest

from altitude_control.analysis.lambert_delay import (
    damping_from_transient,
    delay_from_real_root,
    dominant_roots,
    estimate_delay,
    lambert_root,
)


def test_step_one_two_reproduce_section_7_3_2():
    zeta, wn = damping_from_transient(2.3, 3.055)
    assert zeta == pytest.approx(0.7684, abs=1e-4)
    assert wn == pytest.approx(1.6069, abs=1e-4)
    s, sc = dominant_roots(zeta, wn)
    assert s == pytest.approx(-1.2347 + 1.0284j, abs=2e-4) and sc == s.conjugate()


def test_no_real_delay_matches_the_measured_root():
    e = estimate_delay(2.3, 3.055, 1.31)
    assert not e.exact
    assert e.residual > 1.0
    # the dissertation's 0.374 s gives a root far from -1.2347 + 1.0284j
    assert e.checked_delays['0.374']['residual'] > 1.3
    # each partial match is an exact root of the real / imaginary part equation
    for key, part in (('real_part', 'real'), ('imag_part', 'imag')):
        T = e.partial_matches[key]
        assert getattr(lambert_root(0, -1.31, T), part) == pytest.approx(getattr(e.dominant_roots[0], part), abs=1e-9)
    assert e.partial_matches['real_part'] == pytest.approx(0.4973, abs=1e-4)


def test_joint_delay_and_gain_exact():
    e = estimate_delay(2.3, 3.055, 1.31)
    s = e.dominant_roots[0]
    assert abs(s + e.joint_gain * np.exp(-s * e.joint_delay)) < 1e-12
    assert lambert_root(0, -e.joint_gain, e.joint_delay, 0) == pytest.approx(s, abs=1e-12)
    assert e.joint_delay == pytest.approx(0.6753, abs=1e-4)
    assert e.joint_gain == pytest.approx(0.6980, abs=1e-4)


def test_round_trip_exact_when_root_is_consistent():
    s = lambert_root(0.0, -1.31, 0.37, 0)  # true root of the P loop with Td = 0.37
    zeta = -s.real / abs(s)
    mo = 100 * np.exp(-zeta * np.pi / np.sqrt(1 - zeta**2))
    tp = np.pi / s.imag
    e = estimate_delay(mo, tp, 1.31)
    assert e.exact and e.delay == pytest.approx(0.37, abs=1e-7)
    assert e.branch['argument_at_delay'] < -1 / np.e


def test_real_root_branch_and_bad_input():
    T = 0.1
    s = lambert_root(0.0, -1.31, T, 0).real  # one real dominant root: T K_P < 1/e
    assert delay_from_real_root(s, 1.31) == pytest.approx(T)
    with pytest.raises(ValueError):
        estimate_delay(0.0, 3.0, 1.31)
    with pytest.raises(ValueError):
        estimate_delay(2.3, -1.0, 1.31)

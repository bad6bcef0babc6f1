"""Characteristic roots of the PV loop (3.111) and the second-order P loop (3.127): Table 7.11."""

import numpy as np
import pytest

from altitude_control.analysis.dde_roots import (
    DelaySystem,
    argument_principle_count,
    modulus_bound,
    pv_loop,
    rightmost_roots,
    second_order_p_loop,
)

# Table 7.11 (K_P = 2, T_d = 0.37); K_v = 0.3 listed as -3.25 ± 24.75j, see test below
TABLE_7_11 = {0.0: -1.42 + 3.07j, 0.1: -1.98 + 3.25j, 0.5: -1.84 + 6.98j, 0.7: -0.89 + 7.47j}


@pytest.mark.parametrize('kv,expected', sorted(TABLE_7_11.items()))
def test_table_7_11_rightmost_roots(kv, expected):
    res = rightmost_roots(pv_loop(2.0, kv, 0.37))
    assert abs(res.roots[0] - expected) < 0.006
    assert res.roots[1] == pytest.approx(np.conj(res.roots[0]))
    assert res.verified  # argument principle proves nothing is further right
    assert np.all(np.diff(res.roots.real) <= 1e-9)  # decreasing real part
    assert np.all(res.residuals < 1e-9)


def test_kv_03_dissertation_lists_second_pair():
    """For K_v = 0.3 the dissertation's -3.25 ± 24.75j is chain root k = 1; the rightmost pair is
    chain k = 0 at -3.1951 ± 5.5820j, proven by the argument principle on the disc bounding all
    roots right of x_cut."""
    res = rightmost_roots(pv_loop(2.0, 0.3, 0.37))
    assert res.roots[0] == pytest.approx(-3.19505 + 5.58199j, abs=2e-5)
    assert res.roots[2] == pytest.approx(-3.25 + 24.75j, abs=6e-3)
    assert res.verified and res.verification['x_cut'] > res.roots[2].real
    assert res.origins[0] == 'neutral chain, k = 0' and res.origins[2] == 'neutral chain, k = 1'
    # the chain asymptote Re s -> ln(Kv)/Td, approached from the right
    assert res.chain_asymptotes[0] == pytest.approx(np.log(0.3) / 0.37)
    assert res.roots[2].real > res.chain_asymptotes[0]


def test_brute_force_winding_agrees_with_found_roots():
    sys = pv_loop(2.0, 0.5, 0.37)
    res = rightmost_roots(sys, count=8)
    # roots right of Re = -1.9 with |Im| < 30: exactly the four found there
    assert argument_principle_count(sys, -1.86, 1.0, 30.0) == 2
    assert argument_principle_count(sys, -1.9, 1.0, 30.0) == 4
    assert sum(1 for r in res.roots if r.real > -1.9 and abs(r.imag) < 30) == 4


def test_retarded_p_loop_matches_lambert_w():
    from scipy.special import lambertw

    sys = pv_loop(1.31, 0.0, 0.37)
    res = rightmost_roots(sys)
    assert res.roots[0] == pytest.approx(complex(lambertw(-1.31 * 0.37) / 0.37), abs=1e-10)


def test_second_order_loop_matrix_form():
    res = rightmost_roots(second_order_p_loop(1.31, 0.9451, 0.1304, 0.37))
    r = res.roots[0]
    # scalar quasi-polynomial (3.127) at the root
    assert abs(0.1304 * r * r + r + 1.31 * 0.9451 * np.exp(-0.37 * r)) < 1e-9
    assert r.real == pytest.approx(-1.2576, abs=1e-4)
    assert res.verified


def test_modulus_bound_and_bad_input():
    sys = pv_loop(2.0, 0.7, 0.37)
    assert modulus_bound(sys, np.log(0.7) / 0.37 - 0.01) == np.inf
    with pytest.raises(ValueError):
        DelaySystem(A0=[[0, 1]], A1=0, T=0.3)
    with pytest.raises(ValueError):
        pv_loop(2.0, 0.3, -1.0)


def test_matrix_neutral_system_is_union_of_scalar_loops():
    """Two decoupled PV loops as one 2×2 neutral DDE: its spectrum is the union of both."""
    a = pv_loop(2.0, 0.5, 0.37)
    b = pv_loop(1.0, 0.2, 0.37)
    m = DelaySystem(A0=np.zeros((2, 2)), A1=np.diag([-2.0, -1.0]), C=np.diag([-0.5, -0.2]), T=0.37)
    cut = -3.0
    rm, ra, rb = (rightmost_roots(x, count=30).roots for x in (m, a, b))
    union = np.concatenate([ra[ra.real > cut], rb[rb.real > cut]])
    mine = rm[rm.real > cut]
    assert len(mine) == len(union) >= 6
    for r in union:
        assert np.min(np.abs(mine - r)) < 1e-8
    assert rm[0] == pytest.approx(max(ra[0], rb[0], key=lambda z: z.real))
    assert sorted(m.chain_asymptotes()) == pytest.approx(sorted([np.log(0.5) / 0.37, np.log(0.2) / 0.37]))


def test_neutral_chain_in_right_half_plane_is_flagged():
    res = rightmost_roots(pv_loop(2.0, 1.2, 0.37), verify=False)
    assert res.chain_asymptotes[0] == pytest.approx(np.log(1.2) / 0.37)
    assert 'not stable' in res.warning
    assert res.roots[0].real > 0

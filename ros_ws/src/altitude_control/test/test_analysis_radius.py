"""Real stability radius (§5.5.1, Tables 3.1, 5.1, 7.16)."""

import numpy as np
import pytest

from altitude_control.analysis.dde_roots import rightmost_roots, second_order_p_loop
from altitude_control.analysis.stability_radius import (
    first_order_preset,
    mu_real,
    perturbation_norm_from_parameters,
    real_stability_radius,
    second_order_preset,
)


@pytest.mark.parametrize(
    'preset,perturb,expected',
    [
        (second_order_preset, 'A', 0.7769),
        (second_order_preset, 'B', 0.7769),
        (second_order_preset, 'AB', 0.5494),
        (first_order_preset, 'AB', 0.8755),
    ],
)
def test_radius_reproduces_section_5_5_1(preset, perturb, expected):
    res = real_stability_radius(preset(perturb))
    assert res.radius == pytest.approx(expected, abs=6e-5)
    v = res.verification
    assert v['passed']
    assert v['rightmost_root_at_0.99'].real < 0 < v['rightmost_root_at_1.01'].real
    # the crossing is at s* = 0 (not at the dissertation's ω* = 17.3 / 2.85 rad/s)
    assert res.critical_s == 0
    assert np.linalg.norm(res.worst_perturbation, 2) == pytest.approx(res.radius)


def test_first_order_b_only_radius_is_the_gain_itself():
    res = real_stability_radius(first_order_preset('B'))
    assert res.radius == pytest.approx(1.31 * 0.9451)  # K_g -> 0: root reaches s = 0
    assert res.verification['passed']


def test_mu_real_scalar_and_real_matrix():
    assert mu_real(np.array([[2.0 + 0j]]))[0] == pytest.approx(2.0)
    assert mu_real(np.array([[1.0 + 1.0j]]))[0] == 0.0
    M = np.array([[1 + 2j, 0.5], [0.3j, -1 + 0.2j]])
    mu, g = mu_real(M)
    # brute force: the minimum-norm real Δ making I - ΔM singular is 1/μ
    from altitude_control.analysis.stability_radius import worst_perturbation

    D = worst_perturbation(M, mu, g)
    assert abs(np.linalg.det(np.eye(2) - D @ M)) < 1e-8
    assert np.linalg.norm(D, 2) == pytest.approx(1 / mu, rel=1e-6)


@pytest.mark.parametrize('d_kg,d_tau,norm', [(0.01, 0.0, 0.1010), (0.01, -0.001, 0.1847), (-0.2, -0.01, 1.5272)])
def test_table_5_1_norms(d_kg, d_tau, norm):
    assert perturbation_norm_from_parameters(d_kg, d_tau)['norm'] == pytest.approx(norm, abs=6e-4)


def test_table_7_16_case_3_actually_stable():
    """‖Δ‖ = 1.527 > r = 0.549 only means stability is not guaranteed; the roots show it is stable,
    and (Δ_Kg, Δ_τ) = (1.0, 0.5), shown unstable in Figure 7.37, is linearly stable but nearly
    undamped (ζ < 0.05) — the linear model does not reproduce that instability."""
    case3 = rightmost_roots(second_order_p_loop(1.31, 0.9451 - 0.2, 0.1304 - 0.01, 0.37)).roots[0]
    assert case3.real < 0
    bad = rightmost_roots(second_order_p_loop(1.31, 0.9451 + 1.0, 0.1304 + 0.5, 0.37)).roots[0]
    assert -0.1 < bad.real < 0 and -bad.real / abs(bad) < 0.05

"""Raw → SI conversions (§5, §6): Sharp IR curve with REP 117 clamping, sonar, encoders, supplies."""

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from x80sv_driver import conversions as c


def test_ir_curve_and_rep117_clamping():
    assert c.ir_ad_to_range(1200) == pytest.approx(0.216 / (1200 * 3 / 4096 - 0.17), rel=1e-12)
    assert c.ir_ad_to_range(200) == math.inf  # 0.146 V < offset: no return
    assert c.ir_ad_to_range(500) == math.inf  # 1.3 m > 0.8 m: beyond range, not 0.81 m
    assert c.ir_ad_to_range(3600) == -math.inf  # 8.2 cm < 10 cm: too close, not 0.09 m
    assert math.isnan(c.ir_ad_to_range(0)) and math.isnan(c.ir_ad_to_range(4096))
    assert math.isnan(c.ir_ad_to_range(float('nan')))
    # the manual's thresholds (§6.2): 585 ≈ 80 cm, 3446 ≈ 8–9 cm
    assert 0.76 < 0.216 / (585 * 3 / 4096 - 0.17) < 0.84
    # Dr Robot Java's 4028 variant is a parameter
    assert c.ir_ad_to_range(1200, full_scale=4028) == pytest.approx(0.216 / (1200 * 3 / 4028 - 0.17))


@settings(database=None, derandomize=True)
@given(st.floats(0.10, 0.80))
def test_ir_inverse_round_trips_within_one_count(distance):
    ad = c.ir_range_to_ad(distance)
    back = c.ir_ad_to_range(ad, min_range=0.0, max_range=10.0)
    # rounding to the nearest count: the error is at most half a count at the local (convex) slope
    step = max(abs(c.ir_ad_to_range(ad + 1, 0.0, 10.0) - back), abs(back - c.ir_ad_to_range(ad - 1, 0.0, 10.0)))
    assert abs(back - distance) <= step * 0.5 + 1e-9


def test_ir_inverse_special_values():
    assert c.ir_ad_to_range(c.ir_range_to_ad(math.inf)) == math.inf
    assert c.ir_ad_to_range(c.ir_range_to_ad(-math.inf)) == -math.inf
    assert math.isnan(c.ir_ad_to_range(c.ir_range_to_ad(math.nan)))


def test_sonar():
    assert c.sonar_cm_to_range(45) == pytest.approx(0.45)
    assert c.sonar_cm_to_range(255) == math.inf
    assert c.sonar_cm_to_range(4) == -math.inf and c.sonar_cm_to_range(0) == -math.inf
    assert c.sonar_cm_to_range(200, max_range=1.5) == math.inf
    assert math.isnan(c.sonar_cm_to_range(300))
    for d in (0.05, 1.0, 2.54):
        assert c.sonar_cm_to_range(c.sonar_range_to_cm(d)) == pytest.approx(d)
    assert c.sonar_range_to_cm(math.inf) == 255 and c.sonar_range_to_cm(-math.inf) == 4
    assert c.sonar_range_to_cm(9.0) == 255


def test_electrical_and_thermal():
    assert c.current_ad_to_amps(728) == pytest.approx(1.0)
    assert c.ad_to_voltage(4095, c.MOTOR_VOLTAGE_SCALE) == pytest.approx(24.0)
    assert c.ad_to_voltage(c.voltage_to_ad(7.4, 9.0), 9.0) == pytest.approx(7.4, abs=9 / 4095)
    assert c.overheat_ad_to_celsius(980) == pytest.approx(100.0)
    assert c.overheat_ad_to_celsius(c.celsius_to_overheat_ad(35.0)) == pytest.approx(35.0, abs=0.1)
    assert c.ambient_ad_to_celsius(c.celsius_to_ambient_ad(22.0)) == pytest.approx(22.0, abs=0.03)
    assert c.tilt_ad_to_angle(2048) == 0.0 and c.tilt_ad_to_angle(2048 + 1250) == pytest.approx(math.pi / 2)
    assert c.tilt_ad_to_angle(4095) == pytest.approx(math.pi / 2)  # clamped, no ValueError
    assert c.pot_ad_to_degrees(2048) == pytest.approx(180.0)
    assert c.pot_ad_to_degrees(2214, dual=True) == pytest.approx(180.0)


def test_encoder_wraparound():
    assert c.encoder_delta(10, 32760) == 18
    assert c.encoder_delta(32760, 10) == -18
    assert c.encoder_delta(16000, 0) == 16000
    unwrap = c.EncoderUnwrapper(32768)
    counts = [unwrap.update(raw) for raw in (32000, 32700, 200, 1200, 100, 32500)]
    assert counts == [0, 700, 968, 1968, 868, 500]


@settings(database=None, derandomize=True)
@given(st.integers(-(10**6), 10**6), st.lists(st.integers(-16000, 16000), max_size=40))
def test_unwrapper_recovers_true_count_for_steps_below_half_range(origin, steps):
    unwrap = c.EncoderUnwrapper()
    true = origin
    unwrap.update(true % 32768)
    for step in steps:
        true += step
        assert unwrap.update(true % 32768) == true - origin


def test_direction_bits():
    assert c.signed_encoder_speed(50, 0b10, 1) == 50 and c.signed_encoder_speed(50, 0b10, 0) == -50
    assert c.signed_encoder_speed(50, 0b10, 0, set_bit_is_positive=False) == 50
    assert c.direction_bits((-3, 4)) == 0b10
    for speeds in ((5, 5), (-5, 5), (5, -5), (-5, -5)):
        bits = c.direction_bits(speeds)
        assert tuple(c.signed_encoder_speed(abs(s), bits, i) for i, s in enumerate(speeds)) == speeds


def test_counts_and_radians():
    assert c.counts_to_radians(756, 756) == pytest.approx(2 * math.pi)
    assert c.radians_to_counts(math.pi, 756) == pytest.approx(378)

"""Seeded, time-bounded fuzzing in the suite (the 10^6-input runs: benchmarks/fuzz_navdata.py).

The decoder must return a packet or raise NavdataError; the driver pipeline fed checksum-valid
packets with NaN/Inf/huge floats, extreme integers and jumping sequence numbers must never raise
and must produce only finite, plausible values (issue 16, defences that stay)."""

import math
import random
import re
import time

from ardrone_driver import navdata as nd
from ardrone_driver.driver import ArdroneDriver, TelemetryLimits
from ardrone_driver.fuzzing import next_sequence, sample_problems, structured_packet
from ardrone_driver.link import ArdroneLink, LinkConfig

BUDGET_S = 2.0
DRONE = ('192.168.1.1', 5554)


def _mutations():
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parent.parent / 'benchmarks' / 'fuzz_navdata.py'
    spec = importlib.util.spec_from_file_location('fuzz_navdata', path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_navdata_decoder_fuzz_is_bounded_and_clean():
    fuzz = _mutations()
    rng = random.Random(16)
    seeds = [p.read_bytes() for p in sorted(fuzz.VECTORS.glob('*.bin'))]  # real captures and spec vectors
    end = time.monotonic() + BUDGET_S
    count = 0
    while time.monotonic() < end or count < 2000:
        data = fuzz.generate(rng, seeds)
        try:
            nd.decode(data)
        except nd.NavdataError:
            pass
        count += 1
    assert count >= 2000


def test_driver_pipeline_publishes_only_finite_plausible_values():
    rng = random.Random(2016)
    link = ArdroneLink(LinkConfig(navdata_timeout=0.3), transport=lambda port, data: None)
    link.open()
    limits = TelemetryLimits()
    driver = ArdroneDriver(link, limits=limits)
    now, sequence, count, samples, rejected = 0.0, 1, 0, 0, 0
    end = time.monotonic() + BUDGET_S
    while time.monotonic() < end or count < 2000:
        sequence = next_sequence(rng, sequence)
        now += rng.choice((0.005, 0.03, 0.07, 0.6))  # also gaps long enough to lose the link
        sample = driver.receive(structured_packet(rng, sequence), DRONE, now)
        driver.pop_events()
        if rng.random() < 0.3:
            driver.tick(now)
        if rng.random() < 0.01 and link.link_up:
            driver.request_takeoff(now)
        count += 1
        if sample is None:
            continue
        samples += 1
        rejected += bool(sample.rejected)
        problems = sample_problems(sample, limits)
        assert not problems, f'input #{count}: {problems}'
    assert math.isfinite(driver.odometry.x) and math.isfinite(driver.odometry.y)
    level, _, values = driver.diagnostics(now + 1.0)
    assert values['rejected_packets'] == driver.stats['rejected_packets'] > 0
    # Both outcomes were exercised: plausible samples and rejected groups.
    assert samples > 500 and 0 < rejected < samples


def test_the_benchmark_pipeline_run_reports_its_rejections_by_group(capsys):
    """The benchmark's short run ends with its summary line (each rejected group and its count)."""
    assert _mutations().fuzz_pipeline(random.Random(2015), 300) == 0
    summary = capsys.readouterr().out
    assert re.search(r'300 structured inputs .* \d+ with rejected groups \((\w+ \d+, )+\w+ \d+\), 0 failures', summary)

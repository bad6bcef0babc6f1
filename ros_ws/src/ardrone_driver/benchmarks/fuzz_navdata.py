"""Fuzz the navdata decoder (and the drone-side AT parser) with ≥ 10⁶ generated inputs, on demand.

    ./tools/with_env .venv/bin/python ros_ws/src/ardrone_driver/benchmarks/fuzz_navdata.py [--count N]

Inputs (seeded, reproducible): random byte strings, random tails behind a valid magic, and
mutations (bit flips, byte sets, cuts, insertions, deletions, option-size rewrites) of real and
emulator-generated packets — half of those with the checksum repaired so the mutation reaches the
option walk. The only acceptable outcomes are a decoded packet or a ``NavdataError``; anything
else is a crash: the input is saved next to this script's output and the exit code is 1.

The driver pipeline (``--pipeline-count``, default 10⁶) gets checksum-valid structured packets
(:mod:`ardrone_driver.fuzzing`: NaN/Inf/huge floats, extreme integers, jumping sequence numbers
and state bits) through :class:`ardrone_driver.driver.ArdroneDriver`; any exception or any
non-finite / implausible value in what it would publish is a failure.
"""

from __future__ import annotations

import argparse
import random
import struct
import sys
import time
from collections import Counter
from pathlib import Path

from ardrone_driver import at_commands as at
from ardrone_driver import navdata as nd
from ardrone_driver.driver import ArdroneDriver, TelemetryLimits
from ardrone_driver.drone_protocol import DroneProtocol
from ardrone_driver.fuzzing import next_sequence, sample_problems, structured_packet
from ardrone_driver.link import ArdroneLink, LinkConfig

VECTORS = Path(__file__).resolve().parent.parent / 'test' / 'vectors'


def seed_packets() -> list[bytes]:
    seeds = [p.read_bytes() for p in sorted(VECTORS.glob('*.bin'))]
    proto = DroneProtocol(gps_block_216=True)
    proto.navdata_trigger(0.0)
    seeds.append(proto.build_navdata())  # bootstrap
    proto.handle_datagram(at.config('general:navdata_demo', True).encode(1), 0.0)
    seeds.append(proto.build_navdata())  # demo + vision_detect
    proto.handle_datagram(at.config('general:navdata_demo', False).encode(2), 0.0)
    seeds.append(proto.build_navdata())  # full mode, 2120 bytes
    return seeds


def mutate(rng: random.Random, base: bytes) -> bytes:
    data = bytearray(base)
    for _ in range(rng.randint(1, 6)):
        if not data:
            break
        op = rng.randrange(7)
        i = rng.randrange(len(data))
        if op == 0:
            data[i] ^= 1 << rng.randrange(8)
        elif op == 1:
            data[i] = rng.randrange(256)
        elif op == 2:
            del data[i:]
        elif op == 3:
            data[i:i] = rng.randbytes(rng.randint(1, 32))
        elif op == 4:
            del data[i : i + rng.randint(1, 32)]
        elif op == 5 and len(data) > 20:
            # rewrite an option size field at a TLV boundary-ish offset
            j = 16 + 2 + 4 * rng.randrange(max(1, (len(data) - 20) // 4))
            if j + 2 <= len(data):
                struct.pack_into('<H', data, j, rng.choice([0, 1, 3, 4, 5, 8, 0xFFFF, rng.randrange(65536)]))
        else:
            data[i : i + 4] = rng.randbytes(4)
    return bytes(data)


def generate(rng: random.Random, seeds: list[bytes]) -> bytes:
    kind = rng.random()
    if kind < 0.15:
        return rng.randbytes(rng.randrange(0, 3000))
    if kind < 0.3:
        return struct.pack('<I', nd.NAVDATA_MAGIC) + rng.randbytes(rng.randrange(0, 600))
    packet = mutate(rng, rng.choice(seeds))
    if kind < 0.65:
        packet = nd.with_checksum(packet)
    return packet


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--count', type=int, default=1_000_000)
    ap.add_argument('--at-count', type=int, default=200_000, help='inputs for the AT parser')
    ap.add_argument('--pipeline-count', type=int, default=1_000_000, help='structured inputs for the driver')
    ap.add_argument('--seed', type=int, default=2015)
    ap.add_argument('--crash-dir', type=Path, default=Path('fuzz_crashes'))
    args = ap.parse_args(argv)
    rng = random.Random(args.seed)
    seeds = seed_packets()
    outcomes: Counter = Counter()
    crashes = 0
    start = time.perf_counter()
    for i in range(args.count):
        data = generate(rng, seeds)
        try:
            nd.decode(data)
            outcomes['decoded'] += 1
        except nd.NavdataError as exc:
            outcomes[exc.kind] += 1
        except Exception as exc:  # a crash: record it
            crashes += 1
            args.crash_dir.mkdir(exist_ok=True)
            (args.crash_dir / f'navdata_{i}.bin').write_bytes(data)
            print(f'CRASH #{i}: {type(exc).__name__}: {exc}', file=sys.stderr)
    elapsed = max(1e-9, time.perf_counter() - start)
    print(f'navdata decoder: {args.count} inputs in {elapsed:.1f} s ({args.count / elapsed:,.0f}/s), {crashes} crashes')
    for kind, n in outcomes.most_common():
        print(f'  {kind:18s} {n:9d}  ({100.0 * n / args.count:5.2f} %)')
    failures = fuzz_pipeline(random.Random(args.seed + 1), args.pipeline_count)

    at_seeds = [
        at.encode_commands(
            [
                at.ref(True),
                at.pcmd(0.1, -0.2, 0.3, -0.4),
                at.config('general:navdata_demo', True),
                at.ctrl(5),
                at.comwdg(),
            ],
            1,
        )
    ]
    at_crashes = 0
    accepted = malformed = 0
    start = time.perf_counter()
    for i in range(args.at_count):
        data = mutate(rng, at_seeds[0]) if rng.random() < 0.7 else rng.randbytes(rng.randrange(0, 1100))
        try:
            cmds, bad = at.parse_datagram(data)
            accepted += len(cmds)
            malformed += bad
        except Exception as exc:
            at_crashes += 1
            args.crash_dir.mkdir(exist_ok=True)
            (args.crash_dir / f'at_{i}.bin').write_bytes(data)
            print(f'AT CRASH #{i}: {type(exc).__name__}: {exc}', file=sys.stderr)
    elapsed = time.perf_counter() - start
    print(
        f'AT parser: {args.at_count} inputs in {elapsed:.1f} s, {accepted} commands accepted, '
        f'{malformed} malformed dropped, {at_crashes} crashes'
    )
    return 1 if crashes or at_crashes or failures else 0


def fuzz_pipeline(rng: random.Random, count: int) -> int:
    """Structured packets through the driver; returns the number of failures (printed)."""
    link = ArdroneLink(LinkConfig(navdata_timeout=0.3), transport=lambda port, data: None)
    link.open()
    limits = TelemetryLimits()
    driver = ArdroneDriver(link, limits=limits)
    now, sequence, samples, failures = 0.0, 1, 0, 0
    start = time.perf_counter()
    for i in range(count):
        sequence = next_sequence(rng, sequence)
        now += rng.choice((0.005, 0.03, 0.07, 0.6))
        try:
            sample = driver.receive(structured_packet(rng, sequence), ('192.168.1.1', 5554), now)
            if i % 3 == 0:
                driver.tick(now)
            driver.pop_events()
        except Exception as exc:  # a crash of the pipeline
            failures += 1
            print(f'PIPELINE CRASH #{i}: {type(exc).__name__}: {exc}', file=sys.stderr)
            continue
        if sample is not None:
            samples += 1
            problems = sample_problems(sample, limits)
            if problems:
                failures += 1
                print(f'PIPELINE IMPLAUSIBLE #{i}: {problems}', file=sys.stderr)
    elapsed = max(1e-9, time.perf_counter() - start)
    stats = driver.stats
    groups = ", ".join(
        f"{k[9:]} {v}"
        for k, v in sorted(stats.snapshot().items())
        if k.startswith("rejected_") and k != "rejected_packets"
    )
    print(
        f'driver pipeline: {count} structured inputs in {elapsed:.1f} s ({count / elapsed:,.0f}/s), '
        f'{samples} samples, {stats["rejected_packets"]} with rejected groups ({groups}), '
        f'{failures} failures; odometry ({driver.odometry.x:.1f}, {driver.odometry.y:.1f}) m'
    )
    return failures


if __name__ == '__main__':
    sys.exit(main())

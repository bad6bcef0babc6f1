"""Bag integrity: exhaustive single-bit flips, verify throughput, cost of the data-section CRC.

    ./tools/with_env .venv/bin/python ros_ws/src/mcap_bag/benchmarks/bench_integrity.py \
        [--flip-messages 20] [--one-bit-per-byte] [--messages 200000]

1. Every bit of every byte (``--one-bit-per-byte``: one bit of each byte) of a small bag (zstd
   chunks) is flipped in turn. Each damaged file is read the way ``info --verify`` does
   (``BagReader.verify``) and the way ``play`` does on a bag above the verify limit
   (``BagReader.messages`` without the up-front check). Reported: how many flips each path refused
   with a BagError, how many gave exactly the original messages, and the escapes (anything else:
   another exception, or different messages). The CI test samples a few hundred positions; this is
   the full run.
2. Writing ``--messages`` 100-byte messages with and without the data-section CRC (baseline,
   same process), and reading them back with ``verify`` versus a plain ``messages`` pass.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time

from mcap_bag.bag_reader import BagReader
from mcap_bag.bag_writer import BagWriter
from mcap_bag.errors import BagError
from mcap_bag.qos_yaml import make_profile

PAYLOAD = b'\x00\x01\x00\x00' + bytes(range(96))


def write_bag(path: str, count: int, chunk_size: int = 1500, data_crc: bool = True) -> str:
    writer = BagWriter(path, chunk_size=chunk_size, data_crc=data_crc)
    a = writer.add_topic('/a', 'std_msgs/msg/String', [make_profile()])
    b = writer.add_topic('/b', 'std_msgs/msg/String', [make_profile()])
    for k in range(count):
        writer.write(a if k % 3 else b, PAYLOAD[:-1] + bytes([k % 251]), 1_000_000_000 + k * 1000)
    writer.close()
    return os.path.join(path, writer.files[0].path)


def read(path: str, verify: bool):
    reader = BagReader(path)
    if verify:
        reader.verify()
    return list(reader.messages(start_ns=reader.start_ns))


def exhaustive_flips(workdir: str, count: int, all_bits: bool = True):
    original_path = write_bag(os.path.join(workdir, 'flip'), count)
    original = open(original_path, 'rb').read()
    expected = read(original_path, verify=True)
    target = os.path.join(workdir, 'flipped.mcap')
    tally = {'verify': {'error': 0, 'original': 0, 'escape': 0}, 'play': {'error': 0, 'original': 0, 'escape': 0}}
    escapes = []
    started = time.monotonic()
    for position in range(len(original)):
        for bit in range(8) if all_bits else (position % 8,):
            data = bytearray(original)
            data[position] ^= 1 << bit
            with open(target, 'wb') as handle:
                handle.write(data)
            for path_name, verify in (('verify', True), ('play', False)):
                try:
                    got = read(target, verify)
                except BagError:
                    tally[path_name]['error'] += 1
                    continue
                except Exception as exc:  # noqa: BLE001 - an escape is what we count
                    tally[path_name]['escape'] += 1
                    escapes.append((path_name, position, bit, type(exc).__name__))
                    continue
                outcome = 'original' if got == expected else 'escape'
                tally[path_name][outcome] += 1
                if outcome == 'escape':
                    escapes.append((path_name, position, bit, 'different messages'))
    seconds = time.monotonic() - started
    flips = len(original) * (8 if all_bits else 1)
    print(f'exhaustive single-bit flips: {len(original)} B bag, {count} messages, {flips} flips in {seconds:.0f} s')
    for path_name, counts in tally.items():
        print(
            f'  {path_name:6s}: refused {counts["error"]} ({counts["error"] / flips:.1%}), '
            f'original {counts["original"]}, escapes {counts["escape"]}'
        )
    for escape in escapes[:10]:
        print('  escape:', escape)
    return not escapes and tally['verify']['original'] == 0


def throughput(workdir: str, count: int):
    timings = {}
    for data_crc in (False, True):
        path = os.path.join(workdir, f'tp_{data_crc}')
        started = time.perf_counter()
        file_path = write_bag(path, count, chunk_size=1024 * 1024, data_crc=data_crc)
        timings[data_crc] = time.perf_counter() - started
    size = os.path.getsize(file_path)
    print(
        f'write {count} x {len(PAYLOAD)} B: {count / timings[False]:.0f} msg/s without the '
        f'data CRC (baseline), {count / timings[True]:.0f} msg/s with it '
        f'(ratio {timings[False] / timings[True]:.3f})'
    )
    reader = BagReader(path)
    started = time.perf_counter()
    n = sum(1 for _ in reader.messages())
    plain = time.perf_counter() - started
    started = time.perf_counter()
    verified = reader.verify()
    check = time.perf_counter() - started
    assert n == verified == count
    print(
        f'read {size / 1e6:.1f} MB, {count} messages: messages() {count / plain:.0f} msg/s '
        f'(baseline), verify() {count / check:.0f} msg/s (ratio {plain / check:.3f}; verify '
        'reads every chunk twice)'
    )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--flip-messages', type=int, default=20)
    parser.add_argument('--messages', type=int, default=200_000)
    parser.add_argument(
        '--one-bit-per-byte', action='store_true', help='flip bit (position mod 8) of every byte instead of all 8 bits'
    )
    args = parser.parse_args(argv)
    workdir = tempfile.mkdtemp(prefix='bench_integrity_')
    try:
        ok = exhaustive_flips(workdir, args.flip_messages, not args.one_bit_per_byte)
        throughput(workdir, args.messages)
    finally:
        shutil.rmtree(workdir, ignore_errors=True)
    return 0 if ok else 1


if __name__ == '__main__':
    sys.exit(main())

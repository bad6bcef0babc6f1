"""The drone's own navdata rate at the driver while a stranger floods, against the undisturbed rate
measured in the same run (issue 16 §3, §4).

    ./tools/with_env .venv/bin/python ros_ws/src/ardrone_driver/benchmarks/bench_flood.py [--rate 1e5] [--seconds 5]

An in-process emulator streams full navdata (200 Hz) to a link; a child process at 127.0.0.9
sends forged navdata and AT commands (seq 2·10⁹, take-off, emergency) for ``--seconds`` at up to
``--rate`` datagrams/s, first at the driver's two sockets, then at the emulator's two ports.
Printed per target: datagrams sent and the rate achieved, navdata received undisturbed and during
the flood, their ratio, and whether any foreign datagram had an effect (take-off, emergency,
configuration, navdata redirection, link loss). Loopback only; bounded in count and time.
"""

from __future__ import annotations

import argparse
import sys

from ardrone_driver import at_commands as at
from ardrone_driver import navdata as nd
from ardrone_driver.emulator import EmulatorConfig
from ardrone_driver.link import LinkPhase
from ardrone_driver.loopback import LoopbackEmulator, finish_flood, link_for, pump, start_flood

STRANGER = '127.0.0.9'
PAYLOADS = [
    nd.encode(nd.DroneState.EMERGENCY | nd.DroneState.NAVDATA_BOOTSTRAP, 10**9),
    at.ref(takeoff=True).encode(2_000_000_000),
    at.ref(emergency=True).encode(2_000_000_001),
    at.config('control:altitude_max', 500).encode(2_000_000_002),
    b'\x01\x00\x00\x00',
]


def received(link, seconds: float) -> int:
    start = link.stats.navdata_received
    pump(link, seconds, period=0.002)
    return link.stats.navdata_received - start


def run(target: str, rate: float, seconds: float, nice: int) -> bool:
    with LoopbackEmulator(EmulatorConfig(verbose=False)) as emu:
        link = link_for(emu, navdata_demo=False)
        try:
            if not pump(link, 10.0, lambda: link.phase == LinkPhase.RUNNING and link.link_up):
                print(f'{target}: link did not come up', file=sys.stderr)
                return False
            client = emu.navdata_client
            if target == 'driver':
                targets = [('127.0.0.1', link.nav_sock.getsockname()[1]), ('127.0.0.1', link.at_sock.getsockname()[1])]
            else:
                targets = [('127.0.0.1', emu.ports['at']), ('127.0.0.1', emu.ports['navdata'])]
            quiet = received(link, seconds)
            proc = start_flood(STRANGER, targets, PAYLOADS, rate=rate, duration=seconds, nice=nice)
            try:
                loud = received(link, seconds)
            finally:
                sent, elapsed = finish_flood(proc, timeout=seconds + 60)
            stats = emu.protocol.stats
            effects = {
                'takeoffs': stats.takeoffs,
                'emergency_toggles': stats.emergency_toggles,
                'altitude_max changed': emu.protocol.config['control:altitude_max'] != '3000',
                'navdata redirected': emu.navdata_client != client,
                'link losses': link.stats.link_losses,
                'driver saw emergency': link.emergency,
            }
            bad = {k: v for k, v in effects.items() if v}
            ratio = loud / quiet if quiet else 0.0
            print(
                f'flood on the {target}: {sent} datagrams in {elapsed:.1f} s ({sent / max(elapsed, 1e-9):,.0f}/s); '
                f'navdata {quiet} undisturbed, {loud} during the flood: ratio {ratio:.3f}; '
                f'foreign datagrams that reached the driver {link.stats.foreign_dropped}, the emulator '
                f'{emu.foreign_datagrams}; effects: {bad or "none"}'
            )
            return ratio >= 0.9 and not bad
        finally:
            link.close()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--rate', type=float, default=1e5, help='flood datagrams per second (at most)')
    ap.add_argument('--seconds', type=float, default=5.0, help='undisturbed and flood windows [s]')
    ap.add_argument('--nice', type=int, default=0, help='niceness of the flood process (0 = full speed)')
    args = ap.parse_args(argv)
    if not (0 < args.rate <= 1e6 and 0 < args.seconds <= 30):
        ap.error('--rate must lie in (0, 1e6] and --seconds in (0, 30]')
    ok = [run(target, args.rate, args.seconds, args.nice) for target in ('driver', 'emulator')]
    return 0 if all(ok) else 1


if __name__ == '__main__':
    sys.exit(main())

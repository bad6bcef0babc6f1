"""In-process emulator + link on loopback with ephemeral ports (tests and benchmarks).

``with LoopbackEmulator(...) as emu:`` runs a :class:`DroneEmulator` in a thread on free ports;
``with running_link(...) as (emu, link):`` adds a link brought up to RUNNING; :func:`pump` drives
an :class:`ArdroneLink` like the node's timers do until a condition holds;
:func:`start_flood` sends a bounded flood of foreign datagrams from another loopback address.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
import threading
import time
from contextlib import contextmanager
from dataclasses import replace
from typing import Callable, Iterator

from .emulator import DroneEmulator, EmulatorConfig
from .link import ArdroneLink, LinkConfig, LinkPhase


class LoopbackEmulator:
    def __init__(self, config: EmulatorConfig | None = None, **ports: int):
        base = config or EmulatorConfig(verbose=False)
        defaults = dict(at_port=0, navdata_port=0, video_port=0, control_port=0)
        defaults.update(ports)
        self.config = replace(base, **defaults)  # type: ignore[arg-type]  # ports only
        self.emulator: DroneEmulator | None = None
        self._thread: threading.Thread | None = None

    def __enter__(self) -> DroneEmulator:
        self.emulator = DroneEmulator(self.config)
        self._thread = self.emulator.start_thread()
        return self.emulator

    def __exit__(self, *exc):
        self.stop()

    def stop(self) -> None:
        if self.emulator is not None:
            self.emulator.stop()
            if self._thread is not None:
                self._thread.join(5.0)
            self.emulator.close()
            self.emulator = None


def link_for(emulator: DroneEmulator, **overrides) -> ArdroneLink:
    ports = emulator.ports
    config = LinkConfig(drone_ip=emulator.config.host, at_port=ports['at'], navdata_port=ports['navdata'], **overrides)
    link = ArdroneLink(config)
    link.open()
    return link


@contextmanager
def running_link(
    config: EmulatorConfig | None = None, timeout: float = 5.0, **overrides
) -> Iterator[tuple[DroneEmulator, ArdroneLink]]:
    """An emulator (``config``) and a link to it (``overrides`` of :class:`LinkConfig`), pumped
    until the link is RUNNING with navdata; both closed on exit. Raises TimeoutError when the link
    is not running within ``timeout`` s."""
    with LoopbackEmulator(config) as emulator:
        link = link_for(emulator, **overrides)
        try:
            if not pump(link, timeout, lambda: link.phase == LinkPhase.RUNNING and link.link_up):
                raise TimeoutError(f'link not running within {timeout} s (phase {link.phase})')
            yield emulator, link
        finally:
            link.close()


def pump(link: ArdroneLink, timeout: float, until: Callable[[], bool] | None = None, period: float = 0.005) -> bool:
    """Poll and tick ``link`` for up to ``timeout`` s; returns True as soon as ``until()`` holds."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        link.poll()
        link.tick()
        if until is not None and until():
            return True
        time.sleep(period)
    return until is None


_FLOODER = textwrap.dedent('''
    import os, socket, sys, time
    source, rate, duration, nice = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4])
    if nice:
        os.nice(nice)
    targets = [(sys.argv[i], int(sys.argv[i + 1])) for i in range(5, len(sys.argv), 2)]
    payloads = [bytes.fromhex(h) for h in sys.stdin.read().split()]
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind((source, 0))
    sent, batch, start = 0, 100, time.monotonic()
    limit = int(rate * duration)
    while sent < limit and time.monotonic() - start < duration:
        for i in range(batch):
            try:
                sock.sendto(payloads[(sent + i) % len(payloads)], targets[(sent + i) % len(targets)])
            except OSError:
                pass
        sent += batch
        ahead = sent / rate - (time.monotonic() - start)
        if ahead > 0:
            time.sleep(ahead)
    print(sent, time.monotonic() - start, flush=True)
''')


def start_flood(
    source: str,
    targets: list[tuple[str, int]],
    payloads: list[bytes],
    rate: float = 1e5,
    duration: float = 5.0,
    nice: int = 19,
) -> subprocess.Popen:
    """Send ``payloads`` round-robin to ``targets`` from ``source`` in a child process, at most
    ``rate`` datagrams/s for at most ``duration`` s (both bounded: loopback only).

    ``nice`` lowers the child's priority so that on a small machine the generator does not take
    the CPU from what is measured (a real flood comes from another machine). Returns the process;
    :func:`finish_flood` collects its figures.
    """
    for host, _port in [(source, 0), *targets]:
        if not host.startswith('127.'):
            raise ValueError(f'floods are for loopback addresses only, got {host}')
    argv = [sys.executable, '-c', _FLOODER, source, str(rate), str(min(duration, 60.0)), str(nice)]
    for host, port in targets:
        argv += [host, str(port)]
    proc = subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    assert proc.stdin is not None  # PIPE
    proc.stdin.write(' '.join(p.hex() for p in payloads))
    proc.stdin.close()
    return proc


def finish_flood(proc: subprocess.Popen, timeout: float = 90.0) -> tuple[int, float]:
    """Wait for a flood process; returns (datagrams sent, seconds it ran). Kills it on timeout."""
    try:
        proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
        return 0, 0.0
    if proc.stdout is None:
        return 0, 0.0
    out = proc.stdout.read().split()
    proc.stdout.close()
    return (int(out[0]), float(out[1])) if len(out) == 2 else (0, 0.0)

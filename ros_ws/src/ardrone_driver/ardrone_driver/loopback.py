"""In-process emulator + link on loopback with ephemeral ports (tests and benchmarks).

``with LoopbackEmulator(...) as emu:`` runs a :class:`DroneEmulator` in a thread on free ports;
:func:`pump` drives an :class:`ArdroneLink` like the node's timers do until a condition holds.
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Callable

from .emulator import DroneEmulator, EmulatorConfig, LinkImpairment
from .link import ArdroneLink, LinkConfig


class LoopbackEmulator:
    def __init__(self, config: EmulatorConfig | None = None, **ports):
        base = config or EmulatorConfig(verbose=False)
        defaults = dict(at_port=0, navdata_port=0, video_port=0, control_port=0)
        defaults.update(ports)
        self.config = replace(base, **defaults)
        self.emulator: DroneEmulator | None = None
        self._thread = None

    def __enter__(self) -> DroneEmulator:
        self.emulator = DroneEmulator(self.config)
        self._thread = self.emulator.start_thread()
        return self.emulator

    def __exit__(self, *exc):
        self.stop()

    def stop(self) -> None:
        if self.emulator is not None:
            self.emulator.stop()
            self._thread.join(5.0)
            self.emulator.close()
            self.emulator = None


def link_for(emulator: DroneEmulator, **overrides) -> ArdroneLink:
    ports = emulator.ports
    config = LinkConfig(drone_ip=emulator.config.host, at_port=ports['at'], navdata_port=ports['navdata'],
                        **overrides)
    link = ArdroneLink(config)
    link.open()
    return link


def pump(link: ArdroneLink, timeout: float, until: Callable[[], bool] | None = None,
         period: float = 0.005) -> bool:
    """Poll and tick ``link`` for up to ``timeout`` s; returns True as soon as ``until()`` holds."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        link.poll()
        link.tick()
        if until is not None and until():
            return True
        time.sleep(period)
    return until is None


def impairment(delay=0.0, loss=0.0, reorder=0.0, reorder_delay=0.05) -> LinkImpairment:
    return LinkImpairment(delay, loss, reorder, reorder_delay)

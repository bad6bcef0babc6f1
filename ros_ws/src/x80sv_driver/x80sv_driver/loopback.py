"""Driver and emulator in one process over real loopback UDP sockets, stepped in simulated time.

Used by the core tests and the benchmark: both sides run their normal code (sockets, framing,
link supervision, physics) but time is the rig's ``t``, so a 10 s drive takes a fraction of that
and the result is deterministic for a seed. Loopback UDP delivers synchronously on Linux, so a
datagram sent in one step is readable in the same step.
"""

from __future__ import annotations

from robot_common.robot_config import load_robot_config

from .driver import DriverSettings, X80Driver
from .emulator import EmulatorServer, build_parser
from .link import RobotLink


class LockstepRig:
    def __init__(
        self,
        emulator_args=(),
        settings: DriverSettings = DriverSettings(),  # noqa: B008 (frozen dataclass, never mutated)
        config=None,
        link_kwargs=None,
    ):
        self.config = config or load_robot_config()
        self.emulator_argv = ['--port', '0', *emulator_args]
        self.t = 0.0
        self.server = self._start_emulator()
        port = self.server.address[1]
        self.link = RobotLink('127.0.0.1', port, clock=lambda: self.t, **(link_kwargs or {}))
        self.driver = X80Driver(self.config, self.link, settings)
        self.updates: list = []

    def _start_emulator(self, port: int = 0):
        argv = list(self.emulator_argv)
        argv[argv.index('--port') + 1] = str(port)
        server = EmulatorServer(build_parser().parse_args(argv))
        server.start_clock(self.t)
        return server

    @property
    def robot(self):
        return self.server.robot

    def run(self, duration: float, dt: float = 0.01, keep=False):
        """Advance both sides by ``duration`` s; returns the driver updates of this span."""
        steps = int(round(duration / dt))
        out = []
        for _ in range(steps):
            self.t += dt
            if self.server is not None:
                self.server.service(self.t)
            update = self.driver.update(self.t)
            out.append((self.t, update))
        if keep:
            self.updates += out
        return out

    def kill_emulator(self):
        self.server.sock.close()
        self.server = None

    def restart_emulator(self):
        port = self.link.robot_port
        self.server = self._start_emulator(port)

    def close(self):
        self.driver.shutdown()
        if self.server is not None:
            self.server.service(self.t)
            self.server.sock.close()

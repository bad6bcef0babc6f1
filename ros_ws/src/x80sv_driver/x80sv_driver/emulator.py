"""``x80sv_emulator``: a standalone UDP program that behaves like the X80SV behind its WiFi module.

It binds ``--host:--port`` (default 127.0.0.1:10001), waits for the host's first datagram (the
WiFi module's UDP mode learns its peer that way, spec §1), then streams motor, standard and
custom sensor packets at ``--rate`` Hz to the source address of the most recent host datagram,
one packet per datagram, and executes motor commands on the quad_sim ground robot in
``--world``. Impairments of the robot→host datagrams (loss, duplication, reordering, delay,
corruption) are seeded. Protocol errors received are logged (at most once a second). Prints a
``ready`` line once bound; exits 0 on SIGINT/SIGTERM. No ROS needed.
"""

from __future__ import annotations

import argparse
import math
import random
import select
import signal
import socket
import sys
import time

from quad_sim.ground_sim import GroundRobotSim
from quad_sim.robot_config import load_robot_config
from quad_sim.world import World

from .impairment import ImpairedChannel, ImpairmentSpec
from .robot_emulator import EmulatedPMS5005


def parse_start(text: str):
    try:
        values = [float(v) for v in text.split(',')]
    except ValueError:
        raise argparse.ArgumentTypeError(f'--start must be x,y,yaw, got {text!r}') from None
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f'--start must be three finite numbers x,y,yaw, got {text!r}')
    return tuple(values)


def probability(text: str) -> float:
    value = float(text)
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f'{value} is not a probability in [0, 1]')
    return value


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog='x80sv_emulator', description=__doc__.split('\n\n')[0])
    ap.add_argument('--host', default='127.0.0.1', help='address to bind (default 127.0.0.1)')
    ap.add_argument('--port', type=int, default=10001, help='UDP port (default 10001, the PMS5005 port)')
    ap.add_argument('--world', help='world file (docs/architecture.md §3.5); default: an empty world')
    ap.add_argument('--start', type=parse_start, default=(0.0, 0.0, 0.0), help='start pose x,y,yaw')
    ap.add_argument('--config', help='robot parameter file (default: x80sv_driver config/x80sv.yaml)')
    ap.add_argument('--rate', type=float, default=20.0, help='sensor streaming rate [Hz] (default 20)')
    ap.add_argument('--seed', type=int, default=0, help='seed of sensor noise and impairments')
    ap.add_argument('--loss', type=probability, default=0.0, help='robot→host datagram loss probability')
    ap.add_argument('--duplicate', type=probability, default=0.0, help='duplication probability')
    ap.add_argument('--reorder', type=probability, default=0.0, help='reordering probability')
    ap.add_argument('--delay', type=float, default=0.0, help='one-way delay of robot→host datagrams [s]')
    ap.add_argument('--jitter', type=float, default=0.0, help='extra uniform delay [0, jitter] s')
    ap.add_argument('--corrupt', type=probability, default=0.0, help='probability a datagram gets corrupted bytes')
    ap.add_argument('--rx-loss', type=probability, default=0.0, help='host→robot datagram loss probability')
    ap.add_argument('--strict-modes', action='store_true',
                    help='ignore motion commands that do not match the channel control mode (manual boot default PWM)')
    ap.add_argument('--command-timeout', type=float, default=None,
                    help='stop the wheels after this many seconds without host traffic (default: never)')
    ap.add_argument('--no-sensor-noise', action='store_true', help='noise-free range readings')
    return ap


class EmulatorServer:
    """The UDP side: one socket, the emulated board, the impairment queue and the clock."""

    def __init__(self, args):
        if not (math.isfinite(args.rate) and 0.0 < args.rate <= 200.0):
            raise ValueError(f'--rate must be in (0, 200] Hz, got {args.rate}')
        config = load_robot_config(args.config) if args.config else load_robot_config()
        world = World.load(args.world) if args.world else World()
        sim = GroundRobotSim(world, config, start=args.start, seed=args.seed, step=0.002,
                             sensor_noise=not args.no_sensor_noise)
        self.robot = EmulatedPMS5005(sim, strict_modes=args.strict_modes, command_timeout=args.command_timeout)
        self.out = ImpairedChannel(ImpairmentSpec(args.loss, args.duplicate, args.reorder, args.delay,
                                                  args.jitter, args.corrupt), seed=args.seed)
        self.rx_rng = random.Random(args.seed + 1)
        self.rx_loss = args.rx_loss
        self.period = 1.0 / args.rate
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind((args.host, args.port))
        self.sock.setblocking(False)
        self.address = self.sock.getsockname()
        self.peer = None
        self.stop = False
        self._logged_errors: dict = {}
        self._next_log = 0.0
        self.start_clock(0.0)

    def run(self):
        """Serve in real time until :attr:`stop` is set (by SIGINT/SIGTERM in :func:`main`)."""
        self.start_clock(time.monotonic())
        while not self.stop:
            now = time.monotonic()
            wake = min(self._next_stream, self.out.next_release() or math.inf, now + 0.01)
            try:
                select.select([self.sock], [], [], max(0.0, wake - now))
            except InterruptedError:
                continue
            self.service(time.monotonic())
        self.sock.close()

    def start_clock(self, now: float):
        self._last = now
        self._next_stream = now

    def service(self, now: float):
        """Everything due at ``now``: physics, host datagrams, sensor streaming, delayed sends."""
        self.robot.step(max(0.0, now - self._last))
        self._last = now
        self._receive(now)
        if self.peer is not None and now >= self._next_stream:
            for frame in self.robot.stream_packets():
                self.out.submit(frame, now)
            self._next_stream += self.period
            if self._next_stream < now:            # fell behind (suspended process): resynchronise
                self._next_stream = now + self.period
        for datagram in self.out.due(now):
            self._send(datagram)
        self._log_errors(now)

    def _receive(self, now: float):
        for _ in range(64):
            try:
                data, addr = self.sock.recvfrom(65536)
            except (BlockingIOError, InterruptedError):
                return
            except OSError as exc:         # e.g. ICMP errors reported on the socket
                print(f'x80sv_emulator: receive error: {exc}', file=sys.stderr, flush=True)
                return
            if self.rx_loss and self.rx_rng.random() < self.rx_loss:
                continue
            if addr != self.peer:
                print(f'x80sv_emulator: host {addr[0]}:{addr[1]} connected', flush=True)
                self.peer = addr
            for reply in self.robot.receive(data):
                self.out.submit(reply, now)

    def _send(self, datagram: bytes):
        try:
            self.sock.sendto(datagram, self.peer)
        except OSError as exc:
            print(f'x80sv_emulator: send error: {exc}', file=sys.stderr, flush=True)

    def _log_errors(self, now: float):
        for event in self.robot.events:
            print(f'x80sv_emulator: {event}', flush=True)
        self.robot.events.clear()
        if now < self._next_log:
            return
        errors = self.robot.protocol_errors
        if errors != self._logged_errors:
            new = {k: v - self._logged_errors.get(k, 0) for k, v in errors.items()
                   if v != self._logged_errors.get(k, 0)}
            detail = f'; last: {self.robot.last_error}' if self.robot.last_error else ''
            print(f'x80sv_emulator: protocol errors received: {new} (totals {errors}){detail}', flush=True)
            self._logged_errors = dict(errors)
            self._next_log = now + 1.0


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        server = EmulatorServer(args)
    except (OSError, ValueError) as exc:
        print(f'x80sv_emulator: error: {exc}', file=sys.stderr, flush=True)
        return 1

    def request_stop(_signum, _frame):
        server.stop = True

    signal.signal(signal.SIGINT, request_stop)
    signal.signal(signal.SIGTERM, request_stop)
    host, port = server.address
    print(f'x80sv_emulator ready on {host}:{port} (world {args.world or "empty"}, start {args.start}, '
          f'rate {args.rate} Hz, loss {args.loss})', flush=True)
    server.run()
    print('x80sv_emulator: stopped', flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())

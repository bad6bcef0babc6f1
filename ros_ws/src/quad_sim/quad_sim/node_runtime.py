"""Shared rclpy plumbing for the workspace's nodes (the only non-node module that imports rclpy).

Every package above ``quad_sim`` depends on it, so the Jazzy-specific conventions live here once:

* :func:`run_node` — the ros2/demos shutdown idiom for Jazzy (no ``with rclpy.init()``): exit 0 on
  SIGINT/SIGTERM (``KeyboardInterrupt`` / ``ExternalShutdownException``), call the node's
  ``on_shutdown()`` first (drivers send zero / hover there), then ``rclpy.try_shutdown()``.
* :class:`SimClock` — a simulator that owns time: steps the simulation on a steady-time timer,
  scaled by ``real_time_factor``, and publishes ``/clock`` (docs/architecture.md §3.9).
* :func:`declare` — parameter declaration with a descriptor (description, range, read-only).
"""

from __future__ import annotations

import math
import signal
import sys
import time
from typing import Callable

import rclpy
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg


def declare(node: Node, name: str, default, description: str, *, low=None, high=None,
            read_only: bool = False, additional_constraints: str = ''):
    """Declare a parameter with a descriptor and return its value.

    ``low``/``high`` give an inclusive floating-point or integer range, by the default's type.
    """
    descriptor = ParameterDescriptor(description=description, read_only=read_only,
                                     additional_constraints=additional_constraints)
    if low is not None or high is not None:
        if isinstance(default, bool):
            raise TypeError(f'{name}: a boolean parameter has no range')
        if isinstance(default, int):
            descriptor.integer_range = [IntegerRange(
                from_value=int(low if low is not None else -2**63),
                to_value=int(high if high is not None else 2**63 - 1), step=0)]
        else:
            descriptor.floating_point_range = [FloatingPointRange(
                from_value=float(low if low is not None else -math.inf),
                to_value=float(high if high is not None else math.inf), step=0.0)]
    return node.declare_parameter(name, default, descriptor).value


def run_node(factory: Callable[[], Node], args=None) -> int:
    """Create the node, spin it, and shut down cleanly; returns the process exit code.

    SIGTERM is treated like SIGINT so that a supervisor's escalation still exits 0. A node may
    define ``on_shutdown()`` (send zero velocity, land, flush a file); it runs while the context
    is still valid so that its last messages can go out.
    """
    # rclpy's own handlers would shut the context down before on_shutdown() could publish;
    # take SIGINT/SIGTERM ourselves and leave the spin loop between short waits instead.
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = []
    previous = {sig: signal.signal(sig, lambda signum, _frame: stop.append(signum))
                for sig in (signal.SIGINT, signal.SIGTERM)}
    node = None
    code = 0
    try:
        node = factory()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while not stop and rclpy.ok():
            executor.spin_once(timeout_sec=0.05)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception as exc:  # a clear one-line error, not a traceback, for bad parameters/files
        name = node.get_name() if node is not None else 'node'
        print(f'[{name}] error: {exc}', file=sys.stderr)
        code = 1
    finally:
        if node is not None:
            hook = getattr(node, 'on_shutdown', None)
            if hook is not None:
                try:
                    hook()
                except Exception as exc:  # shutdown must not turn a clean stop into a crash
                    print(f'[{node.get_name()}] shutdown hook failed: {exc}', file=sys.stderr)
            node.destroy_node()
        rclpy.try_shutdown()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return code


class SimClock:
    """Simulation time owned by a simulator node.

    ``step(dt)`` is called from a steady-time timer every ``period`` wall seconds and advances
    simulated time by ``period * real_time_factor`` in steps of ``dt``-sized ticks. When
    ``publish_clock`` is set (default: whenever ``real_time_factor != 1`` or the node uses sim
    time), ``/clock`` is published after every tick so that nodes on ``use_sim_time`` follow.
    """

    def __init__(self, node: Node, tick: float, real_time_factor: float, on_tick: Callable[[float], None],
                 publish_clock: bool | None = None, start_time: float | None = None):
        if tick <= 0 or not math.isfinite(tick):
            raise ValueError(f'simulation tick must be positive, got {tick}')
        if real_time_factor <= 0 or not math.isfinite(real_time_factor):
            raise ValueError(f'real_time_factor must be positive, got {real_time_factor}')
        self.node = node
        self.tick = tick
        self.real_time_factor = real_time_factor
        self.on_tick = on_tick
        uses_sim_time = node.get_parameter('use_sim_time').value
        self.publish_clock = (real_time_factor != 1.0 or uses_sim_time) if publish_clock is None else publish_clock
        # Sim time starts at the wall time of start-up, so stamps stay meaningful in a bag.
        self.time = time.time() if start_time is None else start_time
        self._clock_pub = None
        if self.publish_clock:
            self._clock_pub = node.create_publisher(
                ClockMsg, '/clock', QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._wall_start = time.monotonic()
        self._sim_start = self.time
        self._timer = node.create_timer(tick / real_time_factor, self._on_timer, clock=self._steady)

    def _on_timer(self):
        # Catch up on ticks missed because of scheduling jitter, but never more than 50 at once.
        target = self._sim_start + (time.monotonic() - self._wall_start) * self.real_time_factor
        for _ in range(50):
            if self.time + self.tick > target + 1e-9:
                break
            self.time += self.tick
            self.on_tick(self.time)
            self._publish_clock()
        else:  # far behind: resynchronise instead of spiralling
            self._sim_start, self._wall_start = self.time, time.monotonic()

    def _publish_clock(self):
        if self._clock_pub is not None:
            msg = ClockMsg()
            msg.clock = to_time_msg(self.time)
            self._clock_pub.publish(msg)

    def stamp(self):
        """The current simulated time as a builtin_interfaces/Time."""
        return to_time_msg(self.time)


def to_time_msg(seconds: float):
    from builtin_interfaces.msg import Time
    sec = int(math.floor(seconds))
    nanosec = int(round((seconds - sec) * 1e9))
    if nanosec >= 1_000_000_000:
        sec, nanosec = sec + 1, nanosec - 1_000_000_000
    return Time(sec=sec, nanosec=nanosec)


def from_time_msg(stamp) -> float:
    return stamp.sec + stamp.nanosec * 1e-9

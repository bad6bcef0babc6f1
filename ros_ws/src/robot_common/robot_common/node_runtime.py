"""Shared rclpy plumbing for the workspace's nodes (the only non-node module that imports rclpy).

Every node of the workspace uses it, so the Jazzy-specific conventions live here once:

* :func:`run_node` — the ros2/demos shutdown idiom for Jazzy (no ``with rclpy.init()``): exit 0 on
  SIGINT/SIGTERM (``KeyboardInterrupt`` / ``ExternalShutdownException``), call the node's
  ``on_shutdown()`` first (drivers send zero / hover there), then ``rclpy.try_shutdown()``.
  Its parts, :func:`stop_requests`, :func:`spin_until_stopped` and :func:`shutdown_node`, also
  serve runners with their own error mapping (mcap_bag's record and play).
* :class:`SimClock` — a simulator that owns time: steps the simulation on a steady-time timer,
  scaled by ``real_time_factor``, and publishes ``/clock`` (docs/architecture.md §3.9).
* :func:`declare` — one parameter with a descriptor (description, range, read-only); nodes
  declare their whole table with :class:`robot_common.parameters.NodeSpec` instead, which also
  gives ``--help`` (:func:`run_node` ``spec=``).

Errors and exit codes of every node (:func:`run_node`). Error lines go to stderr and start with
the executable's name (``x80sv_driver_node: error: …``, the basename of ``argv[0]``):

* exit 0 — stopped by SIGINT/SIGTERM or by the node itself;
* exit 2 — usage / configuration: a missing, unreadable or malformed ``--params-file``, ROS
  arguments rcl refuses, or a ``ValueError``/``TypeError``/``FileNotFoundError``/rclpy parameter
  exception raised while the node is constructed (a bad parameter value, a missing or bad world or
  config file). One line each;
* exit 1 — run time: an ``OSError`` while constructing (a socket, a device: one line), or any
  other exception (the full traceback is kept: it is a bug to diagnose, not a user error).

After construction every parameter override the node did not declare (a key in the node's own
section of a params file, or ``-p name:=value``) is reported once at WARN, naming the close match
(``cmd_vel_timout`` → ``cmd_vel_timeout``). Keys in wildcard sections (``/**``) are not reported:
those files are shared by several nodes on purpose.
"""

from __future__ import annotations

import contextlib
import difflib
import math
import os
import signal
import sys
import time
import traceback
from dataclasses import dataclass, field
from typing import Any, Callable, Iterator, Sequence

import yaml

import rclpy
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import NameValidationException, ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg

from robot_common.parameters import NodeSpec, wants_help


def declare(
    node: Node,
    name: str,
    default: Any,
    description: str,
    *,
    low: float | None = None,
    high: float | None = None,
    read_only: bool = False,
    additional_constraints: str = '',
) -> Any:
    """Declare a parameter with a descriptor and return its value.

    ``low``/``high`` give an inclusive floating-point or integer range, by the default's type.
    Returns the value given on the command line or in a params file, else ``default``.
    """
    descriptor = ParameterDescriptor(
        description=description, read_only=read_only, additional_constraints=additional_constraints
    )
    if low is not None or high is not None:
        if isinstance(default, bool):
            raise TypeError(f'{name}: a boolean parameter has no range')
        if isinstance(default, int):
            descriptor.integer_range = [
                IntegerRange(
                    from_value=int(low if low is not None else -(2**63)),
                    to_value=int(high if high is not None else 2**63 - 1),
                    step=0,
                )
            ]
        else:
            descriptor.floating_point_range = [
                FloatingPointRange(
                    from_value=float(low if low is not None else -math.inf),
                    to_value=float(high if high is not None else math.inf),
                    step=0.0,
                )
            ]
    return node.declare_parameter(name, default, descriptor).value


EXIT_RUNTIME = 1
EXIT_USAGE = 2
CONFIGURATION_ERRORS = (ValueError, TypeError, ParameterException, NameValidationException, FileNotFoundError)
"""Exceptions that, raised while a node is constructed, mean bad parameters or files (exit 2):
also a file the user named that does not exist (a world, a config)."""


class ParamsFileError(ValueError):
    """A ``--params-file`` that is missing, unreadable, not YAML or not a ROS parameter file."""


@dataclass
class ParameterSources:
    """The parameter overrides on a command line: per params file, its sections; and ``-p``."""

    files: list[tuple[str, dict[str, dict]]] = field(default_factory=list)
    cli: dict[str, str] = field(default_factory=dict)  # name -> 'node:' prefix ('' for all)


def program_name(args: Sequence[str] | None = None) -> str:
    """The executable's name for error lines: basename of ``args[0]`` (``sys.argv[0]``)."""
    argv = sys.argv if args is None else args
    return os.path.basename(argv[0]) if argv and argv[0] else 'node'


def ros_arguments(args: Sequence[str]) -> list[str]:
    """The tokens inside ``--ros-args … [--]`` sections of a command line."""
    tokens, inside = [], False
    for token in args:
        if token == '--ros-args':
            inside = True
        elif token == '--' and inside:
            inside = False
        elif inside:
            tokens.append(token)
    return tokens


def read_parameter_sources(args: Sequence[str]) -> ParameterSources:
    """Parse and check every ``--params-file`` and ``-p`` of ``args``.

    Returns the overrides by source; raises :class:`ParamsFileError` with a one-line reason for a
    file that does not exist, is not YAML, or is not shaped ``node: {ros__parameters: {...}}``.
    """
    sources = ParameterSources()
    tokens = ros_arguments(args)
    i = 0
    while i < len(tokens):
        token = tokens[i]
        if token == '--params-file':
            if i + 1 >= len(tokens):
                raise ParamsFileError('--params-file needs a file name')
            path = tokens[i + 1]
            sources.files.append((path, _load_params_file(path)))
            i += 2
            continue
        if token in ('-p', '--param'):
            if i + 1 >= len(tokens) or ':=' not in tokens[i + 1]:
                raise ParamsFileError(f'{token} needs NAME:=VALUE')
            target, _sep, _value = tokens[i + 1].partition(':=')
            node, colon, name = target.rpartition(':')
            sources.cli[name] = node if colon else ''
            i += 2
            continue
        i += 1
    return sources


def _load_params_file(path: str) -> dict[str, dict]:
    """{section name (node path): {dotted parameter name: value}} of one params file."""
    if not os.path.exists(path):
        raise ParamsFileError(f'--params-file {path}: no such file')
    if not os.path.isfile(path):
        raise ParamsFileError(f'--params-file {path}: not a file')
    try:
        with open(path, encoding='utf-8') as handle:
            document = yaml.safe_load(handle)
    except OSError as exc:
        raise ParamsFileError(f'--params-file {path}: cannot read it ({exc.strerror})') from None
    except UnicodeDecodeError:
        raise ParamsFileError(f'--params-file {path}: not UTF-8 text') from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, 'problem_mark', None)
        where = f' at line {mark.line + 1}' if mark is not None else ''
        problem = getattr(exc, 'problem', None) or str(exc).splitlines()[0]
        raise ParamsFileError(f'--params-file {path}: not valid YAML ({problem}{where})') from None
    if document is None:
        return {}
    shape = 'node_name: {ros__parameters: {name: value}}'
    if not isinstance(document, dict):
        raise ParamsFileError(f'--params-file {path}: expected a map of {shape}, got a {type(document).__name__}')
    sections: dict[str, dict] = {}

    def walk(node_path: str, value):
        if not isinstance(value, dict):
            raise ParamsFileError(f'--params-file {path}: {node_path or "top level"} must be a map ({shape})')
        if 'ros__parameters' in value:
            params = value['ros__parameters']
            if not isinstance(params, dict):
                raise ParamsFileError(
                    f'--params-file {path}: {node_path}.ros__parameters must be a map of parameter names to values'
                )
            flat: dict[str, object] = {}
            _flatten(path, node_path, '', params, flat)
            sections[node_path] = flat
        for key, child in value.items():
            if key == 'ros__parameters':
                continue
            walk(f'{node_path}/{key}'.replace('//', '/') if node_path else str(key), child)

    for key, value in document.items():
        walk(str(key), value)
    if not sections:
        raise ParamsFileError(f'--params-file {path}: no ros__parameters section ({shape})')
    return sections


def _flatten(path: str, node_path: str, prefix: str, params: dict, out: dict):
    for key, value in params.items():
        name = f'{prefix}{key}'
        if isinstance(value, dict):
            _flatten(path, node_path, name + '.', value, out)
            continue
        if value is None:
            raise ParamsFileError(f'--params-file {path}: {node_path}: parameter {name} has no value')
        if isinstance(value, list):
            kinds = {bool if isinstance(v, bool) else type(v) for v in value}
            if not value or len(kinds) != 1 or not kinds <= {bool, int, float, str}:
                raise ParamsFileError(
                    f'--params-file {path}: {node_path}: parameter {name} must '
                    'be a non-empty list of values of one type (bool, int, '
                    f'float or string), got {value!r}'[:300]
                )
        elif not isinstance(value, (bool, int, float, str)):
            raise ParamsFileError(
                f'--params-file {path}: {node_path}: parameter {name} has an unsupported value {value!r}'[:300]
            )
        out[name] = value


def _section_applies(section: str, node: Node) -> bool | None:
    """True if a params-file section names ``node``; None for a wildcard section."""
    if '*' in section:
        return None
    wanted = section if section.startswith('/') else '/' + section
    full = node.get_fully_qualified_name()
    return wanted in (full, '/' + node.get_name())


def undeclared_overrides(node: Node, sources: ParameterSources) -> list[str]:
    """Warnings for overrides aimed at ``node`` that it did not declare (one per name)."""
    declared = sorted(node.get_parameters_by_prefix('').keys())
    candidates: dict[str, str] = {}
    for path, sections in sources.files:
        for section, params in sections.items():
            if _section_applies(section, node):
                for name in params:
                    candidates.setdefault(name, f'--params-file {path} [{section}]')
    for name, target in sources.cli.items():
        if not target or target in (node.get_name(), node.get_fully_qualified_name()):
            candidates.setdefault(name, '-p')
    warnings = []
    for name, source in candidates.items():
        if node.has_parameter(name) or name.startswith('qos_overrides.'):
            continue
        close = difflib.get_close_matches(name, declared, n=1, cutoff=0.75)
        hint = f" (did you mean '{close[0]}'?)" if close else ''
        warnings.append(f"parameter '{name}' from {source} is not a parameter of this node; ignored{hint}")
    return warnings


def run_node(factory: Callable[[], Node], args: Sequence[str] | None = None, spec: NodeSpec | None = None) -> int:
    """Create the node, spin it, and shut down cleanly; returns the process exit code.

    With ``spec`` (the node's :class:`~robot_common.parameters.NodeSpec`), ``-h``/``--help``
    prints the node's parameters and endpoints and returns 0 before ``rclpy.init``: no node is
    created, no socket is opened.

    Exit codes and error lines as in the module docstring (0 stop, 2 configuration, 1 run
    time). SIGTERM is treated like SIGINT so that a supervisor's escalation still exits 0. A node
    may define ``on_shutdown()`` (send zero velocity, land, flush a file); it runs while the
    context is still valid so that its last messages can go out.
    """
    argv = list(sys.argv if args is None else args)
    prog = program_name(argv)
    if wants_help(argv):
        if spec is None:
            print(f'{prog}: a ROS 2 node; its parameters: ros2 param describe once it runs', file=sys.stdout)
        else:
            sys.stdout.write(spec.help_text(prog))
        return 0
    try:
        sources = read_parameter_sources(argv)
    except ParamsFileError as exc:
        print(f'{prog}: error: {exc}', file=sys.stderr)
        return EXIT_USAGE
    # rclpy's own handlers would shut the context down before on_shutdown() could publish;
    # take SIGINT/SIGTERM ourselves and leave the spin loop between short waits instead.
    try:
        rclpy.init(args=None if args is None else list(args), signal_handler_options=SignalHandlerOptions.NO)
    except Exception as exc:  # rcl refuses the ROS arguments
        lines = [line for line in str(exc).splitlines() if line.strip()]
        print(f'{prog}: error: invalid ROS arguments: {lines[0] if lines else exc!r}', file=sys.stderr)
        return EXIT_USAGE

    def hook_failed(_exc: Exception) -> None:  # shutdown must not turn a clean stop into a crash
        print(f'{prog}: error: shutdown hook failed:', file=sys.stderr)
        traceback.print_exc()

    with stop_requests() as stop:
        node = None
        code = 0
        try:
            try:
                node = factory()
            except CONFIGURATION_ERRORS as exc:  # bad parameter values or files: one line
                print(f'{prog}: error: {exc}', file=sys.stderr)
                code = EXIT_USAGE
            except OSError as exc:  # a socket, a device, a file the OS refused: one line
                print(f'{prog}: error: {exc}', file=sys.stderr)
                code = EXIT_RUNTIME
            if node is not None:
                for warning in undeclared_overrides(node, sources):
                    node.get_logger().warning(warning)
                spin_until_stopped(node, stop)
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        except Exception:  # unexpected: keep the whole traceback for the bug report
            traceback.print_exc()
            code = EXIT_RUNTIME
        finally:
            shutdown_node(node, hook_failed)
    return code


@contextlib.contextmanager
def stop_requests() -> Iterator[list[int]]:
    """Take SIGINT and SIGTERM as requests to stop, for the ``with`` block (Jazzy shutdown idiom).

    rclpy's own handlers would shut the context down before a node's ``on_shutdown()`` could
    publish, so inside the block each signal only appends its number to the yielded list, which
    the spin loop checks between short waits. The previous handlers are restored on leaving.
    Yields that list (empty until a signal arrives).
    """
    stop: list[int] = []
    previous = {
        sig: signal.signal(sig, lambda signum, _frame: stop.append(signum)) for sig in (signal.SIGINT, signal.SIGTERM)
    }
    try:
        yield stop
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def spin_until_stopped(node: Node, stop: list[int], done: Callable[[], bool] = lambda: False) -> None:
    """Spin ``node`` until ``stop`` holds a signal (:func:`stop_requests`), rclpy shuts down, or ``done()``.

    Returns nothing; exceptions of the node's callbacks propagate.
    """
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    while not stop and rclpy.ok() and not done():
        executor.spin_once(timeout_sec=0.05)


def shutdown_node(node: Node | None, hook_failed: Callable[[Exception], None]) -> bool:
    """End a node's life: its ``on_shutdown()`` (if any) while the context is valid, then destroy it.

    Then ``rclpy.try_shutdown()`` (also when ``node`` is None: the factory failed). An exception
    of ``on_shutdown()`` is passed to ``hook_failed`` (called inside the ``except`` block, so it
    may print the traceback) and does not stop the rest. Returns False if the hook raised, else
    True.
    """
    clean = True
    if node is not None:
        hook = getattr(node, 'on_shutdown', None)
        if hook is not None:
            try:
                hook()
            except Exception as exc:
                hook_failed(exc)
                clean = False
        node.destroy_node()
    rclpy.try_shutdown()
    return clean


def clock_started(node: Node) -> bool:
    """Whether the node's clock gives time yet: False under ``use_sim_time`` until the first
    ``/clock`` message (ROS time reads 0 until then), True otherwise.

    An action server must not accept a goal before: the goal would be stamped 0, and at the first
    ``/clock`` (a simulator's time starts at the wall time of its start-up) rclpy's action server
    would find the finished goal some 1.8e9 s old and drop its result, so a client asking for it
    gets STATUS_UNKNOWN.
    """
    return node.get_clock().now().nanoseconds > 0


class SimClock:
    """Simulation time owned by a simulator node.

    ``step(dt)`` is called from a steady-time timer every ``period`` wall seconds and advances
    simulated time by ``period * real_time_factor`` in steps of ``dt``-sized ticks. When
    ``publish_clock`` is set (default: whenever ``real_time_factor != 1`` or the node uses sim
    time), ``/clock`` is published after every tick so that nodes on ``use_sim_time`` follow.
    """

    def __init__(
        self,
        node: Node,
        tick: float,
        real_time_factor: float,
        on_tick: Callable[[float], None],
        publish_clock: bool | None = None,
        start_time: float | None = None,
    ):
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
                ClockMsg, '/clock', QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
            )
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

    def stamp(self) -> Any:
        """The current simulated time as a builtin_interfaces/Time."""
        return to_time_msg(self.time)


def to_time_msg(seconds: float) -> Any:
    """A builtin_interfaces/Time for ``seconds`` (nanoseconds rounded, carried into sec at 1e9)."""
    from builtin_interfaces.msg import Time

    sec = int(math.floor(seconds))
    nanosec = int(round((seconds - sec) * 1e9))
    if nanosec >= 1_000_000_000:
        sec, nanosec = sec + 1, nanosec - 1_000_000_000
    return Time(sec=sec, nanosec=nanosec)


def from_time_msg(stamp: Any) -> float:
    """Seconds of a builtin_interfaces/Time (or anything with ``sec`` and ``nanosec``)."""
    return stamp.sec + stamp.nanosec * 1e-9

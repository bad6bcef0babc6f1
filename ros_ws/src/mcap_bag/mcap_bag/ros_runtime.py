"""The Jazzy shutdown idiom for this package's nodes (bag errors map to exit codes here).

:func:`run` inits rclpy without its signal handlers, treats SIGINT and SIGTERM as "stop", spins
until then (or until the node says it is done), calls ``node.on_shutdown()`` while the context
is still valid, and returns the exit code:

* 0 on a clean stop;
* 2 with one ``<tool>: error: …`` line for a usage error (:class:`UsageError`, bad ROS arguments
  such as a missing ``--params-file``);
* 1 with one such line for a run-time failure (:class:`BagError`, an ``OSError``), or with the
  full traceback for anything unexpected (a bug must stay diagnosable).

A node reports a failure of its own thread through ``node.error`` (a :class:`BagError`) or
``node.exit_code``.
"""

from __future__ import annotations

import sys
import traceback
from typing import TYPE_CHECKING, Any, Callable

if TYPE_CHECKING:  # rclpy is imported when a node starts, not for --help
    from rclpy.node import Node

from .errors import BagError, UsageError


def _first_line(exc: BaseException) -> str:
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
    return lines[0] if lines else type(exc).__name__


def _load_yaml_option(option: str, path: str) -> Any:
    """The YAML document in the file ``path`` given to ``option``; returns what yaml.safe_load returns.

    Raises UsageError (one line naming the option and the file) for a file that cannot be read or
    is not valid YAML.
    """
    import yaml

    try:
        with open(path, encoding='utf-8') as handle:
            return yaml.safe_load(handle)
    except OSError as exc:
        raise UsageError(f'{option} {path}: {exc.strerror}') from None
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise UsageError(f'{option} {path}: not valid YAML ({first})') from None


def check_params_files(args) -> None:
    """UsageError for a ``--params-file`` that is missing or not a YAML map (rcl would raise)."""
    tokens = list(args or ())
    for i, token in enumerate(tokens[:-1]):
        if token != '--params-file':
            continue
        path = tokens[i + 1]
        document = _load_yaml_option('--params-file', path)
        if not isinstance(document, dict):
            raise UsageError(f'--params-file {path}: expected a map of node names to {{ros__parameters: {{...}}}}')


def run(factory: Callable[[], Node], args=None, name: str = 'mcap_bag', spec=None) -> int:
    """Run the node made by ``factory`` until stopped or done; returns the exit code (above).

    With ``spec`` (a :class:`robot_common.parameters.NodeSpec`), ``-h``/``--help`` prints the
    node's parameters and topics and returns 0 without initialising rclpy.
    """
    if spec is not None:
        from robot_common.parameters import wants_help

        if wants_help(list(sys.argv if args is None else args)):
            sys.stdout.write(spec.help_text(name))
            return 0
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.signals import SignalHandlerOptions
    from robot_common.node_runtime import shutdown_node, spin_until_stopped, stop_requests

    try:
        check_params_files(args if args is not None else sys.argv)
    except UsageError as exc:
        print(f'{name}: error: {exc}', file=sys.stderr)
        return 2
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except Exception as exc:  # rcl refuses the ROS arguments (params file, remap, log level)
        print(f'{name}: error: invalid ROS arguments: {_first_line(exc)}', file=sys.stderr)
        return 2

    def hook_failed(exc: Exception) -> None:
        if isinstance(exc, BagError):
            print(f'{name}: error while shutting down: {exc}', file=sys.stderr)
        else:
            traceback.print_exc()

    with stop_requests() as stop:
        node = None
        code = 0
        try:
            node = factory()
            spin_until_stopped(node, stop, done=lambda: getattr(node, 'done', False))
            code = getattr(node, 'exit_code', 0)
            error = getattr(node, 'error', None)
            if error is not None:
                print(f'{name}: error: {error}', file=sys.stderr)
                code = code or 1
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        except UsageError as exc:
            print(f'{name}: error: {exc}', file=sys.stderr)
            code = 2
        except (BagError, OSError) as exc:
            print(f'{name}: error: {exc}', file=sys.stderr)
            code = 1
        except Exception:  # a bug: keep the traceback
            traceback.print_exc()
            code = 1
        finally:
            if not shutdown_node(node, hook_failed):
                code = code or 1
    return code


def message_class(type_name: str):
    """The rclpy message class of ``pkg/msg/Type``; BagError if it is not installed."""
    import importlib

    from .msg_definitions import split_type

    package, name = split_type(type_name)
    try:
        module = importlib.import_module(f'{package}.msg')
        return getattr(module, name)
    except (ImportError, AttributeError):
        raise BagError(f'unknown message type {type_name!r} (package {package} not installed)') from None


def qos_to_profile(qos) -> dict:
    """An rclpy QoSProfile (e.g. from get_publishers_info_by_topic) as a rosbag2 profile dict."""
    from .qos_yaml import make_profile

    def policy(value, default):
        name = getattr(value, 'name', None)
        return name.lower() if name else default

    return make_profile(
        history=policy(qos.history, 'unknown'),
        depth=qos.depth,
        reliability=policy(qos.reliability, 'unknown'),
        durability=policy(qos.durability, 'unknown'),
        deadline_ns=qos.deadline.nanoseconds,
        lifespan_ns=qos.lifespan.nanoseconds,
        liveliness=policy(qos.liveliness, 'unknown'),
        lease_ns=qos.liveliness_lease_duration.nanoseconds,
        avoid_ros_namespace_conventions=qos.avoid_ros_namespace_conventions,
    )


def profile_to_qos(reliability: str, durability: str, depth: int, keep_all: bool = False):
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_ALL if keep_all else HistoryPolicy.KEEP_LAST,
        depth=max(1, int(depth)),
        reliability=(ReliabilityPolicy.RELIABLE if reliability == 'reliable' else ReliabilityPolicy.BEST_EFFORT),
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if durability == 'transient_local' else DurabilityPolicy.VOLATILE),
    )


def load_qos_overrides(path: str | None) -> dict:
    """``{topic: rclpy QoSProfile}`` from a ``--qos-profile-overrides-path`` file ({} if None).

    Raises UsageError (one line) for a missing file, invalid YAML or an invalid profile.
    """
    if not path:
        return {}
    from rclpy.duration import Duration
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy

    from .qos_yaml import parse_qos_overrides

    option = '--qos-profile-overrides-path'
    document = _load_yaml_option(option, path)
    try:
        overrides = parse_qos_overrides(document, f'{option} {path}')
    except BagError as exc:
        raise UsageError(str(exc)) from None
    enums = {
        'history': HistoryPolicy,
        'reliability': ReliabilityPolicy,
        'durability': DurabilityPolicy,
        'liveliness': LivelinessPolicy,
    }
    result = {}
    for topic, profile in overrides.items():
        kwargs: dict[str, Any] = {'history': HistoryPolicy.KEEP_LAST, 'depth': 10}
        for key, value in profile.items():
            if key in enums:
                kwargs[key] = enums[key][value.upper()]
            elif key in ('deadline', 'lifespan', 'liveliness_lease_duration'):
                kwargs[key] = Duration(nanoseconds=value)
            else:
                kwargs[key] = value
        if kwargs['history'] == HistoryPolicy.KEEP_LAST and kwargs['depth'] == 0:
            kwargs['depth'] = 1
        result[topic] = QoSProfile(**kwargs)
    return result

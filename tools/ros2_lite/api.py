"""What every verb shares: the hidden command-line node, waiting for the graph to be discovered
(there is no ros2 daemon on the PyPI route), name handling and QoS chosen from the publishers."""

from __future__ import annotations

import os
import time
from contextlib import contextmanager
from typing import Callable, Iterator

#: How long a verb waits for a named node, topic, service or action to be discovered.
DISCOVERY_TIMEOUT_S = 5.0


class VerbError(RuntimeError):
    """A runtime failure of a verb: printed as one line, exit code 1."""


def is_hidden_name(name: str) -> bool:
    """ROS hidden names: a path component starting with an underscore."""
    return any(part.startswith('_') for part in name.split('/') if part)


def full_name(name: str) -> str:
    return name if name.startswith('/') else '/' + name


@contextmanager
def cli_node(spin_time: float = 0.5, name: str = 'ros2cli') -> Iterator:
    """A hidden rclpy node on the environment's domain; the graph has been spun for ``spin_time``
    seconds and until it stopped changing for 1 s (at most 4 s), so lists are complete. With
    ``spin_time`` 0 there is no settling: the verb waits for the one name it needs."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    context = rclpy.Context()
    rclpy.init(context=context, args=[])
    node = rclpy.create_node(
        f'_{name}_{os.getpid()}', context=context, start_parameter_services=False, enable_rosout=False
    )
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    node.executor_for_cli = executor  # type: ignore[attr-defined]  # as ros2cli's DirectNode offers it
    try:
        if spin_time > 0:
            settle_graph(node, executor, spin_time)
        yield node
    finally:
        executor.shutdown(timeout_sec=0.5)
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def _graph_signature(node) -> tuple:
    # Endpoints are discovered after their participant: count them per topic, not just the names.
    topics = sorted((n, tuple(t)) for n, t in node.get_topic_names_and_types())
    return (
        tuple(sorted(node.get_node_names_and_namespaces())),
        tuple((n, t, node.count_publishers(n), node.count_subscribers(n)) for n, t in topics),
        tuple(sorted(n for n, _ in node.get_service_names_and_types())),
    )


def settle_graph(
    node, executor, spin_time: float, quiet_s: float = 1.0, empty_s: float = 2.0, limit_s: float = 4.0
) -> None:
    """Spin at least ``spin_time``, then until the graph has not changed for ``quiet_s``; while no
    other node is known, wait up to ``empty_s`` (discovery takes longer on a loaded machine)."""
    start = time.monotonic()
    signature = None
    changed = start
    own = (node.get_name(), node.get_namespace())
    while True:
        executor.spin_once(timeout_sec=0.05)
        now = time.monotonic()
        current = _graph_signature(node)
        if current != signature:
            signature, changed = current, now
        elapsed = now - start
        others = any(entry != own for entry in current[0])
        if elapsed >= max(limit_s, spin_time):
            return
        if elapsed >= spin_time and now - changed >= quiet_s and (others or elapsed >= empty_s):
            return


def wait_for(node, condition: Callable[[], object], timeout: float = DISCOVERY_TIMEOUT_S):
    """Spin until ``condition()`` is truthy (returned) or the deadline passes (None)."""
    deadline = time.monotonic() + timeout
    while True:
        value = condition()
        if value:
            return value
        if time.monotonic() >= deadline:
            return None
        node.executor_for_cli.spin_once(timeout_sec=0.05)


def node_names(node, include_hidden: bool = False) -> list[str]:
    names = []
    for name, namespace in node.get_node_names_and_namespaces():
        full = namespace.rstrip('/') + '/' + name
        if include_hidden or not is_hidden_name(full):
            names.append(full)
    return sorted(set(names))


def find_node(node, wanted: str, timeout: float = DISCOVERY_TIMEOUT_S) -> tuple[str, str]:
    """(name, namespace) of the node ``wanted`` (full name); raises VerbError if not discovered."""
    wanted = full_name(wanted)

    def lookup():
        for name, namespace in node.get_node_names_and_namespaces():
            if namespace.rstrip('/') + '/' + name == wanted:
                return name, namespace
        return None

    found = wait_for(node, lookup, timeout)
    if not found:
        raise VerbError(f"Unable to find node '{wanted}'")
    return found


def topic_types(node, topic: str, timeout: float = DISCOVERY_TIMEOUT_S) -> list[str] | None:
    """Types of ``topic`` once it is discovered, or None at the deadline."""
    return wait_for(node, lambda: dict(node.get_topic_names_and_types()).get(topic), timeout)


def choose_qos(node, topic: str, reliability: str | None, durability: str | None, depth: int = 10):
    """QoS for a subscription that matches every publisher of ``topic``, as ros2cli chooses it:
    reliable only if every publisher is reliable, transient local only if every publisher is
    (so latched samples arrive); explicit options win."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    publishers = node.get_publishers_info_by_topic(topic)
    if reliability is None:
        reliable = publishers and all(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE for p in publishers)
        reliability = 'reliable' if reliable else 'best_effort'
    if durability is None:
        latched = publishers and all(p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in publishers)
        durability = 'transient_local' if latched else 'volatile'
    return QoSProfile(depth=depth, reliability=RELIABILITY[reliability](), durability=DURABILITY[durability]())


def _policy(enum_name: str, member: str):
    def get():
        import rclpy.qos

        return getattr(getattr(rclpy.qos, enum_name), member)

    return get


RELIABILITY = {
    'reliable': _policy('ReliabilityPolicy', 'RELIABLE'),
    'best_effort': _policy('ReliabilityPolicy', 'BEST_EFFORT'),
    'system_default': _policy('ReliabilityPolicy', 'SYSTEM_DEFAULT'),
}
DURABILITY = {
    'volatile': _policy('DurabilityPolicy', 'VOLATILE'),
    'transient_local': _policy('DurabilityPolicy', 'TRANSIENT_LOCAL'),
    'system_default': _policy('DurabilityPolicy', 'SYSTEM_DEFAULT'),
}


def add_qos_arguments(parser, what: str) -> None:
    parser.add_argument('--qos-depth', type=int, default=None, help=f'queue size of the {what}')
    parser.add_argument(
        '--qos-reliability',
        choices=sorted(RELIABILITY),
        default=None,
        help=f'reliability of the {what} (default: chosen to match the publishers)'
        if what == 'subscription'
        else f'reliability of the {what} (default: reliable)',
    )
    parser.add_argument(
        '--qos-durability',
        choices=sorted(DURABILITY),
        default=None,
        help=f'durability of the {what} (default: chosen to match the publishers)'
        if what == 'subscription'
        else f'durability of the {what} (default: volatile)',
    )


def add_spin_time(parser) -> None:
    parser.add_argument(
        '--spin-time', type=float, default=0.5, help='time to spin while discovering the graph (default: 0.5 s)'
    )

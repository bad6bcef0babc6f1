"""The workspace's QoS profiles, by name: one place, so a topic's two ends cannot disagree.

Every node builds its publishers and subscriptions from these names (``profile('command')``), and
the interface tables (:class:`robot_common.parameters.TopicSpec`) name them, so ``--help``, the
drop-in tests and the nodes read the same table.

* ``reliable`` — KEEP_LAST 10, RELIABLE, VOLATILE: data streams and events (odometry, ranges,
  diagnostics, take-off/land requests); the default of rclpy's ``create_publisher(…, 10)``.
* ``command`` — KEEP_LAST 10, BEST_EFFORT, VOLATILE, for *subscriptions* to velocity commands
  (``cmd_vel``): a best-effort subscription matches both reliable publishers (teleop_twist_keyboard,
  Nav2's controller_server, ``ros2 topic pub``) and best-effort ones, while a reliable subscription
  silently ignores best-effort publishers. Stale commands are caught by the drivers' watchdogs, so
  redelivery buys nothing for a periodic stream.
* ``state`` — KEEP_LAST 1, RELIABLE, TRANSIENT_LOCAL ("latched"): the current value of a state
  (flight state, navigation mode, a goal, the robot description, world markers) that a late
  subscriber must receive.
* ``sensor`` — KEEP_LAST 5, BEST_EFFORT, VOLATILE: rclpy's ``qos_profile_sensor_data``.
* ``tf`` / ``tf_static`` — tf2_ros's broadcaster profiles (KEEP_LAST 100 RELIABLE VOLATILE; KEEP_LAST 1
  RELIABLE TRANSIENT_LOCAL).
* ``clock`` — KEEP_LAST 10, RELIABLE: ``/clock`` from a simulator or a player.
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy


def _profile(
    depth: int, reliability: ReliabilityPolicy, durability: DurabilityPolicy = DurabilityPolicy.VOLATILE
) -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=reliability, durability=durability)


PROFILES: dict[str, QoSProfile] = {
    'reliable': _profile(10, ReliabilityPolicy.RELIABLE),
    'command': _profile(10, ReliabilityPolicy.BEST_EFFORT),
    'state': _profile(1, ReliabilityPolicy.RELIABLE, DurabilityPolicy.TRANSIENT_LOCAL),
    'sensor': _profile(5, ReliabilityPolicy.BEST_EFFORT),
    'tf': _profile(100, ReliabilityPolicy.RELIABLE),
    'tf_static': _profile(1, ReliabilityPolicy.RELIABLE, DurabilityPolicy.TRANSIENT_LOCAL),
    'clock': _profile(10, ReliabilityPolicy.RELIABLE),
}

RELIABLE = PROFILES['reliable']
COMMAND = PROFILES['command']
STATE = PROFILES['state']
SENSOR = PROFILES['sensor']
TF = PROFILES['tf']
TF_STATIC = PROFILES['tf_static']
CLOCK = PROFILES['clock']


def profile(name: str) -> QoSProfile:
    """The profile called ``name``; raises KeyError naming the known profiles."""
    try:
        return PROFILES[name]
    except KeyError:
        raise KeyError(f'unknown QoS profile {name!r} (known: {", ".join(PROFILES)})') from None


def describe(name: str) -> str:
    """A short human description of a profile, e.g. ``reliable, volatile, depth 10``."""
    qos = profile(name)
    reliability = 'reliable' if qos.reliability == ReliabilityPolicy.RELIABLE else 'best effort'
    durability = 'transient local' if qos.durability == DurabilityPolicy.TRANSIENT_LOCAL else 'volatile'
    return f'{reliability}, {durability}, depth {qos.depth}'

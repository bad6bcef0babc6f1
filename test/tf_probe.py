"""An independent TF listener for graph tests: only tf2_msgs/geometry_msgs/std_msgs, tf2's QoS.

It does not use quad_sim's publisher code, so a test built on it checks what a real tf2 listener
(rviz, Foxglove, robot_localization) would receive: /tf with tf2_ros's listener QoS (depth 100,
reliable, volatile), /tf_static with the static listener's (depth 100, reliable, transient
local), robot_description as robot_state_publisher offers it (depth 1, transient local).
"""

from __future__ import annotations

import math

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

TF_LISTENER = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
STATIC_LISTENER = QoSProfile(
    depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


class TfProbe:
    """Collectors on /tf, /tf_static and ``<namespace>/robot_description``."""

    def __init__(self, probe, namespace: str = ''):
        self.tf = probe.subscribe(TFMessage, '/tf', TF_LISTENER)
        self.static = probe.subscribe(TFMessage, '/tf_static', STATIC_LISTENER)
        self.description = probe.subscribe(String, f'{namespace}/robot_description', LATCHED)

    def wait_dynamic(self, parent: str, child: str, count: int = 1, timeout: float = 30.0) -> list:
        """The first ``count`` transforms ``parent`` → ``child`` received on /tf."""
        found = []

        def has(msg):
            return any(t.header.frame_id == parent and t.child_frame_id == child for t in msg.transforms)

        for msg in self.tf.wait(count, timeout, has):
            found += [t for t in msg.transforms if t.header.frame_id == parent and t.child_frame_id == child]
        return found

    def wait_static(self, children: set[str], timeout: float = 30.0) -> dict:
        """{child frame: TransformStamped} from the one /tf_static message that names every child."""

        def covers(msg):
            return children <= {t.child_frame_id for t in msg.transforms}

        msg = self.static.wait(1, timeout, covers)[-1]
        return {t.child_frame_id: t for t in msg.transforms if t.child_frame_id in children}

    def wait_description(self, timeout: float = 30.0) -> str:
        return self.description.wait(1, timeout)[-1].data


def static_fields(transform) -> tuple:
    """A static transform field by field: parent, child, translation, rotation (rounded to 1e-9)."""
    t, q = transform.transform.translation, transform.transform.rotation
    return (
        transform.header.frame_id,
        transform.child_frame_id,
        *(round(v, 9) for v in (t.x, t.y, t.z, q.x, q.y, q.z, q.w)),
    )


def is_unit(transform) -> bool:
    q = transform.transform.rotation
    return math.isclose(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w, 1.0, abs_tol=1e-9)

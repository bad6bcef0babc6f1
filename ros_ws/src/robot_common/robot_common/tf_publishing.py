"""TF and robot_description publishing for the robot nodes, without tf2_ros.

:class:`FramePublisher` gives a node tf2's conventions (geometry2 jazzy):

* ``/tf`` (tf2_msgs/TFMessage): KEEP_LAST 100, RELIABLE, VOLATILE, as tf2_ros's
  TransformBroadcaster; the node calls :meth:`FramePublisher.publish_odometry` with each
  odometry sample (``odom`` → ``base_link``, the odometry's stamp).
* ``/tf_static``: KEEP_LAST 1, RELIABLE, TRANSIENT_LOCAL. Depth 1 means one message must carry
  every fixed transform of the robot, so it is published once, whole, at construction.
* ``robot_description`` (std_msgs/String, relative to the node's namespace): depth 1, transient
  local, as robot_state_publisher.

Parameters (declared here unless the node's NodeSpec declares them first): ``publish_tf``
(bool, true; false when a localisation node owns odom → base_link: the static frames and the
description are still published) and
``frame_prefix`` (string, ""), prepended verbatim to every frame id, robot_state_publisher's
rule (give the trailing ``/`` yourself: ``ardrone_a/``). Frame ids never start with ``/``.
"""

from __future__ import annotations

import math
from typing import Any, Iterable, Sequence

from geometry_msgs.msg import TransformStamped
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

from robot_common.node_runtime import declare
from robot_common.robot_description import BASE_FRAME, ODOM_FRAME, FixedTransform

TF_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=100,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
TF_STATIC_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
DESCRIPTION_QOS = TF_STATIC_QOS


def check_frame_prefix(prefix: str) -> str:
    """Return ``prefix`` if it makes valid tf2 frame ids; raises ValueError otherwise."""
    if prefix.startswith('/'):
        raise ValueError(
            f"frame_prefix {prefix!r} must not start with '/' (tf2 rejects such frame ids); use {prefix.lstrip('/')!r}"
        )
    if any(c.isspace() for c in prefix):
        raise ValueError(f'frame_prefix {prefix!r} must not contain white space')
    return prefix


def _declared_or(node: Node, name: str, default, description: str):
    """The value of ``name`` if the node declared it already (in its NodeSpec), else declare it read-only."""
    if node.has_parameter(name):
        return node.get_parameter(name).value
    return declare(node, name, default, description, read_only=True)


class FramePublisher:
    """``/tf``, ``/tf_static`` and ``robot_description`` of one robot node."""

    def __init__(self, node: Node, static_transforms: Sequence[FixedTransform], urdf: str):
        self.node = node
        self.publish_tf = bool(
            _declared_or(
                node,
                'publish_tf',
                True,
                'broadcast odom -> base_link on /tf at the odometry rate (false when '
                'a localisation node owns that transform)',
            )
        )
        self.prefix = check_frame_prefix(
            _declared_or(
                node,
                'frame_prefix',
                '',
                'prepended verbatim to every frame id (robot_state_publisher rule), e.g. "ardrone_a/"',
            )
        )
        self.odom_frame = self.frame(ODOM_FRAME)
        self.base_frame = self.frame(BASE_FRAME)
        self.static_transforms = list(static_transforms)
        self.transforms_sent = 0
        self._tf_pub = node.create_publisher(TFMessage, '/tf', TF_QOS) if self.publish_tf else None
        self._static_pub = node.create_publisher(TFMessage, '/tf_static', TF_STATIC_QOS)
        self._description_pub = node.create_publisher(String, 'robot_description', DESCRIPTION_QOS)
        self._static_pub.publish(self.static_message(node.get_clock().now().to_msg()))
        self._description_pub.publish(String(data=urdf))

    def frame(self, name: str) -> str:
        """The frame id ``name`` as this node publishes it (with ``frame_prefix``)."""
        return self.prefix + name

    def static_message(self, stamp: Any) -> TFMessage:
        """Every fixed transform of the robot in one TFMessage (frame ids prefixed)."""
        return TFMessage(
            transforms=[
                self._stamped(stamp, t.parent, t.child, t.translation, t.rotation) for t in self.static_transforms
            ]
        )

    def _stamped(
        self, stamp, parent: str, child: str, translation: Iterable[float], rotation: Iterable[float]
    ) -> TransformStamped:
        msg = TransformStamped()
        msg.header.stamp = stamp
        msg.header.frame_id = self.frame(parent)
        msg.child_frame_id = self.frame(child)
        t = msg.transform.translation
        t.x, t.y, t.z = (float(v) for v in translation)
        q = msg.transform.rotation
        q.x, q.y, q.z, q.w = (float(v) for v in rotation)
        return msg

    def publish_odometry(self, odometry: Any) -> bool:
        """Broadcast ``odom`` → ``base_link`` from a nav_msgs/Odometry (its stamp and pose).

        Returns False (nothing sent) when ``publish_tf`` is off or the pose is not finite: tf2
        rejects NaN transforms, so they never reach /tf.
        """
        if self._tf_pub is None:
            return False
        pose = odometry.pose.pose
        translation = (pose.position.x, pose.position.y, pose.position.z)
        rotation = (pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w)
        if not all(math.isfinite(v) for v in (*translation, *rotation)):
            return False
        msg = TransformStamped()
        msg.header.stamp = odometry.header.stamp
        msg.header.frame_id = odometry.header.frame_id
        msg.child_frame_id = odometry.child_frame_id
        t = msg.transform.translation
        t.x, t.y, t.z = translation
        q = msg.transform.rotation
        q.x, q.y, q.z, q.w = rotation
        self._tf_pub.publish(TFMessage(transforms=[msg]))
        self.transforms_sent += 1
        return True

"""``demo_publisher``: a node publishing the demo topics with deterministic contents.

Publishes Odometry, Range (with variance), Twist, Imu, String, Float64 and DiagnosticArray on
``odom``, ``range``, ``cmd_vel``, ``imu``, ``chatter``, ``altitude``, ``diagnostics``; message
``k`` of each topic has the fields of :func:`mcap_bag.demo_content.content` ``(type, k)``.
Parameters: ``rate`` (Hz, messages per topic per second), ``count`` (messages per topic, 0 =
until SIGINT), ``wait_for_subscribers`` (wait until every publisher has this many subscribers
before the first message, 0 = don't), ``wait_timeout`` (s). Publishers are reliable with a queue
as deep as ``depth``. Exits 0 after ``count`` messages per topic.
"""

from __future__ import annotations

import importlib
import sys
import time

from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from robot_common.parameters import TopicSpec, load_node_spec

from .demo_content import TOPICS, content
from .ros_runtime import message_class, run

#: Parameters: ``node_specs/demo_publisher.yaml``; one publisher per demo topic.
SPEC = load_node_spec('mcap_bag', 'demo_publisher').extended(
    topics=(
        TopicSpec(topic, type_name, 'pub', 'reliable', 'reliable, queue depth = the depth parameter')
        for topic, type_name in TOPICS
    )
)


def fill(msg, fields: dict):
    """Set ``msg``'s fields from a nested dict (nested messages, sequences, byte fields)."""
    types = msg.get_fields_and_field_types()
    for name, value in fields.items():
        field_type = types[name]
        if isinstance(value, dict):
            fill(getattr(msg, name), value)
        elif isinstance(value, list) and value and isinstance(value[0], dict):
            element = field_type.split('<', 1)[1].rstrip('>').split(',')[0]
            package, type_name = element.split('/')
            cls = getattr(importlib.import_module(f'{package}.msg'), type_name)
            items = []
            for item in value:
                sub = cls()
                fill(sub, item)
                items.append(sub)
            setattr(msg, name, items)
        elif field_type == 'octet':
            setattr(msg, name, bytes([value]))
        else:
            setattr(msg, name, value)
    return msg


class DemoPublisher(Node):
    def __init__(self):
        super().__init__('demo_publisher')
        values = SPEC.declare(self)
        self.rate = values['rate']
        self.count = values['count']
        self.wait_for_subscribers = values['wait_for_subscribers']
        self.wait_timeout = values['wait_timeout']
        depth = values['depth']
        qos = QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE)
        self._demo_topics = [
            (type_name, message_class(type_name), self.create_publisher(message_class(type_name), topic, qos))
            for topic, type_name in TOPICS
        ]
        self.k = 0
        self.done = False
        self._waiting_since = time.monotonic()
        self._timer = self.create_timer(1.0 / self.rate, self._tick, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(
            f'publishing {len(self._demo_topics)} topics at {self.rate} Hz, count {self.count}; ready'
        )

    def _tick(self):
        if self.done:
            return
        if self.k == 0 and self.wait_for_subscribers:
            matched = all(
                pub.get_subscription_count() >= self.wait_for_subscribers for _t, _c, pub in self._demo_topics
            )
            if not matched:
                if time.monotonic() - self._waiting_since < self.wait_timeout:
                    return
                self.get_logger().warning('subscribers missing; publishing anyway')
        if self.k == 0:
            self.get_logger().info('publishing')
        for type_name, cls, pub in self._demo_topics:
            pub.publish(fill(cls(), content(type_name, self.k)))
        self.k += 1
        if self.count and self.k >= self.count:
            started = time.monotonic()
            for _t, _c, pub in self._demo_topics:  # reliable: let the last messages arrive
                pub.wait_for_all_acked(Duration(seconds=5.0))
            self.get_logger().info(
                f'published {self.k} messages per topic (acknowledged after {time.monotonic() - started:.2f} s)'
            )
            self.done = True


def main(args=None):
    sys.exit(run(DemoPublisher, args=args, name='demo_publisher', spec=SPEC))

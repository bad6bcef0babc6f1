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

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from .demo_content import TOPICS, content
from .ros_runtime import message_class, run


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


def _descriptor(description, low=None, high=None, integer=False):
    descriptor = ParameterDescriptor(description=description)
    if integer:
        descriptor.integer_range = [IntegerRange(from_value=int(low), to_value=int(high), step=0)]
    else:
        descriptor.floating_point_range = [FloatingPointRange(from_value=float(low),
                                                              to_value=float(high), step=0.0)]
    return descriptor


class DemoPublisher(Node):
    def __init__(self):
        super().__init__('demo_publisher')
        self.rate = self.declare_parameter(
            'rate', 20.0, _descriptor('messages per topic per second', 0.1, 10000.0)).value
        self.count = self.declare_parameter(
            'count', 0, _descriptor('messages per topic; 0 = until stopped', 0, 10**9, True)).value
        self.wait_for_subscribers = self.declare_parameter(
            'wait_for_subscribers', 0,
            _descriptor('subscribers every topic needs before publishing starts', 0, 100, True)).value
        self.wait_timeout = self.declare_parameter(
            'wait_timeout', 20.0, _descriptor('give up waiting for subscribers after (s)', 0.0, 3600.0)).value
        depth = self.declare_parameter(
            'depth', 1000, _descriptor('publisher queue depth', 1, 100000, True)).value
        qos = QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE)
        self._demo_topics = [(type_name, message_class(type_name), self.create_publisher(
            message_class(type_name), topic, qos)) for topic, type_name in TOPICS]
        self.k = 0
        self.done = False
        self._waiting_since = time.monotonic()
        self._timer = self.create_timer(1.0 / self.rate, self._tick,
                                        clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(
            f'publishing {len(self._demo_topics)} topics at {self.rate} Hz, count {self.count}; ready')

    def _tick(self):
        if self.done:
            return
        if self.k == 0 and self.wait_for_subscribers:
            matched = all(pub.get_subscription_count() >= self.wait_for_subscribers
                          for _t, _c, pub in self._demo_topics)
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
            self.get_logger().info(f'published {self.k} messages per topic '
                                   f'(acknowledged after {time.monotonic() - started:.2f} s)')
            self.done = True


def main(args=None):
    sys.exit(run(DemoPublisher, args=args, name='demo_publisher'))

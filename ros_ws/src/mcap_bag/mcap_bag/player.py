"""The ``play`` node: republishes a bag's serialized messages with the recorded timing.

A playback thread walks the bag in log-time order and publishes each message's raw CDR bytes
(``publisher.publish(bytes)``) on its (possibly remapped) topic at
``start + (log_time - bag_start - offset) / rate`` on the monotonic clock, optionally publishing
``/clock`` with the bag time; the main thread spins the node. Publishers use the recorded QoS
(reliable / transient_local only if every recorded publisher offered it) with a deep queue.
Before the first message it waits up to ``wait_for_subscribers`` seconds until every publisher
has a subscriber (plus an optional fixed ``delay``), and before exiting until reliable data is
acknowledged.
"""

from __future__ import annotations

import math
import threading
import time
import traceback

from rclpy.duration import Duration
from rclpy.node import Node

from .bag_reader import BagReader
from .errors import BagError, UsageError
from .qos_yaml import adapt_to_offers
from .ros_runtime import message_class, profile_to_qos

CLOCK_PERIOD_S = 0.025  # 40 Hz, ros2 bag play's default --clock rate


class Player(Node):
    def __init__(self, reader: BagReader, *, rate: float = 1.0, topics=None, remaps=None,
                 start_offset: float = 0.0, loop: bool = False, clock: bool = False,
                 wait_for_subscribers: float = 1.0, delay: float = 0.0, queue_depth: int = 1000):
        super().__init__('mcap_bag_player')
        if not (math.isfinite(rate) and rate > 0.0):
            raise UsageError(f'--rate must be a positive number, got {rate}')
        if not (math.isfinite(start_offset) and start_offset >= 0.0):
            raise UsageError(f'--start-offset must be >= 0 s, got {start_offset}')
        for option, value in (('--wait-for-subscribers', wait_for_subscribers), ('--delay', delay)):
            if not (math.isfinite(value) and value >= 0.0):
                raise UsageError(f'{option} must be a finite number >= 0 s, got {value}')
        self.reader = reader
        self.rate = rate
        self.loop = loop
        self.wait_for_subscribers = wait_for_subscribers
        self.delay = delay
        self.done = False
        self.exit_code = 0
        self.error: BagError | None = None  # why playback stopped early; run() prints it
        self.published = 0
        remaps = remaps or {}
        selected = list(reader.topics) if topics is None else list(topics)
        missing = [t for t in selected if t not in reader.topics]
        if missing:
            raise UsageError(f'topics not in the bag: {", ".join(missing)}')
        self._outputs = {}
        for name in selected:
            topic = reader.topics[name]
            msg_type = message_class(topic.type)
            reliability, durability = adapt_to_offers(topic.offered_qos_profiles)
            if reliability == 'unknown':
                reliability, durability = 'reliable', 'volatile'
            qos = profile_to_qos(reliability, durability, queue_depth)
            self._outputs[name] = self.create_publisher(msg_type, remaps.get(name, name), qos)
        self._play_topics = selected
        self._clock_pub = None
        if clock:
            from rclpy.qos import QoSProfile, ReliabilityPolicy
            from rosgraph_msgs.msg import Clock as ClockMsg
            self._clock_msg = ClockMsg
            self._clock_pub = self.create_publisher(
                ClockMsg, '/clock', QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        self._start_ns = reader.start_ns + int(start_offset * 1e9)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._play, daemon=True)
        self.get_logger().info(
            f'playing {reader.path}: {reader.message_count} messages on {len(selected)} topics, '
            f'rate {rate}; ready')
        self._thread.start()

    def _play(self):
        try:
            self._wait_for_subscribers()
            if self.delay and self._stop.wait(self.delay):
                return
            while not self._stop.is_set():
                played = self._play_once()
                if not self.loop or not played:
                    break  # an empty selection would loop without ever sleeping
            self._wait_for_acks()
        except BagError as exc:  # a damaged chunk, an I/O error: one line, exit 1
            self.error = exc
            self.exit_code = 1
        except Exception:  # a bug: keep the traceback, still exit non-zero
            traceback.print_exc()
            self.exit_code = 1
        finally:
            self.done = True

    def _wait_for_subscribers(self):
        deadline = time.monotonic() + self.wait_for_subscribers
        while time.monotonic() < deadline and not self._stop.is_set():
            if all(p.get_subscription_count() > 0 for p in self._outputs.values()):
                return
            time.sleep(0.02)

    def _play_once(self):
        wall_start = time.monotonic()
        origin = self._start_ns
        next_clock = 0.0
        played = 0
        for topic, log_ns, _publish_ns, data in self.reader.messages(self._play_topics, self._start_ns):
            target = wall_start + (log_ns - origin) * 1e-9 / self.rate
            while True:
                now = time.monotonic()
                if self._clock_pub is not None and now >= next_clock:
                    self._publish_clock(origin + int((now - wall_start) * self.rate * 1e9))
                    next_clock = now + CLOCK_PERIOD_S
                remaining = target - now
                if remaining <= 0:
                    break
                wait = min(remaining, next_clock - now) if self._clock_pub is not None else remaining
                if self._stop.wait(min(wait, 0.1)):
                    return played
            self._outputs[topic].publish(data)
            self.published += 1
            played += 1
        return played

    def _publish_clock(self, bag_ns: int):
        msg = self._clock_msg()
        msg.clock.sec, msg.clock.nanosec = divmod(bag_ns, 1_000_000_000)
        self._clock_pub.publish(msg)

    def _wait_for_acks(self):
        for publisher in self._outputs.values():
            publisher.wait_for_all_acked(Duration(seconds=2.0))

    def on_shutdown(self):
        self._stop.set()
        self._thread.join(5.0)
        self.get_logger().info(f'published {self.published} messages')

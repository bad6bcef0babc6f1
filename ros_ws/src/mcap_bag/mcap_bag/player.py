"""The ``play`` node: republishes a bag's serialized messages with the recorded timing.

A playback thread walks the bag in log-time order and publishes each message's raw CDR bytes
(``publisher.publish(bytes)``) on its (possibly remapped) topic when the bag time of a
:class:`~mcap_bag.playback_clock.PlaybackClock` reaches the message's log time: bag time runs at
``rate`` from ``bag start + start_offset``, stands still while paused (``--start-paused``, space
on a terminal) and jumps to the next message on a play-next (right arrow while paused). With
``clock_hz > 0`` it publishes that bag time on ``/clock`` at ``clock_hz`` (also while paused), as
``ros2 bag play --clock`` does. ``until_ns`` (from ``--playback-duration`` and
``--playback-until-*``, see :func:`~mcap_bag.playback_clock.play_until_ns`) ends playback at that
bag time. Publishers use the recorded QoS (reliable /
transient_local only if every recorded publisher offered it) unless overridden, with a deep
queue. Before the first message it waits up to ``wait_for_subscribers`` seconds until every
publisher has a subscriber, sleeps ``delay`` s before each pass, and before exiting waits until
reliable data is acknowledged.
"""

from __future__ import annotations

import math
import threading
import time
import traceback

from rclpy.duration import Duration
from rclpy.node import Node

from . import keyboard
from .bag_reader import BagReader
from .errors import BagError, UsageError
from .playback_clock import NEXT, STOPPED, TIMEOUT, PlaybackClock
from .qos_yaml import adapt_to_offers
from .ros_runtime import message_class, profile_to_qos

DEFAULT_CLOCK_HZ = 40.0  # ros2 bag play --clock without a value
RATE_STEP = 0.1  # the up/down arrows change the rate by this much, as ros2 bag's do


class Player(Node):
    def __init__(
        self,
        reader: BagReader,
        *,
        rate: float = 1.0,
        topics=None,
        remaps=None,
        start_offset: float = 0.0,
        loop: bool = False,
        clock_hz: float = 0.0,
        wait_for_subscribers: float = 1.0,
        delay: float = 0.0,
        queue_depth: int = 1000,
        start_paused: bool = False,
        until_ns: int | None = None,
        qos_overrides: dict | None = None,
        keyboard_controls: bool = True,
        planned_count: str | None = None,
    ):
        super().__init__('mcap_bag_player')
        if not (math.isfinite(rate) and rate > 0.0):
            raise UsageError(f'--rate must be a positive number, got {rate}')
        if not (math.isfinite(start_offset) and start_offset >= 0.0):
            raise UsageError(f'--start-offset must be >= 0 s, got {start_offset}')
        if not (math.isfinite(clock_hz) and clock_hz >= 0.0):
            raise UsageError(f'--clock must be a rate > 0 Hz, got {clock_hz}')
        for option, value in (('--wait-for-subscribers', wait_for_subscribers), ('--delay', delay)):
            if not (math.isfinite(value) and value >= 0.0):
                raise UsageError(f'{option} must be a finite number >= 0 s, got {value}')
        self.reader = reader
        self.loop = loop
        self.wait_for_subscribers = wait_for_subscribers
        self.delay = delay
        self.done = False
        self.exit_code = 0
        self.error: BagError | None = None  # why playback stopped early; run() prints it
        self.published = 0
        remaps = remaps or {}
        qos_overrides = qos_overrides or {}
        selected = list(reader.topics) if topics is None else list(topics)
        missing = [t for t in selected if t not in reader.topics]
        if missing:
            raise UsageError(f'topics not in the bag: {", ".join(missing)}')
        self._outputs = {}
        for name in selected:
            topic = reader.topics[name]
            msg_type = message_class(topic.type)
            qos = qos_overrides.get(name)
            if qos is None:
                reliability, durability = adapt_to_offers(topic.offered_qos_profiles)
                if reliability == 'unknown':
                    reliability, durability = 'reliable', 'volatile'
                qos = profile_to_qos(reliability, durability, queue_depth)
            self._outputs[name] = self.create_publisher(msg_type, remaps.get(name, name), qos)
        self._play_topics = selected
        self._clock_pub = None
        self._clock_period = 1.0 / clock_hz if clock_hz > 0.0 else 0.0
        if clock_hz > 0.0:
            from rclpy.qos import QoSProfile, ReliabilityPolicy
            from rosgraph_msgs.msg import Clock as ClockMsg

            self._clock_msg = ClockMsg
            self._clock_pub = self.create_publisher(
                ClockMsg, '/clock', QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
            )
        self._start_ns = reader.start_ns + int(start_offset * 1e9)
        self._until_ns = until_ns  # last bag time to play (None: the whole bag), play_until_ns
        self.clock = PlaybackClock(self._start_ns, rate, paused=start_paused)
        self._thread = threading.Thread(target=self._play, daemon=True)
        count = (
            planned_count if planned_count is not None else str(sum(reader.topics[t].message_count for t in selected))
        )
        self.get_logger().info(
            f'playing {reader.path}: {count} messages on {len(selected)} topics, '
            f'rate {rate}{", paused" if start_paused else ""}; ready'
        )
        self._keys = None
        if keyboard_controls:
            self._keys = keyboard.KeyboardControls(
                {
                    keyboard.SPACE: self.toggle_paused,
                    keyboard.CURSOR_RIGHT: self.play_next,
                    keyboard.CURSOR_UP: lambda: self.set_rate(self.clock.rate + RATE_STEP),
                    keyboard.CURSOR_DOWN: lambda: self.set_rate(self.clock.rate - RATE_STEP),
                }
            )
            if self._keys.start():
                self.get_logger().info(
                    'Press SPACE for Pause/Resume, CURSOR_RIGHT for Play Next Message, '
                    'CURSOR_UP for Increase Rate 10%, CURSOR_DOWN for Decrease Rate 10%'
                )
        if start_paused and not (self._keys and self._keys.active):
            self.get_logger().warning(
                'started paused without a terminal to resume from: '
                'nothing will be played until stopped (the pause/resume '
                'services of ros2 bag are not provided)'
            )
        self._thread.start()

    # ------------------------------------------------------------------ controls

    def toggle_paused(self):
        paused = self.clock.toggle_paused()
        self.get_logger().info('paused' if paused else 'resumed')

    def play_next(self):
        if not self.clock.play_next():
            self.get_logger().info('play next: only while paused')

    def set_rate(self, rate: float):
        if self.clock.set_rate(rate):
            self.get_logger().info(f'rate {self.clock.rate:.2f}')

    # ------------------------------------------------------------------ playback thread

    def _play(self):
        try:
            self._wait_for_subscribers()
            while not self.done:
                if self.delay and not self.clock.sleep(self.delay):
                    return
                played = self._play_once()
                if played is None or not self.loop or not played:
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
        while time.monotonic() < deadline:
            if all(p.get_subscription_count() > 0 for p in self._outputs.values()):
                return
            if not self.clock.sleep(0.02):
                return

    def _play_once(self) -> int | None:
        """Play one pass; the number of messages published, None if stopped."""
        clock = self.clock
        clock.jump_to(self._start_ns)
        next_clock = time.monotonic()
        played = 0
        for topic, log_ns, _publish_ns, data in self.reader.messages(self._play_topics, self._start_ns):
            if self._until_ns is not None and log_ns > self._until_ns:
                break
            while True:
                if self._clock_pub is not None:
                    now = time.monotonic()
                    if now >= next_clock:
                        self._publish_clock(clock.bag_now())
                        # Keep the average rate when a tick is late, without a burst after a stall.
                        next_clock = max(next_clock + self._clock_period, now - self._clock_period)
                    wait = max(next_clock - now, 0.0)
                else:
                    wait = 0.1
                outcome = clock.wait_until(log_ns, wait)
                if outcome == STOPPED:
                    return None
                if outcome != TIMEOUT:
                    break
            if outcome == NEXT:
                clock.jump_to(log_ns)
            self._outputs[topic].publish(data)
            self.published += 1
            played += 1
        return played

    def _publish_clock(self, bag_ns: int):
        msg = self._clock_msg()
        msg.clock.sec, msg.clock.nanosec = divmod(bag_ns, 1_000_000_000)
        if self._clock_pub is not None:
            self._clock_pub.publish(msg)

    def _wait_for_acks(self):
        for publisher in self._outputs.values():
            publisher.wait_for_all_acked(Duration(seconds=2.0))

    def on_shutdown(self):
        self.clock.stop()
        if self._keys is not None:
            self._keys.stop()
        self._thread.join(5.0)
        self.get_logger().info(f'published {self.published} messages')

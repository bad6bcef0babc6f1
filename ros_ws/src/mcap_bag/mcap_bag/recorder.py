"""The ``record`` node: discovers topics, subscribes raw, hands serialized CDR to BagWriter.

Per message the Python work is one ``take`` and one ``BagWriter.write``: the subscription
callback drains everything its queue holds in a loop (``take_message`` on the handle), so a
burst costs one executor wake-up, not one per message. Nothing is deserialized.

QoS per topic follows ``ros2 bag``: reliable only if every publisher offers reliable,
transient_local only if every publisher offers it; history KEEP_LAST with a deep queue
(``queue_depth``) so bursts are not dropped. Timers run on steady time (they must keep running
under ``use_sim_time``): the graph poll picks up topics that appear later, the flush timer closes
the open chunk and refreshes metadata.yaml every ``flush_interval`` seconds, which bounds what a
SIGKILL can lose.

As ``ros2 bag record``: ``start_paused`` subscribes but writes nothing until resumed (space on a
terminal toggles pause); ``use_sim_time`` stamps each message with the latest ``/clock`` time and
writes nothing before the first ``/clock`` message; ``qos_overrides`` replaces the adapted
subscription QoS of the topics it names.
"""

from __future__ import annotations

import time
from typing import Any

from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from . import keyboard, msg_definitions
from .bag_writer import BagWriter
from .errors import BagError, UsageError
from .qos_yaml import adapt_to_offers
from .ros_runtime import message_class, profile_to_qos, qos_to_profile
from .topic_filter import TopicSelection


class Recorder(Node):
    def __init__(
        self,
        writer: BagWriter,
        selection: TopicSelection,
        *,
        poll_interval: float = 0.2,
        flush_interval: float = 0.5,
        queue_depth: int = 10000,
        start_paused: bool = False,
        use_sim_time: bool = False,
        qos_overrides: dict | None = None,
        keyboard_controls: bool = True,
        node_name: str = 'mcap_bag_recorder',
    ):
        super().__init__(node_name)
        if not 0.0 < flush_interval <= 10.0:
            raise UsageError(f'flush interval must be in (0, 10] s, got {flush_interval}')
        if not 0.0 < poll_interval <= 10.0:
            raise UsageError(f'poll interval must be in (0, 10] s, got {poll_interval}')
        self.writer = writer
        self.selection = selection
        self.queue_depth = int(queue_depth)
        self._recorded: dict[str, tuple[Any, Any, int]] = {}  # topic -> (subscription, type, index)
        self._ignored: set[str] = set()
        self.paused = bool(start_paused)
        self.skipped_while_paused = 0
        self.qos_overrides = qos_overrides or {}
        self._sim_ns: int | None = None
        self.use_sim_time = use_sim_time
        if use_sim_time:
            from rclpy.qos import QoSProfile, ReliabilityPolicy
            from rosgraph_msgs.msg import Clock as ClockMsg

            self.create_subscription(
                ClockMsg, '/clock', self._on_clock, QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
            )
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._poll()
        self.create_timer(poll_interval, self._poll, clock=steady)
        self.create_timer(flush_interval, self._flush, clock=steady)
        self._keys = None
        if keyboard_controls:
            self._keys = keyboard.KeyboardControls({keyboard.SPACE: self.toggle_paused})
            if self._keys.start():
                self.get_logger().info('Press SPACE for pausing/resuming')
        if self.paused and not (self._keys and self._keys.active):
            self.get_logger().warning(
                'started paused without a terminal to resume from: '
                'nothing will be written (the pause/resume services of '
                'ros2 bag are not provided)'
            )
        self.get_logger().info(
            f'recording to {writer.bag_dir} ({len(self._recorded)} topics so far)'
            f'{", paused" if self.paused else ""}; ready'
        )

    # ------------------------------------------------------------------ controls

    def toggle_paused(self):
        self.paused = not self.paused
        if self.paused:
            self.get_logger().info('Pausing recording.')
        else:
            self.get_logger().info(
                f'Resuming recording. ({self.skipped_while_paused} messages not written while paused so far)'
            )

    def _on_clock(self, msg):
        if self._sim_ns is None:
            self.get_logger().info('Sim time /clock found, starting recording.')
        self._sim_ns = msg.clock.sec * 1_000_000_000 + msg.clock.nanosec

    def _stamp(self, received_ns: int) -> int | None:
        """Log time of a message received now; None: do not write it (paused, no /clock yet)."""
        if self.paused:
            self.skipped_while_paused += 1
            return None
        if self.use_sim_time:
            return self._sim_ns
        return received_ns or time.time_ns()

    # ------------------------------------------------------------------ discovery

    def _poll(self):
        for topic, types in self.get_topic_names_and_types():
            if topic in self._recorded or topic in self._ignored:
                continue
            if not self.selection.matches(topic, types[0] if len(types) == 1 else None):
                self.get_logger().info(f'not recording {topic} (not selected)')
                self._ignored.add(topic)
                continue
            if len(types) != 1:
                self.get_logger().warning(f'{topic}: several types {types}; not recorded')
                self._ignored.add(topic)
                continue
            self._subscribe(topic, types[0])

    def _subscribe(self, topic: str, type_name: str):
        publishers = self.get_publishers_info_by_topic(topic)
        if not publishers:
            return  # only subscribers so far: wait until someone publishes (its QoS decides ours)
        try:
            msg_type = message_class(type_name)
            profiles = [qos_to_profile(p.qos_profile) for p in publishers]
            type_hash = str(publishers[0].topic_type_hash)
            if not type_hash.startswith('RIHS'):
                type_hash = msg_definitions.type_hash(type_name)
            index = self.writer.add_topic(topic, type_name, profiles, type_hash)
        except BagError as exc:
            self.get_logger().error(f'{topic}: {exc}; not recorded')
            self._ignored.add(topic)
            return
        reliability, durability = adapt_to_offers(profiles)
        qos = self.qos_overrides.get(topic)
        if qos is None:
            qos = profile_to_qos(reliability, durability, self.queue_depth)
        else:
            reliability = qos.reliability.name.lower()
            durability = qos.durability.name.lower()
        write = self.writer.write
        stamp = self._stamp

        holder: list = []

        def on_message(data, info):
            log_ns = stamp(info['received_timestamp'])
            if log_ns is not None:
                write(index, data, log_ns, info['source_timestamp'])
            handle = holder[0].handle
            take = handle.take_message
            while True:  # drain the queue: one executor wake-up per burst
                taken = take(msg_type, True)
                if taken is None:
                    return
                data, info = taken
                log_ns = stamp(info['received_timestamp'])
                if log_ns is not None:
                    write(index, data, log_ns, info['source_timestamp'])

        # rclpy passes the message info as a second argument to a callback that takes two
        subscription = self.create_subscription(msg_type, topic, on_message, qos, raw=True)  # type: ignore[arg-type]
        holder.append(subscription)
        self._recorded[topic] = (subscription, msg_type, index)
        self.get_logger().info(f'subscribed to {topic} [{type_name}] ({reliability}, {durability})')

    # ------------------------------------------------------------------ durability

    def _flush(self):
        self.writer.flush()

    def drain(self):
        """Take whatever is still queued (called at shutdown, before the file is closed)."""
        for subscription, msg_type, index in self._recorded.values():
            while True:
                taken = subscription.handle.take_message(msg_type, True)
                if taken is None:
                    break
                data, info = taken
                log_ns = self._stamp(info['received_timestamp'])
                if log_ns is not None:
                    self.writer.write(index, data, log_ns, info['source_timestamp'])

    def on_shutdown(self):
        if self._keys is not None:
            self._keys.stop()
        if self.writer.failed:  # stopped by a storage failure, already reported by run()
            return
        try:
            self.drain()
        finally:
            self.writer.close()
        self.get_logger().info(
            f'wrote {self.writer.message_count} messages on {len(self.writer.topics)} topics to {self.writer.bag_dir}'
        )

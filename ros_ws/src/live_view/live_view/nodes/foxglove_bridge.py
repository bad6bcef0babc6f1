"""``foxglove_bridge``: the ROS graph over the Foxglove WebSocket protocol (Python foxglove-sdk).

Every topic of the graph (polled, so new topics appear) is advertised as a channel with schema
encoding ``ros2msg`` (the recorder's concatenated definition) and message encoding ``cdr``; while
at least one client subscribes to a channel the bridge holds a raw subscription and forwards the
serialized bytes unchanged. Clients may publish (JSON or CDR) into ROS, list/get/set the
parameters of every node, call services, watch the connection graph, follow ``/clock`` as server
time and fetch ``package://`` assets. The SDK keeps a bounded buffer per client and drops the
oldest message of a slow client; drops are counted on ``/diagnostics``.

Parameters keep the stock foxglove_bridge's names and meanings (``port``, ``address``,
``topic_whitelist``, ``client_topic_whitelist``, ``param_whitelist``, ``service_whitelist``,
``send_buffer_limit``, ``max_qos_depth``, ``capabilities``, ``use_sim_time``).
"""

from __future__ import annotations

import json
import logging
import queue
import sys
import threading
import time
from typing import Any

import foxglove
from foxglove.websocket import Capability, ServerListener

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterValue
from rcl_interfaces.srv import GetParameters, ListParameters, SetParameters
from rclpy.node import Node
from rclpy.subscription import Subscription
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, HistoryPolicy
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock

from mcap_bag.errors import BagError
from mcap_bag.msg_definitions import ament_share_directory, cached_full_text
from robot_common import qos
from robot_common.node_runtime import run_node
from robot_common.parameters import load_node_spec

from live_view import core

SERVICE_TIMEOUT_S = 2.0

#: Parameters and endpoints: ``node_specs/foxglove_bridge.yaml`` (the whitelist and capability
#: defaults there are core's DEFAULT_ASSET_URI_ALLOWLIST and DEFAULT_CAPABILITIES, pinned by a test).
SPEC = load_node_spec('live_view', 'foxglove_bridge')


def qos_for(publishers, max_depth: int, min_depth: int = 1) -> QoSProfile:
    """A subscription QoS every publisher of a topic can serve: best effort if any publisher is
    best effort, transient local only if all are; depth = the sum of their depths, clamped."""
    best_effort = any(p.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT for p in publishers)
    latched = bool(publishers) and all(p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in publishers)
    depth = sum(max(1, p.qos_profile.depth) for p in publishers) or 1
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=max(min_depth, min(max_depth, depth)),
        reliability=ReliabilityPolicy.BEST_EFFORT if best_effort else ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def _qos_key(qos: QoSProfile) -> tuple:
    """What decides whether a publisher can serve the subscription: reliability and durability."""
    return qos.reliability, qos.durability


class _SdkLog(logging.Handler):
    """The SDK's log records: full client outboxes are counted; warnings go to the ROS log."""

    def __init__(self, counter: core.DropCounter, ros_logger):
        super().__init__(logging.DEBUG)  # the SDK's debug records say which client subscribes to what
        self.counter = counter
        self.ros_logger = ros_logger

    def emit(self, record):
        try:
            text = record.getMessage()
            if self.counter.sdk_record(text):
                return
            if record.levelno >= logging.WARNING:
                self.ros_logger.warning(f'foxglove-sdk: {text}'[:300])
            elif text.startswith(('Registered client', 'Unregistered client')):
                self.ros_logger.info(f'foxglove-sdk: {text}'[:300])
        except Exception:  # a log handler must never raise into the SDK
            pass


class FoxgloveBridge(Node, ServerListener):
    def __init__(self):
        Node.__init__(self, 'foxglove_bridge')
        values = SPEC.declare(self)
        self.port, self.address = values['port'], values['address']
        self.topic_filter = core.NameFilter('topic_whitelist', values['topic_whitelist'])
        self.client_topic_filter = core.NameFilter('client_topic_whitelist', values['client_topic_whitelist'])
        self.param_filter = core.NameFilter('param_whitelist', values['param_whitelist'])
        self.service_filter = core.NameFilter('service_whitelist', values['service_whitelist'])
        self.asset_filter = core.NameFilter('asset_uri_allowlist', values['asset_uri_allowlist'])
        self.send_buffer_limit = values['send_buffer_limit']
        self.backlog = values['message_backlog_size']
        self.max_qos_depth = values['max_qos_depth']
        self.min_qos_depth = values['min_qos_depth']
        self.include_hidden = values['include_hidden']
        self.graph_period = values['graph_poll_period']
        use_sim_time = self.get_parameter('use_sim_time').value
        self.capabilities = core.check_capabilities(values['capabilities'], use_sim_time)

        self.drops = core.DropCounter()
        self._sdk_log = _SdkLog(self.drops, self.get_logger())
        sdk_logger = logging.getLogger('foxglove')
        sdk_logger.addHandler(self._sdk_log)
        sdk_logger.propagate = False  # counted and summarised on /diagnostics, not printed per event
        sdk_logger.setLevel(logging.DEBUG)
        foxglove.set_log_level('DEBUG')
        self._last_client_notices: dict[str, int] = {}
        self.forwarded = 0
        self.client_messages = 0
        self._lock = threading.Lock()
        self._actions: queue.SimpleQueue = queue.SimpleQueue()
        self._wake = self.create_guard_condition(self._run_actions)
        self.channels: dict[str, tuple[str, foxglove.Channel]] = {}  # topic -> (type, channel)
        self.topic_of_channel: dict[int, str] = {}
        self.subscribers: dict[str, set[int]] = {}  # topic -> client ids
        self.ros_subs: dict[str, Subscription] = {}
        self.sub_qos: dict[str, QoSProfile] = {}  # the QoS each of ros_subs was created with
        self.client_channels: dict[tuple[int, int], dict] = {}  # (client, channel id) -> info
        self.client_publishers: dict[tuple[str, str], object] = {}
        self.offered_services: dict[str, str] = {}  # name -> type
        self.graph_subscribed = False
        self._param_clients: dict[tuple[str, str], object] = {}
        self._service_clients: dict[str, object] = {}

        caps = []
        if 'clientPublish' in self.capabilities:
            caps.append(Capability.ClientPublish)
        if {'parameters', 'parametersSubscribe'} & self.capabilities:
            caps.append(Capability.Parameters)
        if 'services' in self.capabilities:
            caps.append(Capability.Services)
        if 'connectionGraph' in self.capabilities:
            caps.append(Capability.ConnectionGraph)
        if 'time' in self.capabilities:
            caps.append(Capability.Time)
        self.fg_context = foxglove.Context()
        try:
            self.server = foxglove.start_server(
                name='foxglove_bridge (adaptive-nav live_view)',
                host=self.address,
                port=self.port,
                capabilities=caps,
                server_listener=self,
                supported_encodings=list(core.CLIENT_ENCODINGS),
                asset_handler=self._fetch_asset if 'assets' in self.capabilities else None,
                context=self.fg_context,
                message_backlog_size=self.backlog,
            )
        except RuntimeError as exc:  # the SDK's FoxgloveError: port in use, bad address
            logging.getLogger('foxglove').removeHandler(self._sdk_log)
            raise OSError(f'cannot serve ws://{self.address}:{self.port}: {exc}') from None
        self.bound_port = self.server.port

        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', qos.RELIABLE)
        if 'time' in self.capabilities:
            self.create_subscription(Clock, '/clock', self._on_clock, qos.SENSOR)  # best effort: matches any /clock
        self.create_timer(self.graph_period, self._scan_graph)
        self.create_timer(1.0, self._publish_diagnostics)
        self._scan_graph()
        self.get_logger().info(
            f'foxglove_bridge ready on ws://{self.address}:{self.bound_port} '
            f'(capabilities: {", ".join(sorted(self.capabilities))})'
        )

    # ---- work handed from the SDK's threads to the ROS thread ------------------------------

    def _post(self, action, *args):
        self._actions.put((action, args))
        self._wake.trigger()

    def _run_actions(self):
        while True:
            try:
                action, args = self._actions.get_nowait()
            except queue.Empty:
                return
            try:
                action(*args)
            except Exception as exc:  # one bad request never stops the bridge
                self.get_logger().warning(f'{getattr(action, "__name__", action)}: {exc}')

    # ---- topics ---------------------------------------------------------------------------

    def _scan_graph(self):
        names_types = dict(self.get_topic_names_and_types())
        for topic, types in names_types.items():
            if topic in self.channels or not self.topic_filter(topic):
                continue
            if core.is_hidden(topic) and not self.include_hidden:
                continue
            self._advertise(topic, types[0])
        for topic in [t for t in self.channels if t not in names_types]:
            self._unadvertise(topic)
        for topic in list(self.ros_subs):
            self._match_publishers(topic)
        if 'services' in self.capabilities:
            self._scan_services()
        if self.graph_subscribed:
            self._publish_graph(names_types)

    def _advertise(self, topic: str, type_name: str):
        try:
            schema = foxglove.Schema(name=type_name, encoding='ros2msg', data=cached_full_text(type_name).encode())
        except (BagError, OSError) as exc:
            self.get_logger().warning(f'{topic}: advertised without a schema ({exc})')
            schema = None
        channel = foxglove.Channel(topic, schema=schema, message_encoding='cdr', context=self.fg_context)
        with self._lock:
            self.channels[topic] = (type_name, channel)
            self.topic_of_channel[channel.id()] = topic

    def _unadvertise(self, topic: str):
        with self._lock:
            _type, channel = self.channels.pop(topic)
            self.topic_of_channel.pop(channel.id(), None)
        sub = self.ros_subs.pop(topic, None)
        if sub is not None:
            self.destroy_subscription(sub)
        self.sub_qos.pop(topic, None)
        channel.close()

    def on_subscribe(self, client, channel):
        self._post(self._subscribe, client.id, channel.topic)

    def on_unsubscribe(self, client, channel):
        self._post(self._unsubscribe, client.id, channel.topic)

    def _subscribe(self, client_id: int, topic: str):
        self.subscribers.setdefault(topic, set()).add(client_id)
        if topic in self.ros_subs or topic not in self.channels:
            return
        self._open_ros_subscription(topic)

    def _publishers_qos(self, topic: str) -> tuple[QoSProfile, bool]:
        """The subscription QoS for the publishers of ``topic`` now, and whether there are any."""
        publishers = self.get_publishers_info_by_topic(topic)
        return qos_for(publishers, self.max_qos_depth, min(self.min_qos_depth, self.max_qos_depth)), bool(publishers)

    def _match_publishers(self, topic: str):
        """Re-subscribe when the publishers need another reliability or durability than the
        subscription has: a topic seen first through a subscriber (the altitude controller's
        sonar_height before the simulator's publisher is discovered) was subscribed reliable, which
        a best-effort publisher can never serve."""
        qos, published = self._publishers_qos(topic)
        held = self.sub_qos.get(topic)
        if not published or held is None or _qos_key(qos) == _qos_key(held):
            return
        self.destroy_subscription(self.ros_subs.pop(topic))
        self._open_ros_subscription(topic)
        self.get_logger().info(f'{topic}: re-subscribed {qos.reliability.name.lower()}, as its publishers need')

    def _open_ros_subscription(self, topic: str):
        type_name, channel = self.channels[topic]
        qos, _published = self._publishers_qos(topic)
        limit = self.send_buffer_limit

        def forward(data: bytes, channel=channel, topic=topic):
            if len(data) > limit:
                self.drops.add('oversize', topic=topic)
                return
            channel.log(data, log_time=time.time_ns())
            self.forwarded += 1

        self.ros_subs[topic] = self.create_subscription(core.message_class(type_name), topic, forward, qos, raw=True)
        self.sub_qos[topic] = qos

    def _unsubscribe(self, client_id: int, topic: str):
        clients = self.subscribers.get(topic, set())
        clients.discard(client_id)
        if not clients and topic in self.ros_subs:
            self.destroy_subscription(self.ros_subs.pop(topic))
            self.sub_qos.pop(topic, None)

    # ---- client publish -------------------------------------------------------------------

    def on_client_advertise(self, client, channel):
        self._post(self._client_advertise, client.id, channel.id, channel.topic, channel.encoding, channel.schema_name)

    def on_client_unadvertise(self, client, client_channel_id):
        self._post(self._client_unadvertise, client.id, client_channel_id)

    def on_message_data(self, client, client_channel_id, data):
        self._post(self._client_message, client.id, client_channel_id, bytes(data))

    def _client_advertise(self, client_id, channel_id, topic, encoding, schema_name):
        if not self.client_topic_filter(topic):
            self._refuse(f'client publish to {topic} refused by client_topic_whitelist')
            return
        if encoding not in core.CLIENT_ENCODINGS:
            self._refuse(f'client publish to {topic}: unsupported encoding {encoding!r} (json or cdr)')
            return
        try:
            msg_cls = core.message_class(schema_name)
        except ValueError as exc:
            self._refuse(f'client publish to {topic}: {exc}')
            return
        key = (topic, schema_name)
        if key not in self.client_publishers:
            existing = self.get_publishers_info_by_topic(topic)
            qos = qos_for(existing, self.max_qos_depth) if existing else QoSProfile(depth=10)
            self.client_publishers[key] = self.create_publisher(msg_cls, topic, qos)
        self.client_channels[(client_id, channel_id)] = {
            'topic': topic,
            'encoding': encoding,
            'cls': msg_cls,
            'publisher': self.client_publishers[key],
        }

    def _client_unadvertise(self, client_id, channel_id):
        self.client_channels.pop((client_id, channel_id), None)

    def _client_message(self, client_id, channel_id, data: bytes):
        info = self.client_channels.get((client_id, channel_id))
        if info is None:
            self.drops.add('rejected')
            return
        try:
            if info['encoding'] == 'json':
                msg = core.fill_message(info['cls'](), json.loads(data.decode('utf-8')))
            else:
                msg = deserialize_message(data, info['cls'])  # validates; published as the object
        except Exception as exc:  # malformed JSON / CDR / fields: one line, counted
            self.drops.add('rejected')
            self.get_logger().warning(f'client message for {info["topic"]} rejected: {exc}'[:300])
            return
        info['publisher'].publish(msg)
        self.client_messages += 1

    def _refuse(self, text: str):
        self.get_logger().warning(text)
        self.server.publish_status(text, foxglove.StatusLevel.Warning)

    # ---- parameters -----------------------------------------------------------------------

    def _call(self, srv_type, service: str, request, cache: dict, key):
        """Call a ROS service from an SDK thread; the ROS thread completes the future."""
        client = cache.get(key)
        if client is None:
            client = cache[key] = self.create_client(srv_type, service)
        if not client.wait_for_service(timeout_sec=SERVICE_TIMEOUT_S):
            raise TimeoutError(f'{service} is not available')
        future = client.call_async(request)
        done = threading.Event()
        future.add_done_callback(lambda _f: done.set())
        if not done.wait(SERVICE_TIMEOUT_S):
            client.remove_pending_request(future)
            raise TimeoutError(f'{service} did not answer in {SERVICE_TIMEOUT_S} s')
        return future.result()

    def _param_nodes(self) -> list[str]:
        nodes = []
        for name, namespace in self.get_node_names_and_namespaces():
            full = (namespace.rstrip('/') + '/' + name) if namespace != '/' else '/' + name
            nodes.append(full)
        return sorted(set(nodes))

    def _node_parameters(self, node: str, names: list[str] | None) -> list[foxglove.Parameter]:
        if names is None:
            listed = self._call(
                ListParameters, f'{node}/list_parameters', ListParameters.Request(), self._param_clients, (node, 'list')
            )
            names = list(listed.result.names)
        names = [n for n in names if self.param_filter(f'{node}{core.PARAM_SEP}{n}')]
        if not names:
            return []
        values = self._call(
            GetParameters,
            f'{node}/get_parameters',
            GetParameters.Request(names=names),
            self._param_clients,
            (node, 'get'),
        ).values
        if len(values) != len(names):
            # rclpy answers nothing at all when one name has no value (declared without a
            # default): ask one by one and leave those out
            pairs = []
            for name in names:
                one = self._call(
                    GetParameters,
                    f'{node}/get_parameters',
                    GetParameters.Request(names=[name]),
                    self._param_clients,
                    (node, 'get'),
                ).values
                if one:
                    pairs.append((name, one[0]))
        else:
            pairs = list(zip(names, values, strict=True))
        result = []
        for name, value in pairs:
            native: Any = core.ros_value_to_native(value)
            if native is None:
                continue
            wire = f'{node}{core.PARAM_SEP}{name}'
            if value.type == core.P_DOUBLE:
                result.append(foxglove.Parameter(wire, value=float(native)))
            elif value.type == core.P_DOUBLE_ARRAY:
                result.append(
                    foxglove.Parameter(wire, value=[float(v) for v in native], type=foxglove.ParameterType.Float64Array)
                )
            elif value.type == core.P_BYTE_ARRAY:
                result.append(foxglove.Parameter(wire, value=native, type=foxglove.ParameterType.ByteArray))
            else:
                result.append(foxglove.Parameter(wire, value=native))
        return result

    def on_get_parameters(self, client, param_names, request_id=None):
        by_node: dict[str, list[str] | None] = {}
        if not param_names:
            by_node = {node: None for node in self._param_nodes()}
        for wire in param_names:
            try:
                node, name = core.split_parameter_name(wire)
            except ValueError:
                continue
            by_node.setdefault(node, []).append(name)  # type: ignore[union-attr]  # None only without names
        result = []
        for node, names in by_node.items():
            try:
                result.extend(self._node_parameters(node, names))
            except (TimeoutError, RuntimeError) as exc:  # an unresponsive node is skipped
                self.get_logger().warning(f'parameters of {node} skipped: {exc}')
        return result

    def on_set_parameters(self, client, parameters, request_id=None):
        by_node: dict[str, list] = {}
        for param in parameters:
            try:
                node, name = core.split_parameter_name(param.name)
            except ValueError as exc:
                self._refuse(str(exc))
                continue
            if not self.param_filter(param.name):
                self._refuse(f'{param.name}: refused by param_whitelist')
                continue
            by_node.setdefault(node, []).append((name, param.get_value()))
        result = []
        for node, items in by_node.items():
            try:
                current = self._call(
                    GetParameters,
                    f'{node}/get_parameters',
                    GetParameters.Request(names=[n for n, _ in items]),
                    self._param_clients,
                    (node, 'get'),
                )
                request = SetParameters.Request()
                for (name, native), old in zip(items, current.values, strict=False):
                    request.parameters.append(
                        ParameterMsg(name=name, value=core.native_to_ros_value(native, old.type, ParameterValue))
                    )
                answer = self._call(
                    SetParameters, f'{node}/set_parameters', request, self._param_clients, (node, 'set')
                )
                for (name, _), outcome in zip(items, answer.results, strict=False):
                    if not outcome.successful:
                        self._refuse(f'{node}.{name}: {outcome.reason or "rejected"}')
                result.extend(self._node_parameters(node, [n for n, _ in items]))
            except (TimeoutError, RuntimeError, ValueError) as exc:
                self._refuse(f'setting parameters of {node}: {exc}')
        if result:
            self.server.publish_parameter_values(result)
        return result

    # ---- services -------------------------------------------------------------------------

    def _scan_services(self):
        found = {}
        for name, types in self.get_service_names_and_types():
            if not self.service_filter(name) or (core.is_hidden(name) and not self.include_hidden):
                continue
            found[name] = types[0]
        gone = [n for n in self.offered_services if n not in found]
        if gone:
            self.server.remove_services(gone)
            for n in gone:
                del self.offered_services[n]
        new = []
        for name, type_name in found.items():
            if name in self.offered_services:
                continue
            try:
                request_text, response_text = core.service_definitions(type_name)
                schema = foxglove.ServiceSchema(
                    name=type_name,
                    request=foxglove.MessageSchema(
                        encoding='json',
                        schema=foxglove.Schema(
                            name=type_name + '_Request', encoding='ros2msg', data=request_text.encode()
                        ),
                    ),
                    response=foxglove.MessageSchema(
                        encoding='json',
                        schema=foxglove.Schema(
                            name=type_name + '_Response', encoding='ros2msg', data=response_text.encode()
                        ),
                    ),
                )
                srv_cls = core.message_class(type_name, 'srv')
            except ValueError as exc:
                self.get_logger().debug(f'service {name} not offered: {exc}')
                self.offered_services[name] = type_name  # do not retry every scan
                continue
            new.append(foxglove.Service(name=name, schema=schema, handler=self._service_handler(name, srv_cls)))
            self.offered_services[name] = type_name
        if new:
            self.server.add_services(new)

    def _service_handler(self, name: str, srv_cls):
        def handle(request) -> bytes:
            if request.encoding == 'json':
                body = json.loads(bytes(request.payload).decode('utf-8') or '{}')
                ros_request = core.fill_message(srv_cls.Request(), body)
            elif request.encoding == 'cdr':
                ros_request = deserialize_message(bytes(request.payload), srv_cls.Request)
            else:
                raise ValueError(f'unsupported encoding {request.encoding!r} (json or cdr)')
            response = self._call(srv_cls, name, ros_request, self._service_clients, name)
            if request.encoding == 'cdr':
                return serialize_message(response)
            return json.dumps(core.message_to_json(response)).encode()

        return handle

    # ---- connection graph, time, assets, diagnostics ------------------------------------

    def on_connection_graph_subscribe(self):
        self.graph_subscribed = True
        self._post(self._publish_graph, None)

    def on_connection_graph_unsubscribe(self):
        self.graph_subscribed = False

    def _publish_graph(self, names_types):
        names_types = names_types if names_types is not None else dict(self.get_topic_names_and_types())
        graph = foxglove.ConnectionGraph()
        for topic in names_types:
            pubs = sorted(
                {i.node_namespace.rstrip('/') + '/' + i.node_name for i in self.get_publishers_info_by_topic(topic)}
            )
            subs = sorted(
                {i.node_namespace.rstrip('/') + '/' + i.node_name for i in self.get_subscriptions_info_by_topic(topic)}
            )
            if pubs:
                graph.set_published_topic(topic, pubs)
            if subs:
                graph.set_subscribed_topic(topic, subs)
        for name, namespace in self.get_node_names_and_namespaces():
            full = namespace.rstrip('/') + '/' + name
            try:
                for service, _types in self.get_service_names_and_types_by_node(name, namespace):
                    graph.set_advertised_service(service, [full])
            except Exception:  # the node left between the two calls
                continue
        self.server.publish_connection_graph(graph)

    def _on_clock(self, msg: Clock):
        self.server.broadcast_time(msg.clock.sec * 1_000_000_000 + msg.clock.nanosec)

    def _fetch_asset(self, uri: str):
        try:
            path = core.resolve_asset(uri, ament_share_directory, self.asset_filter)
            with open(path, 'rb') as handle:
                return handle.read()
        except (core.AssetError, OSError) as exc:
            self.get_logger().warning(f'asset {exc}'[:300])
            return None

    def _publish_diagnostics(self):
        drops = self.drops.snapshot()
        previous = getattr(self, '_last_drops', core.DropCounts())
        self._last_drops = drops
        slow = drops.slow_client - previous.slow_client
        oversize = drops.oversize - previous.oversize
        problems = []
        if slow:
            problems.append(f'a client outbox filled {slow} times (oldest messages dropped)')
        if oversize:
            problems.append(f'{oversize} messages larger than send_buffer_limit dropped')
        status = DiagnosticStatus(
            name=f'{self.get_fully_qualified_name()}: clients',
            hardware_id=f'ws://{self.address}:{self.bound_port}',
            level=DiagnosticStatus.WARN if problems else DiagnosticStatus.OK,
            message='; '.join(problems) if problems else 'ok',
        )
        values = {
            'channels': len(self.channels),
            'subscribed topics': len(self.ros_subs),
            'forwarded messages': self.forwarded,
            'client messages published': self.client_messages,
            'slow client outbox full (oldest dropped)': drops.slow_client,
            'dropped (larger than send_buffer_limit)': drops.oversize,
            'rejected client messages': drops.rejected,
            'services offered': len(self.offered_services),
        }
        for topic, n in sorted(self.drops.oversize_topics().items()):
            values[f'dropped (larger than send_buffer_limit) on {topic}'] = n
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        array = DiagnosticArray(status=[status, *self._client_statuses()])
        self.drops.forget_disconnected()
        array.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(array)

    def _client_statuses(self) -> list[DiagnosticStatus]:
        """One status per WebSocket client: WARN while its outbox overflows (the SDK dropped its
        oldest messages since the last report), with its counts and the topics it subscribes."""
        statuses = []
        with self._lock:
            topics = dict(self.topic_of_channel)
        for client in self.drops.client_snapshot():
            new = client.outbox_full - self._last_client_notices.get(client.address, 0)
            self._last_client_notices[client.address] = client.outbox_full
            if not client.connected:
                self._last_client_notices.pop(client.address, None)
            level = DiagnosticStatus.WARN if new and client.connected else DiagnosticStatus.OK
            message = (
                f'slow client: outbox full {new} times since the last report (oldest messages dropped)'
                if new
                else ('connected' if client.connected else 'disconnected')
            )
            values = {
                'connected': client.connected,
                'subscribed topics': ' '.join(sorted(topics.get(c, f'channel {c}') for c in client.channels)),
                'outbox full (oldest dropped)': client.outbox_full,
                'dropped messages reported by the SDK': client.dropped,
            }
            for channel, n in sorted(client.outbox_full_by_channel.items()):
                values[f'outbox full while subscribed to {topics.get(channel, f"channel {channel}")}'] = n
            status = DiagnosticStatus(
                name=f'{self.get_fully_qualified_name()}: client {client.address}',
                hardware_id=f'ws://{self.address}:{self.bound_port}',
                level=level,
                message=message,
            )
            status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
            statuses.append(status)
        return statuses

    def on_shutdown(self):
        logging.getLogger('foxglove').removeHandler(self._sdk_log)
        self.server.stop()


def main(args=None):
    sys.exit(run_node(FoxgloveBridge, args=args, spec=SPEC))


if __name__ == '__main__':
    main()

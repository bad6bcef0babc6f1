"""The bridge's pieces that need no network: whitelists, capabilities, package:// assets, parameter
values, JSON to message conversion, service schemas and the drop counter."""

import math
import os

import pytest
from geometry_msgs.msg import PoseStamped, Twist
from rcl_interfaces.msg import ParameterValue
from std_msgs.msg import Float64, Float64MultiArray

from live_view import core


def test_whitelist_matches_whole_names_only():
    f = core.NameFilter('topic_whitelist', ['/ardrone/.*', '/clock'])
    assert f('/ardrone/sonar_height') and f('/clock')
    assert not f('/x80sv/odom') and not f('/clock2') and not f('/ns/ardrone/x')


def test_invalid_whitelist_regex_is_one_clear_error():
    with pytest.raises(ValueError, match=r"topic_whitelist: invalid regular expression '\(\['"):
        core.NameFilter('topic_whitelist', ['(['])


def test_capabilities_add_time_with_sim_time_and_refuse_unknown():
    assert core.check_capabilities(['parameters'], use_sim_time=True) == {'parameters', 'time'}
    assert core.check_capabilities(core.DEFAULT_CAPABILITIES, use_sim_time=False) == set(core.DEFAULT_CAPABILITIES)
    with pytest.raises(ValueError, match="unknown capability 'clientpublish'"):
        core.check_capabilities(['clientpublish'], use_sim_time=False)


def test_hidden_names():
    assert core.is_hidden('/ardrone/_action/status') and core.is_hidden('/_parameter_events')
    assert not core.is_hidden('/ardrone/sonar_height')


@pytest.fixture
def share(tmp_path):
    root = tmp_path / 'share' / 'demo_pkg'
    (root / 'urdf').mkdir(parents=True)
    (root / 'urdf' / 'drone.urdf').write_text('<robot name="drone"/>')
    (tmp_path / 'secret.txt').write_text('not an asset')
    # a --symlink-install share directory links its files to the source tree
    (tmp_path / 'src.urdf').write_text('<robot name="linked"/>')
    os.symlink(tmp_path / 'src.urdf', root / 'urdf' / 'linked.urdf')

    def share_dir(package):
        if package != 'demo_pkg':
            raise LookupError(package)
        return str(root)

    return share_dir, root


def test_asset_resolves_under_the_share_directory(share):
    share_dir, root = share
    assert core.resolve_asset('package://demo_pkg/urdf/drone.urdf', share_dir) == str(root / 'urdf' / 'drone.urdf')
    linked = core.resolve_asset('package://demo_pkg/urdf/linked.urdf', share_dir)
    assert open(linked).read() == '<robot name="linked"/>'


@pytest.mark.parametrize(
    'uri,reason',
    [
        ('package://demo_pkg/../secret.txt', r'"\.\."'),
        ('package://demo_pkg/urdf/../../secret.txt', r'"\.\."'),
        ('package://demo_pkg//etc/passwd', 'empty'),
        ('package://demo_pkg/%2e%2e/secret.txt', 'no such file'),
        ('package://demo_pkg/urdf\\..\\..\\secret.txt', 'refused'),
        ('package://demo_pkg/./urdf/drone.urdf', 'refused'),
        ('file:///etc/passwd', 'only package://'),
        ('package://other_pkg/x.urdf', 'unknown package'),
        ('package://demo_pkg/urdf/missing.urdf', 'no such file'),
    ],
)
def test_asset_refusals(share, uri, reason):
    share_dir, _ = share
    with pytest.raises(core.AssetError, match=reason):
        core.resolve_asset(uri, share_dir)


def test_asset_uri_allowlist_is_the_stock_default(share):
    """foxglove_bridge's default allowlist: meshes and URDFs pass, other files of the package do not."""
    share_dir, root = share
    (root / 'config.yaml').write_text('secret: 1')
    (root / 'meshes').mkdir()
    (root / 'meshes' / 'body.stl').write_bytes(b'solid body')
    allowed = core.NameFilter('asset_uri_allowlist', core.DEFAULT_ASSET_URI_ALLOWLIST)
    assert core.resolve_asset('package://demo_pkg/urdf/drone.urdf', share_dir, allowed).endswith('drone.urdf')
    assert core.resolve_asset('package://demo_pkg/meshes/body.stl', share_dir, allowed).endswith('body.stl')
    with pytest.raises(core.AssetError, match='refused by asset_uri_allowlist'):
        core.resolve_asset('package://demo_pkg/config.yaml', share_dir, allowed)
    assert core.resolve_asset('package://demo_pkg/config.yaml', share_dir).endswith('config.yaml')


def test_parameter_names_split_at_the_first_dot():
    assert core.split_parameter_name('/ardrone/altitude_controller.controller') == (
        '/ardrone/altitude_controller',
        'controller',
    )
    assert core.split_parameter_name('/n.qos_overrides./clock.depth') == ('/n', 'qos_overrides./clock.depth')
    with pytest.raises(ValueError):
        core.split_parameter_name('controller')


def test_parameter_values_round_trip_and_keep_the_declared_type():
    # JSON 2.0 arrives as 2: a double parameter stays a double
    v = core.native_to_ros_value(2, core.P_DOUBLE, ParameterValue)
    assert v.type == core.P_DOUBLE and v.double_value == 2.0
    v = core.native_to_ros_value(3.0, core.P_INTEGER, ParameterValue)
    assert v.type == core.P_INTEGER and v.integer_value == 3
    v = core.native_to_ros_value('pv_mrac', core.P_STRING, ParameterValue)
    assert core.ros_value_to_native(v) == 'pv_mrac'
    v = core.native_to_ros_value([1, 2.5], core.P_DOUBLE_ARRAY, ParameterValue)
    assert v.type == core.P_DOUBLE_ARRAY and core.ros_value_to_native(v) == [1.0, 2.5]
    v = core.native_to_ros_value([True, False], core.P_BOOL_ARRAY, ParameterValue)
    assert core.ros_value_to_native(v) == [True, False]
    v = core.native_to_ros_value(b'\x01\x02', core.P_BYTE_ARRAY, ParameterValue)
    assert core.ros_value_to_native(v) == b'\x01\x02'
    with pytest.raises(ValueError, match='one type'):
        core.native_to_ros_value([1, 'a'], core.P_NOT_SET, ParameterValue)


def test_json_fills_nested_messages():
    msg = core.fill_message(
        PoseStamped(), {'header': {'frame_id': 'odom', 'stamp': {'sec': 3}}, 'pose': {'position': {'x': 1, 'y': 2.5}}}
    )
    assert msg.header.frame_id == 'odom' and msg.header.stamp.sec == 3
    assert msg.pose.position.x == 1.0 and msg.pose.position.y == 2.5 and msg.pose.orientation.w == 1.0
    twist = core.fill_message(Twist(), {'linear': {'z': 0.5}})
    assert twist.linear.z == 0.5
    arr = core.fill_message(Float64MultiArray(), {'data': [1, 2], 'layout': {'dim': [{'label': 'a', 'size': 2}]}})
    assert list(arr.data) == [1.0, 2.0] and arr.layout.dim[0].label == 'a'


@pytest.mark.parametrize(
    'data,reason',
    [
        ({'dat': 1.0}, "no field 'dat'"),
        ({'data': 'high'}, 'expected a number'),
        ({'data': math.nan}, 'not a finite number'),
        ([1.0], 'expected a JSON object'),
    ],
)
def test_json_rejects_bad_input(data, reason):
    with pytest.raises(ValueError, match=reason):
        core.fill_message(Float64(), data)


def test_message_to_json_and_classes():
    assert core.message_to_json(core.fill_message(Twist(), {'linear': {'x': 1}}))['linear'] == {
        'x': 1.0,
        'y': 0.0,
        'z': 0.0,
    }
    assert core.message_class('std_msgs/msg/Float64') is Float64
    assert core.message_class('std_srvs/srv/Trigger', 'srv').__name__ == 'Trigger'
    with pytest.raises(ValueError, match='unknown type'):
        core.message_class('std_msgs/msg/Nope')


def test_service_definitions_split_and_concatenate():
    request, response = core.service_definitions('rcl_interfaces/srv/SetParameters')
    assert request.startswith('# A list of parameters to set.') or 'Parameter[] parameters' in request
    assert '\nMSG: rcl_interfaces/Parameter\n' in request and '\nMSG: rcl_interfaces/ParameterValue\n' in request
    assert 'SetParametersResult[] results' in response and '\nMSG: rcl_interfaces/SetParametersResult\n' in response
    assert '---' not in request.replace('=' * 80, '')
    with pytest.raises(ValueError, match='no definition'):
        core.service_definitions('std_srvs/srv/Nope')


def test_drop_counter_counts_sdk_reports():
    counter = core.DropCounter()
    assert not counter.sdk_record('Registered client 127.0.0.1:5000')
    assert counter.sdk_record('outbox for client 127.0.0.1:5000 full')
    assert counter.sdk_record('outbox for client 127.0.0.1:5000 full')
    counter.add('oversize')
    snap = counter.snapshot()
    assert (snap.slow_client, snap.oversize, snap.rejected) == (2, 1, 0)
    assert counter.slow_clients == {'127.0.0.1:5000': 2}
    counter.add('rejected', 2)
    assert snap.rejected == 0 and counter.snapshot().rejected == 2  # a snapshot is a copy
    with pytest.raises(KeyError, match='overisze'):  # a misspelt cause is refused, not counted anew
        counter.add('overisze')
    assert counter.snapshot() == core.DropCounts(slow_client=2, oversize=1, rejected=2)


def test_drop_counter_per_client_and_per_channel():
    """Two clients: only the slow one's notices count against it and against the channels it held
    at each notice; a count the SDK names is added; a client that left is forgotten once reported."""
    counter = core.DropCounter()
    for line in (
        'Registered client 127.0.0.1:5000',
        'Registered client 127.0.0.1:6000',
        'Client 127.0.0.1:5000 subscribed to channel 1 with subscription id 1',
        'Client 127.0.0.1:5000 subscribed to channel 2 with subscription id 2',
        'Client 127.0.0.1:6000 subscribed to channel 1 with subscription id 1',
    ):
        counter.sdk_record(line)
    assert counter.sdk_record('outbox for client 127.0.0.1:5000 full')
    assert counter.sdk_record('Client 127.0.0.1:5000 unsubscribed from channel 2')
    assert counter.sdk_record('outbox for client 127.0.0.1:5000 full, dropped 7 messages')
    counter.add('oversize', topic='/big')
    counter.add('oversize', topic='/big')
    clients = {c.address: c for c in counter.client_snapshot()}
    slow, fine = clients['127.0.0.1:5000'], clients['127.0.0.1:6000']
    assert (slow.outbox_full, slow.dropped, slow.channels) == (2, 7, {1})
    assert slow.outbox_full_by_channel == {1: 2, 2: 1}
    assert (fine.outbox_full, fine.dropped, fine.outbox_full_by_channel, fine.channels) == (0, 0, {}, {1})
    assert counter.oversize_topics() == {'/big': 2} and counter.snapshot().oversize == 2
    assert not counter.sdk_record('Unregistered client 127.0.0.1:5000')
    assert [c.connected for c in counter.client_snapshot()] == [False, True]
    counter.forget_disconnected()
    assert [c.address for c in counter.client_snapshot()] == ['127.0.0.1:6000']

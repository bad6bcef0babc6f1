"""docs/architecture.md §1: a simulator node is a drop-in replacement for the matching driver node — same
topics, types and QoS-compatible publishers. Each pair is started side by side in its own
namespace and the graph is compared."""
import re

import pytest
from rclpy.qos import ReliabilityPolicy

from demo import X80SV_PARAMS

# Real-time multi-process runs on a 2-core machine: one retry, like launch_testing's retry_on_failure.
pytestmark = [pytest.mark.ros, pytest.mark.slow, pytest.mark.flaky(reruns=1)]


def interface(probe, namespace):
    """{relative topic: (types, reliability of every publisher)} under a namespace, plus the
    subscriptions, as the graph reports them."""
    node = probe.node
    pubs, subs = {}, {}
    for name, types in node.get_topic_names_and_types():
        if not name.startswith(namespace + '/'):
            continue
        relative = name[len(namespace) + 1:]
        publishers = [i for i in node.get_publishers_info_by_topic(name) if i.node_namespace == namespace]
        subscribers = [i for i in node.get_subscriptions_info_by_topic(name) if i.node_namespace == namespace]
        if publishers:
            pubs[relative] = (tuple(types), {i.qos_profile.reliability for i in publishers})
        if subscribers:
            subs[relative] = tuple(types)
    return pubs, subs


def wait_interfaces(probe, namespaces, expected_topic):
    probe.wait_until(lambda: all(expected_topic in interface(probe, ns)[0] for ns in namespaces), 30,
                     f'{expected_topic} in {namespaces}')


def compare(probe, sim_ns, driver_ns, ignore=()):
    sim_pubs, sim_subs = interface(probe, sim_ns)
    drv_pubs, drv_subs = interface(probe, driver_ns)
    skip = re.compile('|'.join(ignore)) if ignore else None
    keep = (lambda d: {k: v for k, v in d.items() if not (skip and skip.fullmatch(k))})
    drv_pubs, sim_pubs = keep(drv_pubs), keep(sim_pubs)
    # Everything the driver offers, the simulator offers with the same type, reliably.
    for topic, (types, reliability) in drv_pubs.items():
        assert topic in sim_pubs, f'{sim_ns} lacks {topic}'
        assert sim_pubs[topic][0] == types, f'{topic}: {sim_pubs[topic][0]} != {types}'
        assert sim_pubs[topic][1] == {ReliabilityPolicy.RELIABLE} == reliability, topic
    for topic, types in keep(drv_subs).items():
        assert keep(sim_subs).get(topic) == types, f'{sim_ns} does not subscribe {topic} as {types}'
    return sim_pubs, drv_pubs


def compare_frames(probe, frames, sim_ns, driver_ns, static_children):
    """TF and robot_description, driver against simulator: each runs with frame_prefix
    '<namespace>/'; with the prefixes removed, odom -> base_link, every static transform (field
    by field) and the URDF are identical, and both offer /tf and /tf_static with tf2's QoS."""
    from rclpy.qos import DurabilityPolicy
    from std_msgs.msg import String
    from tf_probe import LATCHED, static_fields

    sim, real = sim_ns.strip('/') + '/', driver_ns.strip('/') + '/'
    for prefix in (sim, real):
        frames.wait_dynamic(f'{prefix}odom', f'{prefix}base_link')
    tables = []
    for prefix in (sim, real):
        static = frames.wait_static({prefix + c for c in static_children})
        tables.append({child[len(prefix):]: (f[0][len(prefix):], f[1][len(prefix):], *f[2:])
                       for child, f in ((c, static_fields(t)) for c, t in static.items())})
        assert all(t.header.frame_id.startswith(prefix) for t in static.values())
    assert tables[0] == tables[1]
    assert set(tables[0]) == set(static_children)
    descriptions = {}
    for ns in (sim_ns, driver_ns):
        descriptions[ns] = probe.wait_for_topic(String, f'{ns}/robot_description', qos=LATCHED)[-1].data
    assert descriptions[sim_ns] == descriptions[driver_ns]
    # (the graph reports durability and reliability; history depth is not discoverable)
    for topic, durability in (('/tf', DurabilityPolicy.VOLATILE), ('/tf_static', DurabilityPolicy.TRANSIENT_LOCAL),
                              (f'{driver_ns}/robot_description', DurabilityPolicy.TRANSIENT_LOCAL)):
        offered = {i.node_namespace: (i.qos_profile.durability, i.qos_profile.reliability)
                   for i in probe.node.get_publishers_info_by_topic(topic)}
        expected = (durability, ReliabilityPolicy.RELIABLE)
        assert offered[driver_ns] == expected, topic
        sim_topic = topic if topic.startswith('/tf') else f'{sim_ns}/robot_description'
        assert {(i.qos_profile.durability, i.qos_profile.reliability) for i in
                probe.node.get_publishers_info_by_topic(sim_topic) if i.node_namespace == sim_ns} == {expected}


def test_quad_sim_node_is_a_drop_in_for_the_ardrone_driver(launcher, probe):
    from tf_probe import TfProbe
    frames = TfProbe(probe, '/real')
    emulator = launcher.run('ardrone_driver', 'ardrone_emulator', '--at-port', '0', '--navdata-port', '0',
                            '--video-port', '0', '--control-port', '0', '--quiet')
    match = emulator.wait_for_output(r'at=(\d+) navdata=(\d+)', timeout=30)
    launcher.run('ardrone_driver', 'ardrone_driver_node', ros_args=['-r', '__ns:=/real'],
                 params={'drone_ip': '127.0.0.1', 'at_port': int(match.group(1)),
                         'navdata_port': int(match.group(2)), 'frame_prefix': 'real/'}).wait_for_output('ready', timeout=30)
    launcher.run('quad_sim', 'quad_sim_node', ros_args=['-r', '__ns:=/sim'],
                 params={'frame_prefix': 'sim/'}).wait_for_output('ready', timeout=30)
    wait_interfaces(probe, ['/real', '/sim'], 'sonar_height')
    _, drv_pubs = compare(probe, '/sim', '/real')
    assert {'sonar_height', 'odom', 'imu', 'battery', 'state', 'robot_description'} <= set(drv_pubs)
    for topic in ('cmd_vel', 'takeoff', 'land', 'reset'):
        assert topic in interface(probe, '/real')[1] and topic in interface(probe, '/sim')[1]
    compare_frames(probe, frames, '/sim', '/real',
                   {'sonar_link', 'front_camera_optical_frame', 'bottom_camera_optical_frame'})


def test_unicycle_sim_node_is_a_drop_in_for_the_x80sv_driver(launcher, probe):
    from tf_probe import TfProbe
    from robot_common.robot_config import load_robot_config
    frames = TfProbe(probe, '/real')
    emulator = launcher.run('x80sv_driver', 'x80sv_emulator', '--port', '0')
    port = int(emulator.wait_for_output(r'ready on 127\.0\.0\.1:(\d+)', timeout=30).group(1))
    launcher.run('x80sv_driver', 'x80sv_driver_node', ros_args=['-r', '__ns:=/real', *X80SV_PARAMS],
                 params={'robot_ip': '127.0.0.1', 'robot_port': port,
                         'frame_prefix': 'real/'}).wait_for_output('ready', timeout=30)
    launcher.run('quad_sim', 'unicycle_sim_node', ros_args=['-r', '__ns:=/sim', *X80SV_PARAMS],
                 params={'frame_prefix': 'sim/'}).wait_for_output('ready', timeout=30)
    wait_interfaces(probe, ['/real', '/sim'], 'odom')
    _, drv_pubs = compare(probe, '/sim', '/real')
    expected = ({'odom', 'joint_states', 'battery', 'robot_description'} | {f'ir_{i}' for i in range(7)}
                | {f'sonar_{i}' for i in range(3)})
    assert expected <= set(drv_pubs)
    assert 'cmd_vel' in interface(probe, '/real')[1] and 'cmd_vel' in interface(probe, '/sim')[1]
    compare_frames(probe, frames, '/sim', '/real', {s.frame_id for s in load_robot_config().sensors})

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


def ardrone_endpoints(probe, namespace):
    """{relative topic: {(types, reliability, durability), ...}} of the publishers and of the
    subscriptions of the nodes in ``namespace`` (the AR.Drone pair), as the graph reports them."""
    node = probe.node
    pubs, subs = {}, {}
    for name, types in node.get_topic_names_and_types():
        relative = name[len(namespace) + 1:] if name.startswith(namespace + '/') else name
        for table, infos in ((pubs, node.get_publishers_info_by_topic(name)),
                             (subs, node.get_subscriptions_info_by_topic(name))):
            found = {(tuple(types), i.qos_profile.reliability, i.qos_profile.durability)
                     for i in infos if i.node_namespace == namespace}
            if found:
                table[relative] = found
    return pubs, subs


def ardrone_services(probe, namespace):
    return {name[len(namespace) + 1:]: tuple(types) for name, types in probe.node.get_service_names_and_types()
            if name.startswith(namespace + '/') and '/' not in name[len(namespace) + 1:]}


def test_quad_sim_node_is_a_drop_in_for_the_ardrone_driver(launcher, probe):
    """Issue 11 §2 / 12 §4: both nodes are built from robot_common.ardrone_interface: same topics,
    types and QoS (reliability and durability, publishers and subscriptions), frame ids, shared
    parameter names and defaults, and services."""
    from adaptive_nav_interfaces.msg import FlightState, Navdata
    from nav_msgs.msg import Odometry
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import BatteryState, Imu, Range
    from tf_probe import TfProbe

    from robot_common import ardrone_interface as iface
    frames = TfProbe(probe, '/real')
    emulator = launcher.run('ardrone_driver', 'ardrone_emulator', '--at-port', '0', '--navdata-port', '0',
                            '--video-port', '0', '--control-port', '0', '--quiet')
    match = emulator.wait_for_output(r'at=(\d+) navdata=(\d+)', timeout=30)
    launcher.run('ardrone_driver', 'ardrone_driver_node', ros_args=['-r', '__ns:=/real'],
                 params={'drone_ip': '127.0.0.1', 'at_port': int(match.group(1)), 'navdata_port': int(match.group(2)),
                         'frame_prefix': 'real/'}).wait_for_output('ready', timeout=30)
    launcher.run('quad_sim', 'quad_sim_node', ros_args=['-r', '__ns:=/sim'],
                 params={'frame_prefix': 'sim/'}).wait_for_output('ready', timeout=30)
    table = {t.name: t for t in iface.TOPICS}
    relative = [name for name in table if not name.startswith('/')]
    probe.wait_until(lambda: all(set(relative) <= set(ardrone_endpoints(probe, ns)[0]) | set(ardrone_endpoints(
        probe, ns)[1]) for ns in ('/real', '/sim')), 30, 'the pair\'s topics')
    real_pubs, real_subs = ardrone_endpoints(probe, '/real')
    sim_pubs, sim_subs = ardrone_endpoints(probe, '/sim')
    qos = {'reliable': (ReliabilityPolicy.RELIABLE, DurabilityPolicy.VOLATILE),
           'command': (ReliabilityPolicy.BEST_EFFORT, DurabilityPolicy.VOLATILE),
           'state': (ReliabilityPolicy.RELIABLE, DurabilityPolicy.TRANSIENT_LOCAL)}
    for name, entry in table.items():
        ours = real_pubs if entry.direction == 'pub' else real_subs
        theirs = sim_pubs if entry.direction == 'pub' else sim_subs
        expected = {(('/'.join(entry.type.split('/')),), *qos[entry.qos])}
        assert ours.get(name) == expected, (name, ours.get(name))
        assert theirs.get(name) == expected, (name, theirs.get(name))
    # every other endpoint of the driver the simulator has too, identically
    for topic, found in real_pubs.items():
        assert sim_pubs.get(topic) == found, topic
    for topic, found in real_subs.items():
        assert sim_subs.get(topic) == found, topic

    services = {s.name: (s.type,) for s in iface.SERVICES}
    real, sim = ardrone_services(probe, '/real'), ardrone_services(probe, '/sim')
    assert {k: v for k, v in real.items() if k in services} == services
    assert {k: v for k, v in sim.items() if k in services} == services
    assert {k for k in real if not k.startswith('ardrone_driver/')} == {k for k in sim if not k.startswith('quad_sim/')}

    shared = tuple(n for n in iface.SHARED_PARAMETER_NAMES if n != 'frame_prefix')
    real_params = {n: v for n, (_t, v) in probe.get_parameters('/real/ardrone_driver', list(shared)).items()}
    sim_params = {n: v for n, (_t, v) in probe.get_parameters('/sim/quad_sim', list(shared)).items()}
    assert real_params == sim_params
    assert real_params == {p.name: p.default for p in iface.SHARED_PARAMETERS if p.name in shared}

    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    for msg_type, name, qos_profile in ((Range, 'sonar_height', None), (Imu, 'imu', None), (Odometry, 'odom', None),
                                        (BatteryState, 'battery', None), (Navdata, 'navdata', None),
                                        (FlightState, 'state', latched)):
        ids = []
        for ns, prefix in (('/real', 'real/'), ('/sim', 'sim/')):
            msg = probe.wait_for_topic(msg_type, f'{ns}/{name}', qos=qos_profile, timeout=30)[-1]
            frame = msg.header.frame_id
            assert frame.startswith(prefix), (ns, name, frame)
            child = getattr(msg, 'child_frame_id', '')
            ids.append((frame[len(prefix):], child[len(prefix):] if child else ''))
        assert ids[0] == ids[1], (name, ids)
        assert ids[0][0] == iface.FRAMES[name], (name, ids[0])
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

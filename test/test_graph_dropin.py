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
        relative = name[len(namespace) + 1 :]
        publishers = [i for i in node.get_publishers_info_by_topic(name) if i.node_namespace == namespace]
        subscribers = [i for i in node.get_subscriptions_info_by_topic(name) if i.node_namespace == namespace]
        if publishers:
            pubs[relative] = (tuple(types), {i.qos_profile.reliability for i in publishers})
        if subscribers:
            subs[relative] = tuple(types)
    return pubs, subs


def wait_interfaces(probe, namespaces, expected_topic):
    probe.wait_until(
        lambda: all(expected_topic in interface(probe, ns)[0] for ns in namespaces),
        30,
        f'{expected_topic} in {namespaces}',
    )


def compare(probe, sim_ns, driver_ns, ignore=()):
    sim_pubs, sim_subs = interface(probe, sim_ns)
    drv_pubs, drv_subs = interface(probe, driver_ns)
    skip = re.compile('|'.join(ignore)) if ignore else None

    def keep(d):
        return {k: v for k, v in d.items() if not (skip and skip.fullmatch(k))}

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
        tables.append(
            {
                child[len(prefix) :]: (f[0][len(prefix) :], f[1][len(prefix) :], *f[2:])
                for child, f in ((c, static_fields(t)) for c, t in static.items())
            }
        )
        assert all(t.header.frame_id.startswith(prefix) for t in static.values())
    assert tables[0] == tables[1]
    assert set(tables[0]) == set(static_children)
    descriptions = {}
    for ns in (sim_ns, driver_ns):
        descriptions[ns] = probe.wait_for_topic(String, f'{ns}/robot_description', qos=LATCHED)[-1].data
    assert descriptions[sim_ns] == descriptions[driver_ns]
    # (the graph reports durability and reliability; history depth is not discoverable)
    for topic, durability in (
        ('/tf', DurabilityPolicy.VOLATILE),
        ('/tf_static', DurabilityPolicy.TRANSIENT_LOCAL),
        (f'{driver_ns}/robot_description', DurabilityPolicy.TRANSIENT_LOCAL),
    ):
        offered = {
            i.node_namespace: (i.qos_profile.durability, i.qos_profile.reliability)
            for i in probe.node.get_publishers_info_by_topic(topic)
        }
        expected = (durability, ReliabilityPolicy.RELIABLE)
        assert offered[driver_ns] == expected, topic
        sim_topic = topic if topic.startswith('/tf') else f'{sim_ns}/robot_description'
        assert {
            (i.qos_profile.durability, i.qos_profile.reliability)
            for i in probe.node.get_publishers_info_by_topic(sim_topic)
            if i.node_namespace == sim_ns
        } == {expected}


def ardrone_endpoints(probe, namespace):
    """{relative topic: {(types, reliability, durability), ...}} of the publishers and of the
    subscriptions of the nodes in ``namespace`` (the AR.Drone pair), as the graph reports them."""
    node = probe.node
    pubs, subs = {}, {}
    for name, types in node.get_topic_names_and_types():
        relative = name[len(namespace) + 1 :] if name.startswith(namespace + '/') else name
        for table, infos in (
            (pubs, node.get_publishers_info_by_topic(name)),
            (subs, node.get_subscriptions_info_by_topic(name)),
        ):
            found = {
                (tuple(types), i.qos_profile.reliability, i.qos_profile.durability)
                for i in infos
                if i.node_namespace == namespace
            }
            if found:
                table[relative] = found
    return pubs, subs


def ardrone_services(probe, namespace):
    return {
        name[len(namespace) + 1 :]: tuple(types)
        for name, types in probe.node.get_service_names_and_types()
        if name.startswith(namespace + '/') and '/' not in name[len(namespace) + 1 :]
    }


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
    emulator = launcher.run(
        'ardrone_driver',
        'ardrone_emulator',
        '--at-port',
        '0',
        '--navdata-port',
        '0',
        '--video-port',
        '0',
        '--control-port',
        '0',
        '--quiet',
    )
    match = emulator.wait_for_output(r'at=(\d+) navdata=(\d+)', timeout=30)
    launcher.run(
        'ardrone_driver',
        'ardrone_driver_node',
        ros_args=['-r', '__ns:=/real'],
        params={
            'drone_ip': '127.0.0.1',
            'at_port': int(match.group(1)),
            'navdata_port': int(match.group(2)),
            'frame_prefix': 'real/',
        },
    ).wait_for_output('ready', timeout=30)
    launcher.run(
        'quad_sim', 'quad_sim_node', ros_args=['-r', '__ns:=/sim'], params={'frame_prefix': 'sim/'}
    ).wait_for_output('ready', timeout=30)
    table = {t.name: t for t in iface.TOPICS}
    relative = [name for name in table if not name.startswith('/')]
    probe.wait_until(
        lambda: all(
            set(relative) <= set(ardrone_endpoints(probe, ns)[0]) | set(ardrone_endpoints(probe, ns)[1])
            for ns in ('/real', '/sim')
        ),
        30,
        'the pair\'s topics',
    )
    real_pubs, real_subs = ardrone_endpoints(probe, '/real')
    sim_pubs, sim_subs = ardrone_endpoints(probe, '/sim')
    qos = {
        'reliable': (ReliabilityPolicy.RELIABLE, DurabilityPolicy.VOLATILE),
        'command': (ReliabilityPolicy.BEST_EFFORT, DurabilityPolicy.VOLATILE),
        'state': (ReliabilityPolicy.RELIABLE, DurabilityPolicy.TRANSIENT_LOCAL),
    }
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
    for msg_type, name, qos_profile in (
        (Range, 'sonar_height', None),
        (Imu, 'imu', None),
        (Odometry, 'odom', None),
        (BatteryState, 'battery', None),
        (Navdata, 'navdata', None),
        (FlightState, 'state', latched),
    ):
        ids = []
        for ns, prefix in (('/real', 'real/'), ('/sim', 'sim/')):
            msg = probe.wait_for_topic(msg_type, f'{ns}/{name}', qos=qos_profile, timeout=30)[-1]
            frame = msg.header.frame_id
            assert frame.startswith(prefix), (ns, name, frame)
            child = getattr(msg, 'child_frame_id', '')
            ids.append((frame[len(prefix) :], child[len(prefix) :] if child else ''))
        assert ids[0] == ids[1], (name, ids)
        assert ids[0][0] == iface.FRAMES[name], (name, ids[0])
    compare_frames(
        probe, frames, '/sim', '/real', {'sonar_link', 'front_camera_optical_frame', 'bottom_camera_optical_frame'}
    )


# ---------------------------------------------------------------------------- X80SV pair (#11 §2)

X80SV_SHARED = ('cmd_vel_timeout', 'stamped', 'publish_tf', 'frame_prefix', 'diagnostics_period', 'use_sim_time')


def x80sv_endpoints(probe, namespace):
    """{(topic, 'pub'|'sub'): (types, {(reliability, durability)})} of the nodes in ``namespace``, as
    the graph reports them (topics under the namespace relative, others absolute)."""
    node = probe.node
    out = {}
    for name, types in node.get_topic_names_and_types():
        key = name[len(namespace) + 1 :] if name.startswith(namespace + '/') else name
        for kind, infos in (
            ('pub', node.get_publishers_info_by_topic(name)),
            ('sub', node.get_subscriptions_info_by_topic(name)),
        ):
            mine = {
                (i.qos_profile.reliability, i.qos_profile.durability) for i in infos if i.node_namespace == namespace
            }
            if mine:
                out[key, kind] = (tuple(types), mine)
    return out


def x80sv_help_endpoints(package, executable):
    """{(topic, 'pub'|'sub'): 'type  [reliability, durability, depth N]'} from ``--help``: the
    node's declared table, which also gives the depth (the graph does not report history/depth)."""
    import subprocess
    from ros_harness import executable as installed

    text = subprocess.run(
        [installed(package, executable), '--help'], capture_output=True, text=True, timeout=30, check=True
    ).stdout
    out, kind = {}, None
    for line in text.splitlines():
        if line in ('publishes:', 'subscribes:'):
            kind = 'pub' if line == 'publishes:' else 'sub'
        elif not line.startswith('  '):
            kind = None if line.strip() else kind
        elif kind and not line.startswith('      '):
            name, rest = line.strip().split(None, 1)
            out[name, kind] = rest
    return out


def x80sv_call(probe, srv_type, service, request, timeout=20.0):
    """One service call from the probe. The client is left to the probe's node: destroying it while
    the probe's executor thread waits on it kills that thread (rclpy InvalidHandle)."""
    import threading

    client = probe.node.create_client(srv_type, service)
    assert client.wait_for_service(timeout_sec=timeout), f'{service} not offered'
    done = threading.Event()
    future = client.call_async(request)
    future.add_done_callback(lambda _f: done.set())
    assert done.wait(timeout), f'{service}: no answer in {timeout} s'
    return future.result()


def x80sv_parameters(probe, node_name):
    """{name: (value, type, description, read_only, constraints, ranges)} of a running node."""
    from rcl_interfaces.srv import ListParameters

    names = list(
        x80sv_call(probe, ListParameters, f'{node_name}/list_parameters', ListParameters.Request()).result.names
    )
    described = probe.describe_parameters(node_name, names)
    values = probe.get_parameters(node_name, names)
    out = {}
    for name in names:
        d, (_kind, value) = described[name], values[name]
        ranges = (
            [(r.from_value, r.to_value) for r in d.floating_point_range],
            [(r.from_value, r.to_value) for r in d.integer_range],
        )
        out[name] = (
            list(value) if isinstance(value, (list, tuple)) else value,
            d.type,
            d.description,
            d.read_only,
            d.additional_constraints,
            ranges,
        )
    return out


def test_unicycle_sim_node_is_a_drop_in_for_the_x80sv_driver(launcher, probe):
    """Driver + emulator against the simulator, each in its own namespace with its own frame_prefix:
    every endpoint of the driver (publishers AND subscriptions) exists in the simulator with the same
    type, reliability, durability and (declared) depth; a best-effort teleop drives both; the shared
    parameters have the same names, values and descriptors; odom, Range and TF carry the same frame
    ids (prefix aside), field of view, radiation type and odometry covariance."""
    import math
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import Odometry
    from rclpy.qos import DurabilityPolicy, QoSProfile
    from sensor_msgs.msg import Range
    from tf_probe import TfProbe
    from robot_common.robot_config import default_config_path, load_robot_config, load_robot_parameters

    config = load_robot_config()
    frames = TfProbe(probe, '/real')
    emulator = launcher.run('x80sv_driver', 'x80sv_emulator', '--port', '0')
    port = int(emulator.wait_for_output(r'ready on 127\.0\.0\.1:(\d+)', timeout=30).group(1))
    launcher.run(
        'x80sv_driver',
        'x80sv_driver_node',
        ros_args=['-r', '__ns:=/real', *X80SV_PARAMS],
        params={'robot_ip': '127.0.0.1', 'robot_port': port, 'frame_prefix': 'real/'},
    ).wait_for_output('ready', timeout=30)
    launcher.run(
        'quad_sim', 'unicycle_sim_node', ros_args=['-r', '__ns:=/sim', *X80SV_PARAMS], params={'frame_prefix': 'sim/'}
    ).wait_for_output('ready', timeout=30)
    wait_interfaces(probe, ['/real', '/sim'], 'odom')
    ranges = {
        range_topic: {ns: probe.subscribe(Range, f'{ns}/{range_topic}') for ns in ('/real', '/sim')}
        for range_topic in (s.frame_id[: -len('_link')] for s in config.sensors)
    }
    odoms = {ns: probe.subscribe(Odometry, f'{ns}/odom') for ns in ('/real', '/sim')}

    # 1. the graph: every endpoint of the driver is the simulator's, QoS as discovered
    probe.wait_until(
        lambda: (
            ('cmd_vel', 'sub') in x80sv_endpoints(probe, '/real')
            and ('cmd_vel', 'sub') in x80sv_endpoints(probe, '/sim')
        ),
        30,
        'cmd_vel subscriptions',
    )
    real, sim = x80sv_endpoints(probe, '/real'), x80sv_endpoints(probe, '/sim')
    for key, offered in real.items():
        assert key in sim, f'the simulator lacks {key}'
        assert sim[key] == offered, f'{key}: simulator {sim[key]} != driver {offered}'
    expected = {'odom', 'joint_states', 'battery', 'robot_description', '/tf', '/tf_static', '/diagnostics'} | set(
        ranges
    )
    assert expected <= {topic for topic, kind in real if kind == 'pub'}
    assert real['cmd_vel', 'sub'] == (
        ('geometry_msgs/msg/Twist',),
        {(ReliabilityPolicy.BEST_EFFORT, DurabilityPolicy.VOLATILE)},
    )
    # the declared tables (with depth), and that they are what the graph shows
    declared = {
        '/real': x80sv_help_endpoints('x80sv_driver', 'x80sv_driver_node'),
        '/sim': x80sv_help_endpoints('quad_sim', 'unicycle_sim_node'),
    }
    for key, line in declared['/real'].items():
        assert declared['/sim'].get(key) == line, f'{key}: declared {declared["/sim"].get(key)} != {line}'
        types, qos = real[key]
        reliability = {ReliabilityPolicy.RELIABLE: 'reliable', ReliabilityPolicy.BEST_EFFORT: 'best effort'}
        durability = {DurabilityPolicy.VOLATILE: 'volatile', DurabilityPolicy.TRANSIENT_LOCAL: 'transient local'}
        assert {f'{types[0]}  [{reliability[r]}, {durability[d]}, ' for r, d in qos} == {line[: line.index('depth')]}, (
            key
        )

    # 2. a best-effort teleop (what a reliable subscription would silently ignore) drives both
    best_effort = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
    teleop = probe.publisher(Twist, '/real/cmd_vel', best_effort)
    teleop_sim = probe.publisher(Twist, '/sim/cmd_vel', best_effort)
    for pub in (teleop, teleop_sim):
        probe.wait_for_subscribers(pub)
    forward = Twist()
    forward.linear.x = 0.2

    def both_moved():
        for pub in (teleop, teleop_sim):
            pub.publish(forward)
        return all(c.snapshot() and c.snapshot()[-1].pose.pose.position.x > 0.05 for c in odoms.values())

    probe.wait_until(both_moved, 20, 'a best-effort cmd_vel to move the emulated robot and the simulated one')

    # 3. parameters: names, values and descriptors of everything both declare
    params = {
        ns: x80sv_parameters(probe, f'{ns}/{name}')
        for ns, name in (('/real', 'x80sv_driver'), ('/sim', 'unicycle_sim'))
    }
    common = set(params['/real']) & set(params['/sim'])
    assert set(X80SV_SHARED) | set(load_robot_parameters(default_config_path())) <= common
    for name in common:
        drv, sim_param = params['/real'][name], params['/sim'][name]
        if name == 'frame_prefix':
            assert (drv[0], sim_param[0]) == ('real/', 'sim/') and drv[1:] == sim_param[1:]
        else:
            assert drv == sim_param, name

    # 4. frame ids and message contents
    odom = {ns: c.wait(1)[-1] for ns, c in odoms.items()}
    for ns, prefix in (('/real', 'real/'), ('/sim', 'sim/')):
        assert (odom[ns].header.frame_id, odom[ns].child_frame_id) == (f'{prefix}odom', f'{prefix}base_link')
    assert list(odom['/real'].pose.covariance) == list(odom['/sim'].pose.covariance)
    assert list(odom['/real'].twist.covariance) == list(odom['/sim'].twist.covariance)
    assert min(odom['/sim'].pose.covariance[i * 7] for i in range(6)) > 0
    for topic, pair in ranges.items():
        got = {ns: c.wait(1, timeout=20)[-1] for ns, c in pair.items()}
        fields = {
            ns: (m.header.frame_id.split('/', 1)[1], m.radiation_type, m.field_of_view, m.min_range, m.max_range)
            for ns, m in got.items()
        }
        assert fields['/real'] == fields['/sim'], topic
        assert got['/real'].header.frame_id == f'real/{topic}_link' and math.isfinite(got['/sim'].field_of_view)
    compare_frames(probe, frames, '/sim', '/real', {s.frame_id for s in config.sensors})

"""The launch-style harness itself: readiness gate, topic helpers, domain isolation, the
SIGINT → SIGTERM → SIGKILL escalation and the post-shutdown exit-code check."""

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import ros_harness
from std_msgs.msg import String

TALKER = str(Path(__file__).parent / 'fixtures' / 'harness_talker.py')
pytestmark = pytest.mark.ros


def test_node_ready_topic_and_clean_exit(launcher, probe):
    talker = launcher.spawn([sys.executable, TALKER])
    talker.wait_for_output(r'\bready\b', timeout=20)
    msgs = probe.wait_for_topic(String, 'chatter', count=3, timeout=20)
    assert all(m.data.startswith('hello ') for m in msgs)
    counts = [int(m.data.split()[1]) for m in msgs]
    assert counts == sorted(counts)
    collector = probe.subscribe(String, 'chatter')
    collector.wait(1, timeout=10)
    # SIGINT: the node's on_shutdown() still publishes with a valid context, then exits 0.
    assert talker.shutdown() == 0
    probe.wait_until(
        lambda: any(m.data == 'goodbye' for m in collector.snapshot()), 5, 'the goodbye message sent from on_shutdown()'
    )


def test_domains_are_isolated(ros_env, probe):
    """A node on another domain is invisible to this test's probe."""
    other = ros_harness.DomainLease()
    try:
        assert other.domain_id != int(ros_env['ROS_DOMAIN_ID'])
        env = dict(ros_env, ROS_DOMAIN_ID=str(other.domain_id))
        launch = ros_harness.Launcher(env)
        proc = launch.spawn([sys.executable, TALKER])
        proc.wait_for_output(r'\bready\b', timeout=20)
        collector = probe.subscribe(String, 'chatter')
        time.sleep(1.5)
        assert collector.snapshot() == []
        assert list(launch.shutdown_all().values()) == [0]
    finally:
        other.release()


def test_escalation_to_sigkill(ros_env):
    launch = ros_harness.Launcher(ros_env)
    proc = launch.spawn([sys.executable, TALKER, '--stubborn'])
    proc.wait_for_output('ready', timeout=20)
    started = time.monotonic()
    code = proc.shutdown()
    elapsed = time.monotonic() - started
    assert proc.signals_sent == ['SIGINT', 'SIGTERM', 'SIGKILL']
    assert code == -signal.SIGKILL
    assert 2 * ros_harness.SIGNAL_ESCALATION_S - 0.5 <= elapsed <= 2 * ros_harness.SIGNAL_ESCALATION_S + 3


def test_readiness_gate_fails_at_deadline(ros_env):
    launch = ros_harness.Launcher(ros_env)
    proc = launch.spawn([sys.executable, '-c', 'import time; print("starting", flush=True); time.sleep(30)'])
    with pytest.raises(AssertionError, match='within 0.5 s'):
        proc.wait_for_output('never printed', timeout=0.5)
    assert proc.shutdown() != 0  # killed by SIGINT: KeyboardInterrupt traceback, exit 1


def test_gate_reports_early_exit(ros_env):
    launch = ros_harness.Launcher(ros_env)
    proc = launch.spawn([sys.executable, '-c', 'raise SystemExit(3)'])
    with pytest.raises(AssertionError, match='exited with 3'):
        proc.wait_for_output('ready', timeout=10)


def test_param_formatting():
    assert ros_harness.format_param(True) == 'true'
    assert ros_harness.format_param([1.0, 2.5]) == '[1.0,2.5]'
    assert ros_harness.format_param(0.1) == '0.1'
    assert ros_harness.format_param('pv') == 'pv'


def test_a_rerun_is_named_in_the_report(tmp_path):
    """No silent reruns: a test that passed only on its retry is listed with the first failure."""
    import subprocess
    import sys

    (tmp_path / 'test_flaky.py').write_text(
        'import pytest\nSEEN = []\n\n\n@pytest.mark.flaky(reruns=1)\ndef test_once():\n'
        '    SEEN.append(1)\n    assert len(SEEN) > 1, "first try fails"\n',
        encoding='utf-8',
    )
    env = dict(
        os.environ, PYTHONPATH=os.pathsep.join([str(Path(__file__).resolve().parent), os.environ.get('PYTHONPATH', '')])
    )
    out = subprocess.run(
        [
            sys.executable,
            '-m',
            'pytest',
            '-p',
            'ros_harness',
            '-q',
            '-p',
            'no:cacheprovider',
            str(tmp_path / 'test_flaky.py'),
        ],
        capture_output=True,
        text=True,
        env=env,
        cwd=tmp_path,
        timeout=120,
    )
    assert out.returncode == 0, out.stdout + out.stderr
    assert 'needed their retry' in out.stdout
    assert 'RERUN ' in out.stdout and 'test_once: AssertionError: first try fails' in out.stdout


CROWD = str(Path(__file__).parent / 'fixtures' / 'discovery_crowd.py')
#: More participants than the LOCALHOST range's initial peers reach (participant ids 0..31).
CROWD_SIZE = 40


def _fresh_count(env: dict, limit: float) -> tuple[int, float]:
    out = subprocess.run(
        [sys.executable, CROWD, 'count', str(CROWD_SIZE), str(limit)],
        env=env,
        capture_output=True,
        text=True,
        timeout=limit + 60,
    )
    match = re.search(r'discovered (\d+) of \d+ in (\d+\.\d+) s', out.stdout)
    assert match, out.stdout + out.stderr
    return int(match.group(1)), float(match.group(2))


def _crowd(env: dict) -> 'ros_harness.Process':
    launch = ros_harness.Launcher(env)
    crowd = launch.spawn([sys.executable, CROWD, 'crowd', str(CROWD_SIZE)])
    crowd.wait_for_output(f'crowd of {CROWD_SIZE} ready', timeout=120)
    return crowd


def test_a_fresh_participant_discovers_a_crowded_domain(ros_env):
    """The ./ros2 flake's cause: with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST a fresh participant
    never sees participants with an id above 31, and learns others from their 3 s announcements;
    with the harness's discovery environment it sees all 40 (generous limit; the time is printed)."""
    stock = dict(ros_env, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    stock.pop('FASTRTPS_DEFAULT_PROFILES_FILE', None)
    crowd = _crowd(stock)
    try:
        seen, _ = _fresh_count(stock, limit=8.0)
    finally:
        assert crowd.shutdown() == 0, crowd.output
    assert seen < CROWD_SIZE, 'the LOCALHOST range reached every participant: the harness profile may be moot'

    crowd = _crowd(ros_env)
    try:
        seen, elapsed = _fresh_count(ros_env, limit=30.0)
    finally:
        assert crowd.shutdown() == 0, crowd.output
    print(f'harness discovery: a fresh participant saw {seen} of {CROWD_SIZE} in {elapsed:.2f} s')
    assert seen == CROWD_SIZE


def test_discovery_env_is_loopback_only(ros_env):
    assert ros_env['ROS_DOMAIN_ID'] and 'ROS_STATIC_PEERS' not in ros_env
    if ros_env['RMW_IMPLEMENTATION'] == 'rmw_fastrtps_cpp':
        assert ros_env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
        profile = Path(ros_env['FASTRTPS_DEFAULT_PROFILES_FILE']).read_text(encoding='utf-8')
        addresses = set(re.findall(r'<address>([^<]+)</address>', profile))
        assert addresses == {'127.0.0.1'}  # whitelist, discovery locator, initial peer
        assert '<useBuiltinTransports>false</useBuiltinTransports>' in profile  # no default multicast
    else:
        assert ros_env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    assert ros_harness.discovery_env(7, rmw='rmw_cyclonedds_cpp')['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'


def test_set_get_describe_parameters_and_sim_time_deadlines(launcher, probe):
    """One Probe.set_parameter for every node test; deadlines on /clock: a simulator at 4x real
    time reaches 6 s of simulated time; a sim-time deadline fails with its simulated span."""
    sim = launcher.run('quad_sim', 'quad_sim_node', params={'use_sim_time': True, 'real_time_factor': 4.0})
    sim.wait_for_output('ready', timeout=30)
    assert probe.set_parameter('quad_sim', 'actuator_delay', 0.25).successful
    assert probe.get_parameters('/quad_sim', ['actuator_delay']) == {'actuator_delay': (3, 0.25)}
    refused = probe.set_parameter('quad_sim', 'actuator_delay', 99.0)
    assert not refused.successful and refused.reason
    descriptor = probe.describe_parameters('quad_sim', ['actuator_delay'])['actuator_delay']
    assert descriptor.name == 'actuator_delay' and descriptor.type == 3
    start = probe.sim_time()
    wall = time.monotonic()
    reached = probe.wait_sim_time(start + 6.0)
    assert reached >= start + 6.0
    print(f'6 s of simulated time took {time.monotonic() - wall:.2f} s of wall time at real_time_factor 4')
    never = probe.subscribe(String, '/nobody_publishes_this')
    with pytest.raises(AssertionError, match=r'not within 0.5 s of simulated time'):
        never.wait(1, sim_timeout=0.5)
    with pytest.raises(AssertionError, match=r'never: not within 0.5 s of simulated time'):
        probe.wait_until_sim(lambda: False, 0.5, 'never')


def test_ready_line_matches_only_the_labelled_process_and_free_port_binds():
    pattern = re.compile(ros_harness.ready_line('nav_fsm_node-1'))
    assert pattern.search('[nav_fsm_node-1] [INFO] [1.5] [x80sv.nav_fsm]: ready: goals on goal_pose')
    assert not pattern.search('[unicycle_sim_node-1] [INFO] [1.5] [x80sv.unicycle_sim]: ready')
    assert not pattern.search('[nav_fsm_node-1] [INFO] [1.5] [x80sv.nav_fsm]: already moving')
    import socket

    port = ros_harness.free_port()
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as udp, socket.socket() as tcp:
        udp.bind(('127.0.0.1', port))
        tcp.bind(('127.0.0.1', port))


def test_launcher_launch_runs_a_shipped_file_and_sigint_stops_it(launcher, probe):
    """Launcher.launch = ./launch: the shipped x80sv_sim file brings up both nodes, each ready line
    prefixed with its process label; SIGINT stops all of them with exit 0."""
    graph = launcher.launch('adaptive_nav_bringup', 'x80sv_sim.launch.yaml', 'namespace:=harness_bot', 'world:=')
    for label in ('unicycle_sim_node-1', 'nav_fsm_node-1'):
        graph.wait_for_output(ros_harness.ready_line(label), timeout=60)
    probe.wait_until(lambda: '/harness_bot/odom' in probe.topic_names(), 30, '/harness_bot/odom')
    assert graph.shutdown() == 0
    assert graph.signals_sent == ['SIGINT']

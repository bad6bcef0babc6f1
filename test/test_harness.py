"""The launch-style harness itself: readiness gate, topic helpers, domain isolation, the
SIGINT → SIGTERM → SIGKILL escalation and the post-shutdown exit-code check."""
import os
import signal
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
    probe.wait_until(lambda: any(m.data == 'goodbye' for m in collector.snapshot()), 5,
                     'the goodbye message sent from on_shutdown()')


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
        '    SEEN.append(1)\n    assert len(SEEN) > 1, "first try fails"\n', encoding='utf-8')
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(Path(__file__).resolve().parent),
                                                       os.environ.get('PYTHONPATH', '')]))
    out = subprocess.run([sys.executable, '-m', 'pytest', '-p', 'ros_harness', '-q', '-p', 'no:cacheprovider',
                          str(tmp_path / 'test_flaky.py')], capture_output=True, text=True, env=env,
                         cwd=tmp_path, timeout=120)
    assert out.returncode == 0, out.stdout + out.stderr
    assert 'needed their retry' in out.stdout
    assert 'RERUN ' in out.stdout and 'test_once: AssertionError: first try fails' in out.stdout

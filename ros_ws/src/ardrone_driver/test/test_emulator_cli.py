"""The standalone emulator program: arguments, presets, ready line, clean exit on SIGINT/SIGTERM."""

import re
import signal
import socket
import subprocess
import sys
import time

import pytest

from ardrone_driver import navdata as nd
from ardrone_driver.emulator import parse_args


def test_presets_and_argument_validation():
    cfg = parse_args(['--preset', 'dissertation'])
    assert cfg.commands.delay + cfg.navdata.delay == pytest.approx(0.37)
    cfg = parse_args(['--preset', 'dissertation', '--navdata-delay', '0.3'])
    assert (cfg.commands.delay, cfg.navdata.delay) == (0.185, 0.3)
    cfg = parse_args(['--payload-step', '5:0.1', '--payload-step', '10:-0.05', '--command-loss', '0.1'])
    assert cfg.payload_steps == ((5.0, 0.1), (10.0, -0.05)) and cfg.commands.loss == 0.1
    assert (cfg.at_port, cfg.navdata_port, cfg.video_port, cfg.control_port) == (5556, 5554, 5555, 5559)
    with pytest.raises(SystemExit):
        parse_args(['--payload-step', 'soon'])
    with pytest.raises(SystemExit):
        parse_args(['--host', '0.0.0.0'])
    with pytest.raises(SystemExit):
        parse_args(['--navdata-loss', '1.5'])


ANY_PORTS = (0, 0, 0, 0)


def spawn(port_args, *args):
    """The emulator program with ``port_args`` (conftest's ``emulator_port_args``) and ``args``."""
    return subprocess.Popen(
        [sys.executable, '-m', 'ardrone_driver.emulator', *port_args, *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )


def test_ready_line_streams_navdata_and_exits_zero_on_sigterm(emulator_port_args):
    sig = signal.SIGTERM  # SIGINT: the launch-harness teardown of the node tests
    proc = spawn(emulator_port_args(ANY_PORTS), '--preset', 'dissertation')
    try:
        line = proc.stdout.readline()
        match = re.search(
            r'ready on 127\.0\.0\.1: at=(\d+) navdata=(\d+) video=(\d+) control=(\d+) '
            r'command_delay=0\.185 navdata_delay=0\.185',
            line,
        )
        assert match, line
        nav_port = int(match.group(2))
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.settimeout(3.0)
        sock.sendto(b'\x01\x00\x00\x00', ('127.0.0.1', nav_port))
        start = time.monotonic()
        data, addr = sock.recvfrom(4096)
        assert time.monotonic() - start >= 0.15  # the navdata delay applies to the first packet too
        assert addr == ('127.0.0.1', nav_port) and nd.decode(data).bootstrap
        sock.close()
        tcp = socket.create_connection(('127.0.0.1', int(match.group(3))), timeout=2.0)  # video accepts
        tcp.close()
    finally:
        proc.send_signal(sig)
        out, _ = proc.communicate(timeout=10)
    assert proc.returncode == 0, out
    assert 'stopped' in out


def test_bad_arguments_exit_with_a_clear_error():
    proc = subprocess.run(
        [sys.executable, '-m', 'ardrone_driver.emulator', '--host', '10.0.0.1'],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert proc.returncode == 2 and 'loopback addresses only' in proc.stderr  # usage error


@pytest.mark.parametrize(
    'args,message',
    [
        (['--payload-step', '1:-100'], 'negative payload'),
        (['--payload-step', 'nan:0.1'], 'bad payload step'),
        (['--watchdog-hover', '-1'], '--watchdog-hover'),
        (['--com-lost', 'nan'], '--com-lost'),
        (['--watchdog-hover', '5'], 'watchdog times'),
        (['--at-port', '70000'], '--at-port'),
        (['--navdata-port', 'x'], '--navdata-port'),
        (['--peer', '10.1.1.1'], 'loopback'),
        (['--noise-std', 'nan'], '--noise-std'),
        (['--command-delay', 'nan'], 'delay'),
    ],
)
def test_bad_values_give_one_line_and_exit_2(args, message):
    """Issue 16 §9/§10: these started and crashed mid-flight (payload), silently disabled the
    watchdog (nan) or ended in a traceback (port 70000)."""
    proc = subprocess.run(
        [sys.executable, '-m', 'ardrone_driver.emulator', *args], capture_output=True, text=True, timeout=30
    )
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('ardrone_emulator: error:') and message in lines[0], proc.stderr
    assert 'Traceback' not in proc.stderr and 'ready' not in proc.stdout


def test_impairment_options_are_the_shared_ones():
    """The same option names and meanings as x80sv_emulator (robot_common.impairment): unprefixed
    for navdata (``--navdata-delay``/``--navdata-loss`` kept as aliases), ``--command-`` for AT."""
    from robot_common.impairment import OPTION_NAMES, Impairment

    for option in OPTION_NAMES:
        value = '0.01' if 'delay' in option or 'jitter' in option else '0.5'
        parse_args([option, value])
    cfg = parse_args(
        [
            '--reorder',
            '0.2',
            '--command-reorder',
            '0.1',
            '--navdata-loss',
            '0.3',
            '--jitter',
            '0.02',
            '--command-duplicate',
            '0.05',
            '--corrupt',
            '0.01',
            '--seed',
            '4',
        ]
    )
    assert cfg.navdata == Impairment(loss=0.3, jitter=0.02, reorder=0.2, corrupt=0.01)
    assert cfg.commands == Impairment(reorder=0.1, duplicate=0.05)
    with pytest.raises(SystemExit):
        parse_args(['--command-corrupt', '2'])

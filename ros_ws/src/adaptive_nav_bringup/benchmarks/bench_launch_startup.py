"""Start-up time of each launch file under ``./launch``: seconds from the command to every node of
the file in the graph with its parameter services answering, and from SIGINT to exit.

Baseline, in the same process: the very command lines ``./launch`` evaluated for the file, started
directly (no wrapper, no interpretation); the ratio is the cost of going through ``./launch``.
Each run gets its own ROS domain with localhost discovery; emulators bind 127.0.0.1 only.

    ./tools/with_env python ros_ws/src/adaptive_nav_bringup/benchmarks/bench_launch_startup.py [--repeat N]
"""

from __future__ import annotations

import argparse
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import ros_harness  # tools/with_env puts test/ and the repository root on PYTHONPATH
from tools.yaml_launch.cli import locate
from tools.yaml_launch.interpreter import Interpreter

ROOT = Path(__file__).resolve().parents[4]


def free_port() -> int:
    """A port free for UDP and TCP on 127.0.0.1."""
    while True:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as udp:
            udp.bind(('127.0.0.1', 0))
            port = udp.getsockname()[1]
            with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as tcp:
                try:
                    tcp.bind(('127.0.0.1', port))
                except OSError:
                    continue
                return port


def cases() -> dict[str, list[str]]:
    ports = {name: free_port() for name in ('at_port', 'navdata_port', 'video_port', 'control_port')}
    return {
        'drone_sim.launch.yaml': [],
        'drone_emulated.launch.yaml': [f'{k}:={v}' for k, v in ports.items()],
        'x80sv_sim.launch.yaml': [],
        'x80sv_emulated.launch.yaml': [f'robot_port:={free_port()}'],
        'mission_demo.launch.yaml': [],
    }


def parameters_answer(probe, node: str, timeout: float) -> bool:
    from rcl_interfaces.srv import ListParameters

    client = probe.node.create_client(ListParameters, f'{node}/list_parameters')
    try:
        if not client.wait_for_service(timeout_sec=timeout):
            return False
        future = client.call_async(ListParameters.Request())
        deadline = time.monotonic() + timeout
        while not future.done() and time.monotonic() < deadline:
            time.sleep(0.01)
        return future.done()
    finally:
        probe.node.destroy_client(client)


def one_run(argvs: list[list[str]], nodes: set[str], emulators: int, env: dict, probe) -> tuple[float, float]:
    """(seconds to all ``nodes`` ready and ``emulators`` 'ready on' lines printed, seconds from
    SIGINT to every process exited)."""
    start = time.monotonic()
    out = tempfile.TemporaryFile()
    procs = [
        subprocess.Popen(argv, env=env, stdout=out, stderr=subprocess.STDOUT, start_new_session=True) for argv in argvs
    ]

    def printed_ready() -> int:
        out.seek(0)
        return out.read().count(b' ready on 127.0.0.1')

    try:

        def graph():
            return {f"{ns.rstrip('/')}/{name}" for name, ns in probe.node.get_node_names_and_namespaces()}

        probe.wait_until(
            lambda: nodes <= graph() and printed_ready() >= emulators,
            120,
            f'nodes {sorted(nodes)} and {emulators} emulator(s)',
        )
        for node in nodes:
            if not parameters_answer(probe, node, 60):
                raise RuntimeError(f'{node}: no parameter service')
        ready = time.monotonic() - start
        stop = time.monotonic()
        for proc in procs:
            proc.send_signal(signal.SIGINT)
        codes = [proc.wait(30) for proc in procs]
        if any(codes):
            raise RuntimeError(f'unclean exits {codes} of {argvs}')
        return ready, time.monotonic() - stop
    finally:
        for proc in procs:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        out.close()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--repeat', type=int, default=1, help='runs per file and mode (median reported)')
    options = parser.parse_args()
    lease = ros_harness.DomainLease()
    ros_harness.apply_discovery_env(os.environ, lease.domain_id)
    env = dict(os.environ, PYTHONUNBUFFERED='1')
    probe = ros_harness.Probe(lease.domain_id, name='bench_probe')
    print(f'{"launch file":28} {"./launch ready":>15} {"direct ready":>13} {"ratio":>6} {"stop":>6}')
    try:
        for file_name, args in cases().items():
            with tempfile.TemporaryDirectory() as tmp:
                specs = Interpreter(dict(a.split(':=', 1) for a in args), Path(tmp)).run(
                    locate('adaptive_nav_bringup', file_name)
                )
                nodes = {f"{s.namespace.rstrip('/')}/{s.node_name}" for s in specs if s.node_name}
                emulators = sum(1 for s in specs if s.label.split('-')[0].endswith('_emulator'))
                launched, direct, stops = [], [], []
                for _ in range(options.repeat):
                    ready, stop = one_run(
                        [[str(ROOT / 'launch'), 'adaptive_nav_bringup', file_name, *args]],
                        nodes,
                        emulators,
                        dict(env, ROS_LOG_DIR=tmp),
                        probe,
                    )
                    launched.append(ready)
                    stops.append(stop)
                    direct.append(
                        one_run([s.argv for s in specs], nodes, emulators, dict(env, **specs[0].env), probe)[0]
                    )
                med = lambda xs: sorted(xs)[len(xs) // 2]  # noqa: E731
                print(
                    f'{file_name:28} {med(launched):14.2f}s {med(direct):12.2f}s '
                    f'{med(launched) / med(direct):6.2f} {med(stops):5.2f}s',
                    flush=True,
                )
    finally:
        probe.close()
        lease.release()
    return 0


if __name__ == '__main__':
    sys.exit(main())

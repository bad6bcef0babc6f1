"""Running the evaluated processes as launch does: output prefixed ``[exe-N]``, and on Ctrl-C every
process gets SIGINT, then SIGTERM after its ``sigterm_timeout``, then SIGKILL after its
``sigkill_timeout`` (launch's defaults: 5 s each)."""

from __future__ import annotations

import ctypes
import datetime
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

from .interpreter import ProcessSpec

_PR_SET_PDEATHSIG = 1


def _die_with_parent() -> None:  # runs in the child between fork and exec
    try:
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)
    except (OSError, AttributeError):
        pass


class _Running:
    def __init__(self, spec: ProcessSpec, log_dir: Path, lock: threading.Lock, out):
        self.spec = spec
        self.popen = subprocess.Popen(
            spec.argv,
            env=spec.env,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            start_new_session=True,
            preexec_fn=_die_with_parent,
        )
        self.log = open(log_dir / f'{spec.label}.log', 'w', encoding='utf-8', errors='replace')
        self.lock, self.out = lock, out
        screen_out = spec.output in ('screen', 'both', 'full')
        self.threads = [
            threading.Thread(target=self._drain, args=(self.popen.stdout, screen_out), daemon=True),
            threading.Thread(target=self._drain, args=(self.popen.stderr, spec.output != 'own_log'), daemon=True),
        ]
        for thread in self.threads:
            thread.start()
        self.reported = False

    def _drain(self, stream, to_screen: bool) -> None:
        for raw in iter(stream.readline, b''):
            line = raw.decode('utf-8', errors='replace').rstrip('\n')
            with self.lock:
                self.log.write(line + '\n')
                if to_screen:
                    self.out.write(f'[{self.spec.label}] {line}\n')
                    self.out.flush()
        stream.close()

    def signal(self, sig: signal.Signals) -> None:
        if self.popen.poll() is None:
            with self.lock:
                label = self.spec.label
                self.out.write(f"[INFO] [{label}]: sending signal '{sig.name}' to process[{label}]\n")
                self.out.flush()
            try:
                self.popen.send_signal(sig)
            except ProcessLookupError:
                pass


def default_log_dir() -> Path:
    """Where the run's log files go: ``$ROS_LOG_DIR`` or ``~/.ros/log``, one folder per run."""
    base = Path(os.environ.get('ROS_LOG_DIR') or Path(os.environ.get('ROS_HOME', Path.home() / '.ros')) / 'log')
    stamp = datetime.datetime.now().strftime('%Y-%m-%d-%H-%M-%S-%f')
    return base / f'{stamp}-launch-{os.getpid()}'


def run(specs: list[ProcessSpec], log_dir: Path | None = None, out=None) -> int:
    """Start every process at once and supervise them until all have exited.

    Returns 0 when every process exited with code 0, else 1. SIGINT or SIGTERM to this process
    starts the shutdown (SIGINT → SIGTERM → SIGKILL to each process, on its own timeouts).
    """
    out = out or sys.stdout
    log_dir = log_dir or default_log_dir()
    log_dir.mkdir(parents=True, exist_ok=True)
    lock = threading.Lock()
    stop = threading.Event()

    def on_signal(signum, _frame):
        if not stop.is_set():
            with lock:
                out.write(f'[WARNING] [launch]: user interrupted with ctrl-c ({signal.Signals(signum).name})\n')
                out.flush()
        stop.set()

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    running: list[_Running] = []
    try:
        with lock:
            out.write(f'[INFO] [launch]: All log files can be found below {log_dir}\n')
            out.flush()
        for spec in specs:
            if stop.is_set():
                break
            try:
                proc = _Running(spec, log_dir, lock, out)
            except OSError as exc:
                with lock:
                    out.write(f'[ERROR] [{spec.label}]: cannot start {spec.argv[0]}: {exc}\n')
                stop.set()
                break
            running.append(proc)
            with lock:
                out.write(f'[INFO] [{spec.label}]: process started with pid [{proc.popen.pid}]\n')
                out.flush()
        failed = len(running) < len(specs)
        stop_time = None
        escalated: dict[int, str] = {}
        while True:
            for proc in running:
                code = proc.popen.poll()
                if code is not None and not proc.reported:
                    proc.reported = True
                    for thread in proc.threads:
                        thread.join(timeout=2.0)
                    with lock:
                        if code == 0:
                            out.write(
                                f'[INFO] [{proc.spec.label}]: process has finished cleanly [pid {proc.popen.pid}]\n'
                            )
                        else:
                            failed = True
                            out.write(
                                f'[ERROR] [{proc.spec.label}]: process has died [pid {proc.popen.pid}, '
                                f"exit code {code}, cmd '{' '.join(proc.spec.argv)}'].\n"
                            )
                        out.flush()
            if all(proc.reported for proc in running):
                break
            if stop.is_set():
                now = time.monotonic()
                if stop_time is None:
                    stop_time = now
                    for proc in running:
                        proc.signal(signal.SIGINT)
                for i, proc in enumerate(running):
                    if proc.popen.poll() is not None:
                        continue
                    term_at = stop_time + proc.spec.sigterm_timeout
                    if now >= term_at and i not in escalated:
                        escalated[i] = 'term'
                        proc.signal(signal.SIGTERM)
                    elif now >= term_at + proc.spec.sigkill_timeout and escalated.get(i) == 'term':
                        escalated[i] = 'kill'
                        proc.signal(signal.SIGKILL)
            stop.wait(0.05) if not stop.is_set() else time.sleep(0.05)
        return 1 if failed else 0
    finally:
        for proc in running:  # only reached with live processes if this loop itself failed
            if proc.popen.poll() is None:
                proc.popen.kill()
                proc.popen.wait()
            proc.log.close()
        for sig, handler in previous.items():
            signal.signal(sig, handler)

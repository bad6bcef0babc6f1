"""Keyboard controls on a terminal, as ``ros2 bag``'s: single key presses, no Enter (ROS-free).

Only a foreground process whose stdin is a terminal listens: with stdin a pipe, a file,
/dev/null, or a background job of a shell, nothing is read and nothing blocks (reading the
terminal from the background would stop the process with SIGTTIN). While listening the terminal
is in cbreak mode without echo; it is restored on :meth:`KeyboardControls.stop`.
"""

from __future__ import annotations

import os
import select
import sys
import threading
from typing import Any, Callable

SPACE = 'SPACE'
CURSOR_UP = 'CURSOR_UP'
CURSOR_DOWN = 'CURSOR_DOWN'
CURSOR_RIGHT = 'CURSOR_RIGHT'
CURSOR_LEFT = 'CURSOR_LEFT'

_ESCAPES = {
    b'\x1b[A': CURSOR_UP,
    b'\x1b[B': CURSOR_DOWN,
    b'\x1b[C': CURSOR_RIGHT,
    b'\x1b[D': CURSOR_LEFT,
    b'\x1bOA': CURSOR_UP,
    b'\x1bOB': CURSOR_DOWN,
    b'\x1bOC': CURSOR_RIGHT,
    b'\x1bOD': CURSOR_LEFT,
}


def parse_keys(buffer: bytes) -> tuple[list[str], bytes]:
    """(key names, unparsed tail) of the bytes a terminal sent.

    A space is ``SPACE``, the arrow keys (both the CSI and the SS3 forms) ``CURSOR_*``; other
    printable bytes are themselves, anything else is skipped. An escape sequence cut at the end of
    ``buffer`` is returned as the tail, to be completed by the next read.
    """
    keys: list[str] = []
    i = 0
    while i < len(buffer):
        byte = buffer[i : i + 1]
        if byte == b'\x1b':
            sequence = buffer[i : i + 3]
            if len(sequence) < 3 and any(s.startswith(sequence) for s in _ESCAPES):
                return keys, buffer[i:]  # cut by the read: completed by the next one
            if sequence in _ESCAPES:
                keys.append(_ESCAPES[sequence])
                i += 3
                continue
            i += 1
            continue
        if byte == b' ':
            keys.append(SPACE)
        elif 0x21 <= byte[0] < 0x7F:
            keys.append(byte.decode('ascii'))
        i += 1
    return keys, b''


def listening_possible(fd: int) -> bool:
    """Whether ``fd`` is a terminal and this process is in its foreground process group."""
    try:
        return os.isatty(fd) and os.tcgetpgrp(fd) == os.getpgrp()
    except OSError:
        return False


class KeyboardControls:
    """Calls ``bindings[key]()`` for each key pressed on the terminal, from a daemon thread."""

    def __init__(self, bindings: dict[str, Callable[[], None]], fd: int | None = None):
        self.bindings = dict(bindings)
        self.fd = sys.stdin.fileno() if fd is None else fd
        self.active = False
        self._saved: Any = None  # termios attributes to restore
        self._stop_read: Any = None  # pipe that wakes the listener thread
        self._stop_write: Any = None
        self._thread: threading.Thread | None = None

    def start(self) -> bool:
        """Start listening if possible (see the module docstring); returns whether it does."""
        if not listening_possible(self.fd):
            return False
        import termios
        import tty

        try:
            self._saved = termios.tcgetattr(self.fd)
            tty.setcbreak(self.fd, termios.TCSANOW)
            mode = termios.tcgetattr(self.fd)
            mode[3] &= ~termios.ECHO
            termios.tcsetattr(self.fd, termios.TCSANOW, mode)
        except (termios.error, OSError):
            return False
        self._stop_read, self._stop_write = os.pipe()
        self._thread = threading.Thread(target=self._listen, daemon=True)
        self.active = True
        self._thread.start()
        return True

    def _listen(self):
        pending = b''
        while True:
            ready, _, _ = select.select([self.fd, self._stop_read], [], [])
            if self._stop_read in ready:
                return
            try:
                data = os.read(self.fd, 64)
            except OSError:
                return
            if not data:
                return
            keys, pending = parse_keys(pending + data)
            for key in keys:
                action = self.bindings.get(key)
                if action is not None:
                    action()

    def stop(self):
        """Stop listening and restore the terminal."""
        if not self.active:
            return
        self.active = False
        os.write(self._stop_write, b'x')
        if self._thread is not None:
            self._thread.join(2.0)
        import termios

        try:
            termios.tcsetattr(self.fd, termios.TCSANOW, self._saved)
        except (termios.error, OSError):
            pass
        os.close(self._stop_read)
        os.close(self._stop_write)

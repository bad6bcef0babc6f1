"""Bag time during playback: rate, pause, play-next and rate changes (ROS-free).

While running, bag time advances as ``anchor_bag + (now - anchor_wall) * rate`` on the monotonic
clock; pausing freezes it, resuming or changing the rate re-anchors it so that bag time is
continuous. This is the time ``play`` publishes messages against and publishes on ``/clock``.
"""

from __future__ import annotations

import math
import threading
import time
from typing import Callable

DUE = 'due'
NEXT = 'next'
STOPPED = 'stopped'
TIMEOUT = 'timeout'


def play_until_ns(start_ns: int, playback_duration: float, until_ns: int = -1) -> int | None:
    """Last bag time ``play`` plays: None for no limit.

    As in ros2 bag: ``--playback-duration`` counts from the start (bag start plus start offset),
    negative means no limit and 0 plays nothing (the result is then before the start);
    ``--playback-until-sec/-nsec`` (``until_ns``, negative: none) is an absolute bag time; with
    both, the later of the two applies.
    """
    if playback_duration < 0.0 and until_ns < 0:
        return None
    if playback_duration < 0.0:
        from_duration = -1
    elif playback_duration == 0.0:
        from_duration = start_ns - 1
    else:
        from_duration = start_ns + int(playback_duration * 1e9)
    return max(from_duration, until_ns)


class PlaybackClock:
    """Bag time of a playback; thread-safe, waits wake up on every state change."""

    def __init__(
        self, start_ns: int, rate: float = 1.0, paused: bool = False, now: Callable[[], float] = time.monotonic
    ):
        if not (math.isfinite(rate) and rate > 0.0):
            raise ValueError(f'rate must be a finite number > 0, got {rate}')
        self._now = now
        self._cond = threading.Condition()
        self._anchor_bag = int(start_ns)
        self._anchor_wall = now()
        self._rate = float(rate)
        self._paused = bool(paused)
        self._next_requests = 0
        self._stopped = False

    def _bag_now_locked(self) -> int:
        if self._paused:
            return self._anchor_bag
        return self._anchor_bag + int((self._now() - self._anchor_wall) * self._rate * 1e9)

    def bag_now(self) -> int:
        """The current bag time in ns."""
        with self._cond:
            return self._bag_now_locked()

    @property
    def rate(self) -> float:
        return self._rate

    @property
    def paused(self) -> bool:
        return self._paused

    def _reanchor(self):
        self._anchor_bag = self._bag_now_locked()
        self._anchor_wall = self._now()

    def pause(self):
        with self._cond:
            self._reanchor()
            self._paused = True
            self._cond.notify_all()

    def resume(self):
        with self._cond:
            self._anchor_wall = self._now()
            self._paused = False
            self._next_requests = 0
            self._cond.notify_all()

    def toggle_paused(self) -> bool:
        """Pause if running, resume if paused; returns whether it is now paused."""
        if self._paused:
            self.resume()
        else:
            self.pause()
        return self._paused

    def set_rate(self, rate: float) -> bool:
        """Change the rate (bag time stays continuous); False (unchanged) unless finite and > 0."""
        if not (math.isfinite(rate) and rate > 0.0):
            return False
        with self._cond:
            self._reanchor()
            self._rate = float(rate)
            self._cond.notify_all()
        return True

    def play_next(self) -> bool:
        """Ask for the next message now; only while paused (returns False otherwise)."""
        with self._cond:
            if not self._paused:
                return False
            self._next_requests += 1
            self._cond.notify_all()
            return True

    def jump_to(self, bag_ns: int):
        """Set the bag time (after a play-next, to the time of the message played)."""
        with self._cond:
            self._anchor_bag = int(bag_ns)
            self._anchor_wall = self._now()
            self._cond.notify_all()

    def stop(self):
        with self._cond:
            self._stopped = True
            self._cond.notify_all()

    def sleep(self, seconds: float) -> bool:
        """Sleep ``seconds`` of wall time; False if :meth:`stop` ended it early."""
        deadline = self._now() + seconds
        with self._cond:
            while not self._stopped:
                left = deadline - self._now()
                if left <= 0:
                    return True
                self._cond.wait(left)
            return False

    def wait_until(self, target_ns: int, max_wait: float) -> str:
        """Wait until bag time reaches ``target_ns`` (``DUE``), a play-next request (``NEXT``),
        :meth:`stop` (``STOPPED``) or ``max_wait`` seconds of wall time (``TIMEOUT``)."""
        deadline = self._now() + max_wait
        with self._cond:
            while True:
                if self._stopped:
                    return STOPPED
                if self._paused and self._next_requests:
                    self._next_requests -= 1
                    return NEXT
                bag = self._bag_now_locked()
                if not self._paused and bag >= target_ns:
                    return DUE
                left = deadline - self._now()
                if left <= 0:
                    return TIMEOUT
                if not self._paused:
                    left = min(left, (target_ns - bag) * 1e-9 / self._rate)
                self._cond.wait(max(left, 0.0005))

"""One colour per navigation mode (NavMode labels), the same in every plot of the workspace: the
scenario plots of nav_fsm and the run report of bag_report draw a path coloured by mode with it."""

from __future__ import annotations

from typing import Sequence

import numpy as np

MODE_COLOURS = {
    'go_to_goal': 'tab:green',
    'avoid_obstacle': 'tab:red',
    'follow_wall_cw': 'tab:blue',
    'follow_wall_ccw': 'tab:purple',
    'align_heading': 'tab:orange',
    'at_goal': 'black',
    'idle': 'grey',
    'stopped': 'grey',
    'unreachable': 'tab:brown',
}
#: A path drawn without a recorded mode, or a mode this palette does not know.
OTHER_COLOUR = 'tab:olive'


def mode_colour(mode: str) -> str:
    """The matplotlib colour of a mode label (OTHER_COLOUR for an unknown one)."""
    return MODE_COLOURS.get(mode, OTHER_COLOUR)


def plot_by_mode(ax, xy: np.ndarray, modes: Sequence[str], lw: float = 2.0) -> None:
    """Draw the path ``xy`` (N x 2) on ``ax`` in segments, each in the colour of the mode in force
    at its first point (``modes[k]`` is the mode at ``xy[k]``); one legend entry per mode.
    Consecutive segments share their end point, so the path has no gaps."""
    seen: set[str] = set()
    start = 0
    for k in range(1, len(modes) + 1):
        if k == len(modes) or modes[k] != modes[start]:
            segment = xy[start : min(k + 1, len(xy))]
            mode = modes[start]
            ax.plot(
                segment[:, 0], segment[:, 1], '-', lw=lw, color=mode_colour(mode), label=None if mode in seen else mode
            )
            seen.add(mode)
            start = k

"""Plot of a scenario run: the world, the path coloured by mode, the sensor hits (as Figures 4.6, 6.5)."""

from __future__ import annotations

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Circle, Polygon, Rectangle  # noqa: E402

#: One colour per navigation mode, used by every path plot (this one and tools/demo.py's).
MODE_COLOURS = {
    'go_to_goal': 'tab:green', 'avoid_obstacle': 'tab:red', 'follow_wall_cw': 'tab:blue',
    'follow_wall_ccw': 'tab:purple', 'align_heading': 'tab:orange', 'at_goal': 'black',
    'idle': 'grey', 'stopped': 'grey',
}


def plot_run(scenario, result, path, footprint_radius: float = 0.19):
    fig, ax = plt.subplots(figsize=(7, 7))
    world = scenario.world
    if world.bounds is not None:
        xmin, ymin, xmax, ymax = world.bounds
        ax.add_patch(Rectangle((xmin, ymin), xmax - xmin, ymax - ymin, fill=False, lw=2, color='k'))
    for poly in world.obstacles:
        ax.add_patch(Polygon(poly, closed=True, color='0.6'))
    if len(result.hits):
        ax.plot(result.hits[:, 0], result.hits[:, 1], '.', ms=1.5, color='tab:cyan', label='sensor hits')
    poses, modes = result.poses, result.modes
    seen = set()
    start = 0
    for k in range(1, len(modes) + 1):
        if k == len(modes) or modes[k] != modes[start]:
            segment = poses[start:min(k + 1, len(poses))]
            mode = modes[start]
            ax.plot(segment[:, 0], segment[:, 1], '-', lw=2, color=MODE_COLOURS.get(mode, 'k'),
                    label=None if mode in seen else mode)
            seen.add(mode)
            start = k
    for pose, style, label in ((scenario.start, 'tab:green', 'start'), (scenario.goal, 'tab:red', 'goal')):
        ax.add_patch(Circle(pose[:2], footprint_radius, fill=False, ls='--', color=style, label=f'{label} pose'))
        ax.arrow(pose[0], pose[1], 0.25 * np.cos(pose[2]), 0.25 * np.sin(pose[2]), width=0.01, color=style)
    final = result.final_pose
    ax.add_patch(Circle(final[:2], footprint_radius, fill=False, color='k', label='final pose'))
    ax.set_aspect('equal')
    ax.autoscale_view()
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    verdict = 'reached' if result.reached else 'NOT reached'
    ax.set_title(f'{scenario.name}: {verdict}, {result.mode_switches} switches,\n'
                 f'min clearance {result.min_clearance:.3f} m')
    ax.legend(loc='upper left', bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, fontsize=8)
    ax.grid(True, alpha=0.3)
    fig.savefig(path, dpi=110, bbox_inches='tight')
    plt.close(fig)

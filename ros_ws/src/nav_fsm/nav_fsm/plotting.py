"""Plot of a scenario run: the world, the path coloured by mode, the sensor hits (as Figures 4.6, 6.5)."""

from __future__ import annotations

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Circle, Polygon, Rectangle  # noqa: E402

from nav_fsm.palette import MODE_COLOURS, plot_by_mode  # noqa: E402,F401  (MODE_COLOURS: re-exported)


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
    plot_by_mode(ax, poses, modes)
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
    ax.set_title(
        f'{scenario.name}: {verdict}, {result.mode_switches} switches,\nmin clearance {result.min_clearance:.3f} m'
    )
    ax.legend(loc='upper left', bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, fontsize=8)
    ax.grid(True, alpha=0.3)
    fig.savefig(path, dpi=110, bbox_inches='tight')
    plt.close(fig)

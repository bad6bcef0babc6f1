"""tools/demo.py's command line and plot helpers, without a ROS graph: an unknown scene is a usage
error naming the valid ones; a running scene prints a progress line at least every 10 s; path
plots use one colour per navigation mode and mark start, end and goal in the legend."""

import io
import sys
import threading
import time

import pytest

import demo


def test_unknown_scene_is_a_usage_error_naming_the_valid_scenes(tmp_path, capsys):
    out = tmp_path / 'bags'
    assert demo.main(['--out', str(out), '--only', 'flight', 'flihgt']) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'unknown scene(s) flihgt' in err[0]
    assert all(scene.name in err[0] for scene in demo.SCENES)
    assert not out.exists()  # nothing started, nothing written


def test_heartbeat_prints_while_a_scene_runs(monkeypatch):
    assert demo.Heartbeat('scene').period <= 10.0
    stream = io.StringIO()
    monkeypatch.setattr(sys, 'stdout', stream)
    beat = threading.Event()
    with demo.Heartbeat('altitude_mission', period=0.02):
        deadline = time.monotonic() + 10.0
        while '... altitude_mission:' not in stream.getvalue() and time.monotonic() < deadline:
            beat.wait(0.01)
    lines = stream.getvalue().splitlines()
    assert lines and all(line.startswith('  ... altitude_mission: ') and line.endswith(' s') for line in lines)
    after = stream.getvalue()
    beat.wait(0.1)
    assert stream.getvalue() == after  # stopped with the scene


def test_path_plot_marks_start_end_goal_and_colours_modes_as_nav_fsm(tmp_path, monkeypatch):
    pytest.importorskip('matplotlib')
    from types import SimpleNamespace as NS
    from nav_fsm.plotting import MODE_COLOURS
    import matplotlib.figure

    def pose(x, y):
        return NS(pose=NS(pose=NS(position=NS(x=x, y=y))))

    odom = [(0.1 * k, pose(0.1 * k, 0.0)) for k in range(10)]
    modes = [(0.0, NS(label='go_to_goal')), (0.45, NS(label='follow_wall_cw'))]
    monkeypatch.setattr(demo, 'read_bag', lambda bag, topics: {'/odom': odom, '/mode': modes})
    saved = {}
    original = matplotlib.figure.Figure.savefig

    def keep(fig, path, **kw):
        saved['fig'] = fig
        return original(fig, path, **kw)

    monkeypatch.setattr(matplotlib.figure.Figure, 'savefig', keep)
    demo.plot_path(
        tmp_path / 'bag', '/odom', tmp_path / 'p.png', 'a title', mode_topic='/mode', goal=(1.2, 0.3, 0.0), zoom=True
    )
    ax = saved['fig'].axes[0]
    legend = {t.get_text(): h for t, h in zip(ax.get_legend().get_texts(), ax.get_legend().legend_handles)}
    assert {'go_to_goal', 'follow_wall_cw', 'start', 'end', 'goal'} <= set(legend)
    import matplotlib.colors as mc

    for mode in ('go_to_goal', 'follow_wall_cw'):
        assert mc.to_hex(legend[mode].get_color()) == mc.to_hex(MODE_COLOURS[mode])
    x0, x1 = ax.get_xlim()
    assert x0 < 0.0 and 1.2 < x1 < 1.6  # zoomed to the path and the goal

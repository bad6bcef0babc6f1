"""The report's readers on the typed messages (ControllerState, FlightState, NavMode, nav_msgs/Path,
the world's MarkerArray, the navigator's /diagnostics) and on the old forms (Float64MultiArray,
String, nav_fsm/status) of older bags: the same series and numbers from both, without a graph.
Messages are the ROS Python classes, which have the fields rosbags gives the report."""

from __future__ import annotations

import math

import numpy as np
import pytest
from adaptive_nav_interfaces.msg import ControllerState, FlightState, NavMode
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PoseStamped
from nav_msgs.msg import Odometry, Path
from std_msgs.msg import Float64MultiArray, String
from visualization_msgs.msg import Marker, MarkerArray

from bag_report import render, run_data

SETPOINTS = [(0.0, 1.0), (5.0, 1.5)]


def altitude(t: float) -> float:
    """A first-order climb to each set-point (time constant 0.5 s)."""
    if t < 5.0:
        return 1.0
    return 1.5 - 0.5 * math.exp(-(t - 5.0) / 0.5)


def controller_rows(typed: bool) -> list:
    rows = []
    for k in range(200):
        t = k * 0.05
        r = 1.0 if t < 5.0 else 1.5
        y = altitude(t)
        u = max(-0.3, min(0.3, 2.0 * (r - y)))
        fields = dict(
            setpoint=r,
            altitude=y,
            error=r - y,
            reference_model_output=y,
            theta1=0.1 * t,
            theta2=-0.1,
            control=u,
            control_unsaturated=2.0 * (r - y),
            velocity=0.0,
            saturated=u != 2.0 * (r - y),
            stale=False,
        )
        if typed:
            msg = ControllerState(controller_name='pv_mrac', output_units='fraction', **fields)
            msg.header.stamp.sec, msg.header.stamp.nanosec = int(t), int(round((t % 1) * 1e9))
        else:
            msg = Float64MultiArray(
                data=[t, r, y, r - y, y, 0.1 * t, -0.1, u, 2.0 * (r - y), 0.0, float(fields['saturated']), 0.0]
            )
        rows.append((t, msg))
    return rows


def ground_run(run: run_data.Run, typed: bool) -> None:
    ns = '/x80sv'
    odom = []
    for k in range(50):
        m = Odometry()
        m.pose.pose.position.x = 0.04 * k
        odom.append((0.1 * k, m))
    run.series[f'{ns}/odom'] = odom
    goal = PoseStamped()
    goal.pose.position.x = 2.0
    run.series[f'{ns}/goal_pose'] = [(0.5, goal)]
    labels = [(0.0, 'idle'), (0.6, 'go_to_goal'), (2.0, 'avoid_obstacle'), (3.5, 'go_to_goal'), (4.6, 'at_goal')]
    codes = {'idle': 0, 'go_to_goal': 1, 'avoid_obstacle': 2, 'at_goal': 6}
    run.series[f'{ns}/nav_fsm/mode'] = [
        (t, NavMode(mode=codes[name], label=name) if typed else String(data=name)) for t, name in labels
    ]
    statuses = []
    for k in range(5):
        status = DiagnosticStatus(
            name='/x80sv/nav_fsm: navigation' if typed else 'nav_fsm',
            message='ok',
            values=[KeyValue(key='clearance', value=str(0.8 - 0.1 * k))],
        )
        statuses.append((float(k), DiagnosticArray(status=[status])))
    run.series['/diagnostics' if typed else f'{ns}/nav_fsm/status'] = statuses
    if typed:
        path = Path()
        for x in (0.0, 1.0, 2.0):
            pose = PoseStamped()
            pose.pose.position.x = x
            path.poses.append(pose)
        run.series[f'{ns}/nav_fsm/path'] = [(4.0, path)]
        box = Marker(type=Marker.CUBE, action=Marker.ADD, ns='obstacles', id=1)
        box.pose.position.x, box.pose.position.y = 1.0, 0.5
        box.pose.orientation.z, box.pose.orientation.w = math.sin(math.pi / 4), math.cos(math.pi / 4)  # 90°
        box.scale.x, box.scale.y, box.scale.z = 0.4, 0.2, 0.3
        bounds = Marker(
            type=Marker.LINE_STRIP,
            action=Marker.ADD,
            ns='bounds',
            id=0,
            points=[Point(x=-1.0, y=-1.0), Point(x=3.0, y=-1.0), Point(x=3.0, y=2.0)],
        )
        stale = Marker(type=Marker.CYLINDER, action=Marker.ADD, ns='old', id=9)
        gone = Marker(action=Marker.DELETE, ns='old', id=9)
        run.series[f'{ns}/world_markers'] = [(0.0, MarkerArray(markers=[stale, gone, box, bounds]))]


def make_run(typed: bool) -> run_data.Run:
    run = run_data.Run(path='/tmp/synthetic', duration=10.0)
    for topic, msgtype in (
        ('/ardrone/sonar_height', 'sensor_msgs/msg/Range'),
        ('/x80sv/odom', 'nav_msgs/msg/Odometry'),
    ):
        run.topics[topic] = run_data.TopicStats(topic, msgtype, 0)
    run.drones, run.ground_robots = ['/ardrone'], ['/x80sv']
    run.series['/ardrone/altitude_controller/state'] = controller_rows(typed)
    flight = [(0.0, 'landed'), (1.0, 'taking_off'), (2.0, 'hovering')]
    run.series['/ardrone/state'] = [(t, FlightState(state=2, label=s) if typed else String(data=s)) for t, s in flight]
    ground_run(run, typed)
    return run


@pytest.mark.parametrize('typed', [True, False], ids=['typed', 'old-forms'])
def test_readers_give_the_same_series_from_typed_and_old_messages(typed):
    run = make_run(typed)
    t, state = run_data.state_array(run, '/ardrone')
    assert state.shape[0] == 200 and state.shape[1] >= len(run_data.STATE)
    assert state[100, run_data.STATE['setpoint']] == 1.5 and state[10, run_data.STATE['theta1']] == pytest.approx(0.05)
    assert state[150, run_data.STATE['time']] == pytest.approx(7.5)
    waypoints = run_data.waypoint_metrics(t, state)
    assert [w.setpoint for w in waypoints] == [1.0, 1.5]
    step = waypoints[1].metrics
    assert step['rise_time'] == pytest.approx(0.5 * math.log(9.0), abs=0.06)  # 10-90 % of a first-order step
    assert run_data.flight_states(run, '/ardrone')[-1] == (2.0, 'hovering')
    assert [m for _, m in run_data.modes(run, '/x80sv')][-1] == 'at_goal'
    duration, note = run_data.time_to_goal(run, '/x80sv')
    assert duration == pytest.approx(4.1), note
    clear_t, clear_v = run_data.status_values(run, '/x80sv', 'clearance')
    assert list(clear_v) == pytest.approx([0.8, 0.7, 0.6, 0.5, 0.4])


def test_world_markers_and_path_become_map_shapes():
    run = make_run(typed=True)
    shapes = run_data.world_shapes(run, '/x80sv')
    assert [s.kind for s in shapes] == ['polygon', 'line']  # the deleted cylinder is gone
    box = shapes[0].points
    # a 0.4 x 0.2 box turned by 90° about (1.0, 0.5): 0.2 wide in x, 0.4 in y
    assert np.ptp(box[:, 0]) == pytest.approx(0.2) and np.ptp(box[:, 1]) == pytest.approx(0.4)
    assert box.mean(axis=0) == pytest.approx([1.0, 0.5])
    assert shapes[1].points.tolist() == [[-1.0, -1.0], [3.0, -1.0], [3.0, 2.0]]
    assert run_data.planned_path(run, '/x80sv')[:, 0].tolist() == [0.0, 1.0, 2.0]


@pytest.mark.parametrize('typed', [True, False], ids=['typed', 'old-forms'])
def test_report_renders_both_forms_with_every_figure(typed):
    html, figures = render.render(make_run(typed))
    assert figures == 5  # altitude, control and θ, flight state and battery; map, clearance and cmd (no ranges)
    assert 'time to goal' in html and '4.10 s' in html
    assert ('obstacles from /x80sv/world_markers' in html) == typed
    assert ('control RMS [fraction]' in html) == typed and ('control RMS [m/s]' in html) != typed
    assert 'go_to_goal → avoid_obstacle → go_to_goal → at_goal' in html


def test_mode_colours_are_shared_with_nav_fsm():
    from nav_fsm import palette, plotting

    assert plotting.MODE_COLOURS is palette.MODE_COLOURS
    assert {'unreachable', 'go_to_goal', 'at_goal'} <= set(palette.MODE_COLOURS)
    assert palette.mode_colour('a mode from the future') == palette.OTHER_COLOUR

import math

import pytest

from altitude_control import closed_loop, design
from altitude_control.missions import (
    DISSERTATION_MISSION,
    DONE,
    DWELLING,
    FAILED,
    LANDING,
    MissionRunner,
    Waypoint,
    flatten_mission,
    parse_mission,
)
from altitude_control.node_defaults import DEFAULTS, controller_from_parameters


def test_parse_and_flatten_round_trip():
    wps = parse_mission([1.0, 5.0, 2.0, 5.0])
    assert wps == (Waypoint(1.0, 5.0), Waypoint(2.0, 5.0))
    assert flatten_mission(wps) == [1.0, 5.0, 2.0, 5.0]
    assert parse_mission(DISSERTATION_MISSION)[3] == Waypoint(1.5, 12.5)
    for bad in ([1.0], [0.0, 1.0], [1.0, -1.0], [math.nan, 1.0], [20.0, 1.0]):
        with pytest.raises(ValueError):
            parse_mission(bad)


def test_runner_sequence_dwell_counts_from_arrival_and_lands():
    run = MissionRunner([(1.0, 2.0), (2.0, 1.0)], tolerance=0.1)
    run.start(0.0)
    assert run.update(0.0, 0.0) == 1.0
    assert run.update(3.0, 0.5) == 1.0  # not there yet: no dwell counted
    assert run.update(4.0, 0.95) == 1.0 and run.state == DWELLING
    assert run.update(5.9, 1.0) == 1.0
    assert run.update(6.0, 1.0) == 2.0  # dwell of 2 s done
    run.update(7.0, 2.05)
    assert run.update(8.0, 2.0) is None and run.state == LANDING
    run.finish_landing()
    # the mission log reads 'done 2/2', never 'done 3/2'
    assert run.state == DONE and run.progress()['waypoint'] == 2 == run.progress()['waypoints']


def test_runner_times_out_on_an_unreachable_waypoint():
    run = MissionRunner([(1.0, 1.0)], approach_timeout=5.0)
    run.start(0.0)
    run.update(6.0, 0.2)
    assert run.state == FAILED and 'not reached' in run.message
    assert run.setpoint == 1.0  # holds the last setpoint, does not drop the drone


def test_pv_and_pv_mrac_defaults_fly_the_dissertation_mission_in_simulation():
    """§5.6.1 / Figures 7.38–7.40 on the black-box model with the 0.37 s delay."""
    for kind in ('pv', 'pv_mrac'):
        ctl = controller_from_parameters(dict(DEFAULTS, controller=kind))
        run = MissionRunner(DISSERTATION_MISSION, tolerance=0.05)
        run.start(0.0)
        state = {'y': 0.0}

        def setpoint(t, run=run, state=state):
            sp = run.update(t, state['y'])
            return sp if sp is not None else 1.5

        # the runner needs the altitude: wrap the controller to observe it
        update = ctl.update

        def observing_update(y, r, v=None, state=state, update=update):
            state['y'] = y
            return update(y, r, v)

        ctl.update = observing_update
        res = closed_loop.simulate(
            ctl,
            design.plant_model('black_box'),
            duration=60.0,
            setpoint=setpoint,
            delay=0.37,
            initial_altitude=0.0,
            velocity_feedback=False,
        )
        assert run.state == LANDING, (kind, run.message)
        assert res.y.max() < 2.0 * 1.05

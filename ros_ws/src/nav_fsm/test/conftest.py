"""Fixtures of nav_fsm's graph tests: the navigator on quad_sim's simulated X80SV."""

from __future__ import annotations

from typing import Callable

import pytest
import yaml

from robot_common.robot_config import default_config_path
from diagnostic_msgs.msg import DiagnosticArray

from ros_harness import Launcher, Probe, Process, wait_ready


@pytest.fixture
def nav_graph(launcher: Launcher, probe: Probe, tmp_path) -> Callable[..., tuple[Process, Process]]:
    """A function that starts ``unicycle_sim_node`` in ``world`` (a world dict, written to a YAML
    file) and ``nav_fsm_node`` on it, both with the shipped robot config and on the simulator's
    ``/clock``; returns (sim, nav) once both printed ``ready`` and the navigator's status says it
    has the simulator's time (before that it rejects action goals, see ``clock_started``).

    Simulator defaults: ``real_time_factor`` 2.5, 20 Hz noise-free sensors; ``sim_params`` and
    ``nav_params`` add or override parameters of the two nodes."""

    def start(
        world: dict, real_time_factor: float = 2.5, nav_params: dict | None = None, **sim_params
    ) -> tuple[Process, Process]:
        world_file = tmp_path / 'world.yaml'
        world_file.write_text(yaml.safe_dump(world))
        robot = ['--params-file', str(default_config_path())]
        sim_defaults = {'real_time_factor': real_time_factor, 'sensor_rate': 20.0, 'sensor_noise': False}
        sim = launcher.run(
            'quad_sim',
            'unicycle_sim_node',
            ros_args=robot,
            params={'world': str(world_file), **sim_defaults, **sim_params, 'use_sim_time': True},
        )
        nav = launcher.run(
            'nav_fsm', 'nav_fsm_node', ros_args=robot, params={'use_sim_time': True, **(nav_params or {})}
        )
        wait_ready(sim, nav)
        diagnostics = probe.subscribe(DiagnosticArray, '/diagnostics')
        diagnostics.wait(1, timeout=30, predicate=_navigator_has_the_clock)
        return sim, nav

    return start


def _navigator_has_the_clock(array: DiagnosticArray) -> bool:
    return any(
        status.name.endswith(': navigation')
        and {kv.key: kv.value for kv in status.values}.get('clock_started') == 'true'
        for status in array.status
    )

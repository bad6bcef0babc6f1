"""#11 §2–3: x80sv_driver_node and unicycle_sim_node declared from one table; shipped YAML matches.

ROS-free checks of the two NodeSpecs (no node is started): every parameter both nodes have is the
same declaration (name, default, range, description, read-only), every endpoint of the driver is
the simulator's with the same type and QoS profile, and each shipped params file names only
declared parameters with their default values (and every declared one, the robot constants aside,
which live in robot_common's x80sv.yaml)."""

import subprocess
from pathlib import Path

import pytest
import yaml

from quad_sim.nodes.unicycle_sim_node import SPEC as SIM
from robot_common import x80sv_interface as x80sv
from robot_common.robot_config import default_config_path, load_robot_parameters
from x80sv_driver.nodes.x80sv_driver_node import SPEC as DRIVER

SRC = Path(__file__).resolve().parents[2]


def test_shared_parameters_are_one_declaration_in_both_nodes():
    shared = set(DRIVER.names) & set(SIM.names)
    expected = {p.name for p in x80sv.SHARED_PARAMETERS + x80sv.robot_parameter_specs()}
    assert shared == expected
    assert {'cmd_vel_timeout', 'stamped', 'publish_tf', 'frame_prefix', 'diagnostics_period'} <= shared
    for name in shared:
        assert DRIVER[name] == SIM[name], name
    # safety first: the watchdog cannot be switched off in either
    assert DRIVER['cmd_vel_timeout'].low > 0


def test_every_driver_endpoint_is_the_simulators():
    sim = {t.name: t for t in SIM.topics}
    for topic in DRIVER.topics:
        assert sim.get(topic.name) == topic, topic.name
    assert set(sim) - {t.name for t in DRIVER.topics} == {'collision', 'world_markers', '/clock'}


@pytest.mark.parametrize(
    'path, spec, section',
    [
        (SRC / 'x80sv_driver' / 'config' / 'x80sv_driver.yaml', DRIVER, 'x80sv_driver'),
        (SRC / 'quad_sim' / 'config' / 'unicycle_sim.yaml', SIM, 'unicycle_sim'),
    ],
    ids=['x80sv_driver.yaml', 'unicycle_sim.yaml'],
)
def test_shipped_params_file_matches_the_spec(path, spec, section):
    values = yaml.safe_load(path.read_text(encoding='utf-8'))[section]['ros__parameters']
    for name, value in values.items():
        assert name in spec, f'{path.name}: {name} is not a parameter of {spec.executable}'
        assert spec[name].coerce(value) == spec[name].default, f'{path.name}: {name}'
    robot = {n for n in spec.names if n.startswith(('robot.', 'sensors.'))}
    assert set(values) == set(spec.names) - robot


def test_the_robot_description_file_gives_the_defaults_of_both_nodes():
    for name, value in load_robot_parameters(default_config_path()).items():
        assert DRIVER[name].coerce(value) == DRIVER[name].default == SIM[name].default, name


@pytest.mark.parametrize(
    'package, executable', [('x80sv_driver', 'x80sv_driver_node'), ('quad_sim', 'unicycle_sim_node')]
)
def test_help_lists_parameters_and_topics_without_starting_a_node(package, executable):
    from ros_harness import executable as installed

    result = subprocess.run([installed(package, executable), '--help'], capture_output=True, text=True, timeout=30)
    assert result.returncode == 0, result.stderr
    assert 'cmd_vel_timeout  (double, default 0.5, [0.05, 10], s)' in result.stdout
    assert 'cmd_vel  geometry_msgs/msg/Twist  [best effort, volatile, depth 10]' in result.stdout
    assert 'ready' not in result.stdout + result.stderr

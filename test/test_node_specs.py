"""Every node executable is declared by one NodeSpec: --help, shipped YAML and the nodes agree.

* `<node> --help` exits 0 within 10 s, prints every declared parameter, and neither initialises
  rclpy nor opens a socket (both are replaced by tripwires in the child process).
* Every shipped parameter file (``ros_ws/src/*/config/*.yaml``) names only declared parameters of
  the node its section is for, with values the declarations allow.
* Every declaration file (``ros_ws/src/*/node_specs/*.yaml``) loads; each node executable has one,
  and the values in them that have a Python source (choices of a Python constant, a default computed
  from the dissertation's mission) equal that source.
"""

from __future__ import annotations

import ast
import importlib
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from robot_common.parameters import NodeSpec, node_spec_from_yaml, spec_path, spec_table_from_yaml

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / 'ros_ws' / 'src'


def console_scripts() -> dict[str, tuple[str, str, str]]:
    """{executable: (package, module, function)} from every package's setup.py."""
    scripts = {}
    for setup in sorted(SRC.glob('*/setup.py')):
        tree = ast.parse(setup.read_text())
        for node in ast.walk(tree):
            if (
                isinstance(node, ast.Constant)
                and isinstance(node.value, str)
                and ' = ' in node.value
                and ':' in node.value
            ):
                name, _, target = node.value.partition(' = ')
                module, _, function = target.strip().partition(':')
                scripts[name.strip()] = (setup.parent.name, module, function)
    return scripts


def node_executables() -> dict[str, tuple[str, str, str]]:
    """The console scripts whose module defines a NodeSpec ``SPEC`` or lives in ``<pkg>.nodes``."""
    found = {}
    for name, (package, module, function) in console_scripts().items():
        if '.nodes.' in module or isinstance(getattr(importlib.import_module(module), 'SPEC', None), NodeSpec):
            found[name] = (package, module, function)
    return found


NODES = node_executables()
EXPECTED = {
    'altitude_controller',
    'delay_estimator',
    'ardrone_driver_node',
    'foxglove_bridge',
    'demo_publisher',
    'nav_fsm_node',
    'quad_sim_node',
    'unicycle_sim_node',
    'x80sv_driver_node',
}

TRIPWIRES = '''
import socket, sys
import rclpy
def _tripped(*_a, **_k):
    raise SystemExit('tripwire: {what} during --help')
rclpy.init = lambda *a, **k: _tripped()
socket.socket.__init__ = lambda *a, **k: _tripped()
sys.argv = [{exe!r}, '--help']
from {module} import {function} as main
main()
'''


def test_every_node_executable_is_found():
    assert EXPECTED <= set(NODES), sorted(EXPECTED - set(NODES))


@pytest.mark.parametrize('executable', sorted(NODES))
def test_help_prints_the_parameters_without_starting_a_node(executable):
    _package, module, function = NODES[executable]
    spec = getattr(importlib.import_module(module), 'SPEC', None)
    assert isinstance(spec, NodeSpec), f'{module} declares no NodeSpec SPEC'
    assert spec.executable == executable
    code = TRIPWIRES.format(what='rclpy.init or a socket', exe=executable, module=module, function=function)
    done = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=10)
    assert done.returncode == 0, done.stderr[-2000:]
    assert 'tripwire' not in done.stdout + done.stderr
    assert done.stdout.startswith(f'usage: {executable}')
    for parameter in spec.parameters:
        assert f'  {parameter.name}  (' in done.stdout, parameter.name


def _sections(document, path=''):
    """(node path, {dotted name: value}) of every ros__parameters section of a params file."""
    for key, value in (document or {}).items():
        here = f'{path}/{key}' if path else str(key)
        if not isinstance(value, dict):
            continue
        if 'ros__parameters' in value:
            flat = {}

            def walk(prefix, tree, flat=flat):
                for k, v in tree.items():
                    if isinstance(v, dict):
                        walk(f'{prefix}{k}.', v, flat)
                    else:
                        flat[f'{prefix}{k}'] = v

            walk('', value['ros__parameters'])
            yield here, flat
        yield from _sections({k: v for k, v in value.items() if k != 'ros__parameters'}, here)


SPECS = {
    spec.node_name: spec
    for spec in (getattr(importlib.import_module(module), 'SPEC', None) for _pkg, module, _fn in NODES.values())
    if isinstance(spec, NodeSpec)
}
PARAM_FILES = sorted(p for p in SRC.glob('*/config/*.yaml'))


@pytest.mark.parametrize('path', PARAM_FILES, ids=lambda p: f'{p.parent.parent.name}/{p.name}')
def test_shipped_parameter_files_match_the_declarations(path):
    document = yaml.safe_load(path.read_text())
    sections = list(_sections(document))
    assert sections, f'{path}: no ros__parameters section'
    for section, values in sections:
        node_name = section.rsplit('/', 1)[-1]
        if '*' in node_name:  # shared by several nodes: every key must be declared by one of them
            for name, value in values.items():
                owners = [spec for spec in SPECS.values() if name in spec]
                assert owners, f'{path.name} [{section}]: {name} is declared by no node'
                for spec in owners:
                    assert spec[name].problem(spec[name].coerce(value)) is None, (path.name, name, value)
            continue
        assert node_name in SPECS, f'{path.name}: section {section} names no node of the workspace'
        spec = SPECS[node_name]
        for name, value in values.items():
            if name.startswith('qos_overrides.') or name == 'use_sim_time':
                continue
            assert name in spec, f'{path.name} [{section}]: {name} is not a parameter of {spec.executable}'
            problem = spec[name].problem(spec[name].coerce(value))
            assert problem is None, f'{path.name} [{section}]: {name}: {problem}'


SPEC_FILES = sorted(SRC.glob('*/node_specs/*.yaml'))


@pytest.mark.parametrize('path', SPEC_FILES, ids=lambda p: f'{p.parent.parent.name}/{p.name}')
def test_every_declaration_file_loads_and_belongs_to_a_node_or_a_pair(path):
    document = yaml.safe_load(path.read_text())
    if 'executable' in document:
        spec = node_spec_from_yaml(path)
        assert spec.executable == path.stem and spec.executable in NODES
        assert NODES[spec.executable][0] == path.parent.parent.name  # the executable's own package
    else:
        table = spec_table_from_yaml(path)
        assert path.parent.parent.name == 'robot_common' and table.parameters and table.topics


@pytest.mark.parametrize('executable', sorted(EXPECTED))
def test_every_node_executable_is_declared_by_its_file(executable):
    package, module, _function = NODES[executable]
    path = spec_path(package, executable)
    assert path.is_file(), path
    own = node_spec_from_yaml(path)
    spec = importlib.import_module(module).SPEC
    assert (own.executable, own.node_name, own.description) == (spec.executable, spec.node_name, spec.description)
    assert set(own.names) <= set(spec.names) and set(own.topics) <= set(spec.topics)


def _python_sources():
    """(executable, parameter, field, the Python value the YAML literal must equal)."""
    from altitude_control import output_units
    from altitude_control.missions import DISSERTATION_MISSION, flatten_mission, parse_mission
    from live_view import core
    from quad_sim.altitude_plants import ARDRONE_SAMPLE_TIME
    from quad_sim.drone_sim import MODELS
    from quad_sim.quadrotor import PRESETS

    return [
        ('altitude_controller', 'mission', 'default', flatten_mission(parse_mission(DISSERTATION_MISSION))),
        ('altitude_controller', 'output_units', 'choices', tuple(output_units.OUTPUT_UNITS)),
        ('delay_estimator', 'command_units', 'choices', tuple(output_units.OUTPUT_UNITS)),
        ('quad_sim_node', 'model', 'choices', tuple(MODELS)),
        ('quad_sim_node', 'preset', 'choices', tuple(sorted(PRESETS))),
        ('quad_sim_node', 'rate', 'default', 1.0 / ARDRONE_SAMPLE_TIME),
        ('foxglove_bridge', 'asset_uri_allowlist', 'default', list(core.DEFAULT_ASSET_URI_ALLOWLIST)),
        ('foxglove_bridge', 'capabilities', 'default', list(core.DEFAULT_CAPABILITIES)),
        ('foxglove_bridge', 'capabilities', 'description', None),
    ]


@pytest.mark.parametrize('executable, name, attribute, expected', _python_sources(), ids=lambda v: str(v)[:24])
def test_declared_values_with_a_python_source_equal_it(executable, name, attribute, expected):
    spec = importlib.import_module(NODES[executable][1]).SPEC
    if attribute == 'description':  # the capability list named in the text is core's
        from live_view import core

        assert f'({", ".join(core.CAPABILITIES)})' in spec[name].description
        return
    assert getattr(spec[name], attribute) == expected

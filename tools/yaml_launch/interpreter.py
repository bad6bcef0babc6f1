"""Evaluating a YAML launch file into the processes it starts, the way stock launch would.

Every action of the project's launch files is static (no event handlers, timers or respawns), so
the whole description is evaluated before the first process starts: a bad file, a missing
argument or an unknown package is reported before anything runs. Values are typed as launch_ros
types them (the gotchas in the module docstring of :func:`param_value`).
"""

from __future__ import annotations

import os
import shutil
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from . import schema, substitutions
from .document import Entity, LaunchError, read_file

#: The actions ./launch runs; the rest of Jazzy's (schema.ACTIONS) are refused with one line.
SUPPORTED = (
    'arg',
    'let',
    'node',
    'executable',
    'include',
    'group',
    'push-ros-namespace',
    'push_ros_namespace',
    'set_env',
    'unset_env',
    'log',
)
#: node / executable attributes ./launch does not implement (the schema accepts them).
UNSUPPORTED_NODE_ATTRS = (
    'respawn',
    'respawn_delay',
    'respawn_max_retries',
    'launch-prefix',
    'cwd',
    'shell',
    'emulate_tty',
    'on_exit',
    'ros_args',
)
MAX_INCLUDE_DEPTH = 32
DEFAULT_SIGTERM_TIMEOUT = 5.0  # launch's defaults: SIGINT, then SIGTERM after 5 s, then SIGKILL after 5 s
DEFAULT_SIGKILL_TIMEOUT = 5.0


@dataclass
class ProcessSpec:
    """One process to start: its launch-style label (``exe-N``), command line and environment."""

    label: str
    argv: list
    env: dict
    output: str = 'log'
    sigterm_timeout: float = DEFAULT_SIGTERM_TIMEOUT
    sigkill_timeout: float = DEFAULT_SIGKILL_TIMEOUT
    node_name: str | None = None
    namespace: str | None = None


@dataclass
class DeclaredArg:
    name: str
    path: Path
    line: int
    default: list | None  # parts (substitutions.parse), None when the argument is required
    description: str
    choices: list = field(default_factory=list)


@dataclass
class _Context:
    configurations: dict
    environment: dict
    namespace: str


def find_prefix(package: str) -> Path:
    """The install prefix of ``package`` on AMENT_PREFIX_PATH (the ament index); raises ValueError."""
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if prefix and (Path(prefix) / 'share' / 'ament_index' / 'resource_index' / 'packages' / package).is_file():
            return Path(prefix)
    raise ValueError(f"package '{package}' not found (is the workspace built and sourced?)")


def declared_args(path: Path) -> list[DeclaredArg]:
    """The ``arg`` declarations at the top level of a launch file (what ``ros2 launch -s`` lists)."""
    out = []
    for entity in read_file(path):
        if entity.tag == 'arg':
            out.append(_declared(entity))
    return out


def _declared(entity: Entity) -> DeclaredArg:
    default = entity.attrs.get('default')
    try:
        parts = None if default is None else substitutions.parse(default)
    except substitutions.SubstitutionSyntaxError as exc:
        raise entity.error(str(exc), 'default') from None
    return DeclaredArg(
        entity.attrs['name'],
        entity.path,
        entity.line,
        parts,
        entity.attrs.get('description', ''),
        [c.attrs['value'] for c in entity.subs.get('choice', [])],
    )


class Interpreter:
    """Evaluates a launch file with the command-line arguments into :class:`ProcessSpec`s."""

    def __init__(self, arguments: dict[str, str], params_dir: Path, environment: dict | None = None):
        self.arguments = dict(arguments)
        self.params_dir = params_dir
        self.environment = dict(os.environ if environment is None else environment)
        self.processes: list[ProcessSpec] = []
        self.declared: dict[str, DeclaredArg] = {}
        self.log_lines: list[str] = []
        self._counts: dict[str, int] = {}
        self._anon: dict[str, str] = {}
        self._params_files = 0

    def run(self, path: Path) -> list[ProcessSpec]:
        """Evaluate ``path``; raises LaunchError (file and line) for anything it refuses."""
        context = _Context(dict(self.arguments), dict(self.environment), '')
        self._file(Path(path).absolute(), context, 0)
        unknown = sorted(set(self.arguments) - set(self.declared))
        if unknown:
            raise LaunchError(
                path,
                None,
                f"unknown argument(s) {', '.join(repr(u) for u in unknown)} "
                f"(declared: {', '.join(sorted(self.declared)) or 'none'})",
            )
        return self.processes

    # --- evaluation helpers -------------------------------------------------------------------
    def _scope(self, entity: Entity, context: _Context) -> substitutions.Scope:
        return substitutions.Scope(context.configurations, context.environment, entity.path, find_prefix, self._anon)

    def _text(self, entity: Entity, attr: str, context: _Context, value: str | None = None) -> str:
        """An attribute's string with its substitutions performed; errors carry the attribute's line."""
        raw = entity.attrs[attr] if value is None else value
        try:
            return substitutions.evaluate(substitutions.parse(raw), self._scope(entity, context))
        except ValueError as exc:
            raise entity.error(str(exc), attr) from None

    def _condition(self, entity: Entity, context: _Context) -> bool:
        for attr, wanted in (('if', True), ('unless', False)):
            if attr in entity.attrs:
                text = self._text(entity, attr, context).strip().lower()
                if text in ('true', '1'):
                    return wanted
                if text in ('false', '0'):
                    return not wanted
                raise entity.error(f"condition '{attr}' must be true/false/1/0, got {text!r}", attr)
        return True

    # --- actions ------------------------------------------------------------------------------
    def _file(self, path: Path, context: _Context, depth: int) -> None:
        if depth > MAX_INCLUDE_DEPTH:
            raise LaunchError(path, None, f'includes nested deeper than {MAX_INCLUDE_DEPTH} (an include loop?)')
        self._actions(read_file(path), context, depth)

    def _actions(self, entities: list[Entity], context: _Context, depth: int) -> None:
        for entity in entities:
            if entity.tag not in SUPPORTED:
                raise entity.error(
                    f"tag '{entity.tag}' is valid in ROS 2 Jazzy but not supported by ./launch "
                    f"(supported: {', '.join(SUPPORTED)})"
                )
            if not self._condition(entity, context):
                continue
            getattr(self, '_' + entity.tag.replace('-', '_'))(entity, context, depth)

    def _arg(self, entity: Entity, context: _Context, depth: int) -> None:
        arg = _declared(entity)
        self.declared.setdefault(arg.name, arg)
        if arg.name not in context.configurations:
            if arg.default is None:
                raise entity.error(f"required argument '{arg.name}' not given (pass {arg.name}:=VALUE)")
            context.configurations[arg.name] = self._text(entity, 'default', context)
        value = context.configurations[arg.name]
        if arg.choices and value not in arg.choices:
            raise entity.error(f"argument '{arg.name}' is {value!r}, not one of {', '.join(arg.choices)}")

    def _let(self, entity: Entity, context: _Context, depth: int) -> None:
        context.configurations[self._text(entity, 'name', context)] = self._text(entity, 'value', context)

    def _set_env(self, entity: Entity, context: _Context, depth: int) -> None:
        context.environment[self._text(entity, 'name', context)] = self._text(entity, 'value', context)

    def _unset_env(self, entity: Entity, context: _Context, depth: int) -> None:
        context.environment.pop(self._text(entity, 'name', context), None)

    def _log(self, entity: Entity, context: _Context, depth: int) -> None:
        self.log_lines.append(self._text(entity, 'message', context))

    def _push_ros_namespace(self, entity: Entity, context: _Context, depth: int) -> None:
        context.namespace = join_namespace(context.namespace, self._text(entity, 'namespace', context))

    def _group(self, entity: Entity, context: _Context, depth: int) -> None:
        scoped = self._bool(entity, 'scoped', context, True)
        forwarding = self._bool(entity, 'forwarding', context, True)
        if not scoped:
            self._actions(entity.children, context, depth)
            return
        configurations = dict(context.configurations) if forwarding else {}
        for keep in entity.subs.get('keep', []):
            name = self._text(keep, 'name', context)
            if 'value' in keep.attrs:
                configurations[name] = self._text(keep, 'value', context)
            elif name in context.configurations:
                configurations[name] = context.configurations[name]
        self._actions(entity.children, _Context(configurations, dict(context.environment), context.namespace), depth)

    def _include(self, entity: Entity, context: _Context, depth: int) -> None:
        target = Path(self._text(entity, 'file', context))
        if not target.is_absolute():
            target = Path.cwd() / target
        if not target.is_file():
            raise entity.error(f'included file {target} does not exist', 'file')
        if not target.name.endswith(('.yaml', '.yml')):
            raise entity.error(f'included file {target.name}: ./launch runs YAML launch files only', 'file')
        values = [(self._text(a, 'name', context), self._text(a, 'value', context)) for a in entity.subs.get('arg', [])]
        context.configurations.update(values)  # include does not scope (a group around it does)
        self._file(target.absolute(), context, depth + 1)

    def _bool(self, entity: Entity, attr: str, context: _Context, default: bool) -> bool:
        if attr not in entity.attrs:
            return default
        value = entity.attrs[attr]
        if isinstance(value, bool):
            return value
        text = self._text(entity, attr, context).strip().lower()
        if text in ('true', '1'):
            return True
        if text in ('false', '0'):
            return False
        raise entity.error(f"'{attr}' must be true or false, got {text!r}", attr)

    def _float(self, entity: Entity, attr: str, context: _Context, default: float) -> float:
        if attr not in entity.attrs:
            return default
        value = entity.attrs[attr]
        try:
            return float(value if isinstance(value, float) else self._text(entity, attr, context))
        except ValueError:
            raise entity.error(f"'{attr}' must be a number, got {value!r}", attr) from None

    def _node(self, entity: Entity, context: _Context, depth: int) -> None:
        for attr in UNSUPPORTED_NODE_ATTRS:
            if attr in entity.attrs:
                raise entity.error(
                    f"node attribute '{attr}' is valid in ROS 2 Jazzy but not supported by ./launch", attr
                )
        executable = self._text(entity, 'exec', context)
        if 'pkg' in entity.attrs:
            package = self._text(entity, 'pkg', context)
            try:
                path = find_prefix(package) / 'lib' / package / executable
            except ValueError as exc:
                raise entity.error(str(exc), 'pkg') from None
            if not os.access(path, os.X_OK):
                raise entity.error(f"no executable '{executable}' in package '{package}'", 'exec')
        else:
            found = shutil.which(executable, path=context.environment.get('PATH'))
            if found is None:
                raise entity.error(f"executable '{executable}' not found on PATH", 'exec')
            path = Path(found)
        argv = [str(path)] + self._command_line(entity, 'args', context)
        ros_args: list[str] = []
        node_name = self._text(entity, 'name', context) if 'name' in entity.attrs else None
        if node_name:
            ros_args += ['-r', f'__node:={node_name}']
        namespace = context.namespace
        if 'namespace' in entity.attrs:
            namespace = join_namespace(context.namespace, self._text(entity, 'namespace', context))
        if namespace:
            ros_args += ['-r', f'__ns:={namespace}']
        for param in entity.subs.get('param', []):
            if 'from' in param.attrs:
                params_file = Path(self._text(param, 'from', context))
                if not params_file.is_file():
                    raise param.error(f'parameter file {params_file} does not exist', 'from')
                if 'allow_substs' in param.attrs:
                    raise param.error(
                        "'allow_substs' is valid in ROS 2 Jazzy but not supported by ./launch", 'allow_substs'
                    )
                ros_args += ['--params-file', str(params_file)]
            else:
                ros_args += ['--params-file', str(self._params_file(self._params(param, context, '')))]
        for remap in entity.subs.get('remap', []):
            ros_args += ['-r', f"{self._text(remap, 'from', context)}:={self._text(remap, 'to', context)}"]
        argv += ['--ros-args', *ros_args]  # launch_ros appends --ros-args to every node, even bare
        label = self._text(entity, 'exec_name', context) if 'exec_name' in entity.attrs else Path(executable).name
        self._add_process(entity, context, label, argv, node_name, namespace or '/')

    def _executable(self, entity: Entity, context: _Context, depth: int) -> None:
        for attr in UNSUPPORTED_NODE_ATTRS:
            if attr in entity.attrs:
                raise entity.error(f"attribute '{attr}' is valid in ROS 2 Jazzy but not supported by ./launch", attr)
        argv = self._command_line(entity, 'cmd', context)
        if not argv:
            raise entity.error("'cmd' is empty", 'cmd')
        if '/' not in argv[0]:
            found = shutil.which(argv[0], path=context.environment.get('PATH'))
            if found is None:
                raise entity.error(f"executable '{argv[0]}' not found on PATH", 'cmd')
            argv[0] = found
        elif not os.access(argv[0], os.X_OK):
            raise entity.error(f"'{argv[0]}' is not an executable file", 'cmd')
        label = self._text(entity, 'name', context) if 'name' in entity.attrs else Path(argv[0]).name
        self._add_process(entity, context, label, argv, None, None)

    def _add_process(self, entity: Entity, context: _Context, label: str, argv: list, node_name, namespace) -> None:
        env = dict(context.environment)
        for item in entity.subs.get('env', []):
            env[self._text(item, 'name', context)] = self._text(item, 'value', context)
        output = self._text(entity, 'output', context) if 'output' in entity.attrs else 'log'
        if output not in schema.OUTPUTS:
            raise entity.error(f"output must be one of {', '.join(schema.OUTPUTS)}, got {output!r}", 'output')
        self._counts[label] = self._counts.get(label, 0) + 1
        self.processes.append(
            ProcessSpec(
                f'{label}-{self._counts[label]}',
                argv,
                env,
                output,
                self._float(entity, 'sigterm_timeout', context, DEFAULT_SIGTERM_TIMEOUT),
                self._float(entity, 'sigkill_timeout', context, DEFAULT_SIGKILL_TIMEOUT),
                node_name,
                namespace,
            )
        )

    def _command_line(self, entity: Entity, attr: str, context: _Context) -> list[str]:
        """``args`` split as launch splits it: at whitespace in the literal text, a substitution's
        value never split (launch frontend ``_parse_cmdline``)."""
        if attr not in entity.attrs:
            return []
        try:
            parts = substitutions.parse(entity.attrs[attr])
            scope = self._scope(entity, context)
            tokens, current, open_token = [], [], False
            for part in parts:
                if isinstance(part, substitutions.Sub):
                    current.append(substitutions.evaluate([part], scope))
                    open_token = True
                    continue
                pieces = part.split()
                if part[:1].isspace() and open_token:
                    tokens.append(''.join(current))
                    current, open_token = [], False
                for i, piece in enumerate(pieces):
                    current.append(piece)
                    open_token = True
                    if i < len(pieces) - 1 or part[-1:].isspace():
                        tokens.append(''.join(current))
                        current, open_token = [], False
            if open_token:
                tokens.append(''.join(current))
            return tokens
        except ValueError as exc:
            raise entity.error(str(exc), attr) from None

    def _params(self, param: Entity, context: _Context, prefix: str) -> dict:
        name = prefix + self._text(param, 'name', context)
        if 'param' in param.subs:
            out = {}
            for child in param.subs['param']:
                out.update(self._params(child, context, name + '.'))
            return out
        try:
            return {
                name: param_value(
                    param.attrs['value'],
                    param.attrs.get('type'),
                    lambda text: self._text(param, 'value', context, text),
                )
            }
        except ValueError as exc:
            raise param.error(f"parameter '{name}': {exc}", 'value') from None

    def _params_file(self, params: dict) -> Path:
        self._params_files += 1
        path = self.params_dir / f'params_{self._params_files}.yaml'
        path.write_text(yaml.safe_dump({'/**': {'ros__parameters': params}}, default_flow_style=False))
        return path


def join_namespace(base: str, namespace: str) -> str:
    """A pushed or node namespace relative to ``base`` (absolute when it starts with '/')."""
    namespace = namespace.strip()
    if not namespace:
        return base
    joined = namespace if namespace.startswith('/') else f"{base.rstrip('/')}/{namespace}"
    return '/' + joined.strip('/') if joined.strip('/') else '/'


_PARAM_TYPES = {
    'str': (str, False),
    'bool': (bool, False),
    'float': (float, False),
    'int': (int, False),
    'list_of_str': (str, True),
    'list_of_bool': (bool, True),
    'list_of_float': (float, True),
    'list_of_int': (int, True),
    'yaml': (None, False),
}


def param_value(value, value_type: str | None, substitute):
    """A node parameter's value, typed as launch_ros types it (``ParameterValue`` with launch's
    ``perform_typed_substitution``); raises ValueError with the reason.

    * A YAML number, bool or list keeps its YAML type; a list must have items of one type.
    * A string without substitutions stays a string: ``value: "0.37"`` is the string '0.37',
      which a double parameter refuses (and which ``type: float`` does not convert either).
    * A string with substitutions is re-read as YAML after substitution ('10' an int, '10.0' a
      float, 'true'/'on' a bool; PyYAML keeps '1e3' a string); a mapping, null or mixed list is
      refused.
    * ``type`` coerces the substituted string instead: int()/float(), a YAML bool ('1'/'0' too),
      the string as is, a YAML list of that item type; ``yaml`` is the same as no type.
    ``substitute(text)`` performs a string's substitutions.
    """
    scalar, is_list = _PARAM_TYPES[value_type] if value_type else (None, False)
    if isinstance(value, list):
        if any(isinstance(v, str) and substitutions.has_substitutions(v) for v in value):
            raise ValueError('substitutions inside a list value are not supported by ./launch')
        if scalar is not None and not is_list:
            raise ValueError(f"a list value cannot have the scalar type '{value_type}'")
        if len({type(v) for v in value}) > 1 or any(isinstance(v, (list, dict)) or v is None for v in value):
            raise ValueError(f'expected a list with items of one type (bool, int, float or str), got {value!r}')
        if scalar is not None and not all(isinstance(v, scalar) for v in value):
            raise ValueError(f'{value!r} is not a {value_type}')
        return value
    if not isinstance(value, str) or not substitutions.has_substitutions(value):
        if scalar is not None and (is_list or not isinstance(value, scalar)):
            raise ValueError(
                f'the literal {value!r} is not a {value_type} (write it unquoted, or build it from a substitution)'
            )
        return value
    return coerce(substitute(value), scalar, is_list)


def _as_yaml(text: str):
    if not text:
        return text
    try:
        loaded = yaml.safe_load(text)
    except yaml.YAMLError:
        raise ValueError(f'{text!r} is not valid YAML') from None
    if isinstance(loaded, list):
        member = next((type(v) for v in loaded if type(v) is not str), str)
        if member not in (bool, int, float, str) or not all(isinstance(v, member) for v in loaded):
            raise ValueError(f'{text!r} is not a list with items of one type (bool, int, float or str)')
    elif not isinstance(loaded, (bool, int, float, str)):
        raise ValueError(f'{text!r} gives a {type(loaded).__name__}, not a bool, int, float, str or list')
    return loaded


def coerce(text: str, scalar: type | None, is_list: bool):
    """A substituted string coerced as launch's ``coerce_to_type`` does; raises ValueError."""
    if scalar is None:
        return _as_yaml(text)
    name = f'list of {scalar.__name__}' if is_list else scalar.__name__
    if is_list:
        loaded = _as_yaml(text)
        if not isinstance(loaded, list) or not all(isinstance(v, scalar) for v in loaded):
            raise ValueError(f'{text!r} is not a {name}')
        return loaded
    if scalar is str:
        return text
    if scalar in (int, float):
        try:
            return scalar(text)
        except ValueError:
            raise ValueError(f'{text!r} is not a {name}') from None
    loaded = _as_yaml({'1': 'true', '0': 'false'}.get(text, text))
    if not isinstance(loaded, bool):
        raise ValueError(f'{text!r} is not a bool')
    return loaded

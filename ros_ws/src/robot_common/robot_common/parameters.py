"""One declarative parameter mechanism for every node: declare once, get descriptors, checks and --help.

A node lists its parameters once, as :class:`ParamSpec` entries of a :class:`NodeSpec` (with the
topics, services and actions it uses as :class:`TopicSpec` entries). From that one table:

* :meth:`NodeSpec.declare` declares every parameter with a ``ParameterDescriptor`` (description,
  type, range, choices as ``additional_constraints``, read-only), checks the start-up values
  (range, choices, finiteness; a violation raises :class:`ParameterSpecError`, which
  :func:`robot_common.node_runtime.run_node` prints as one line and exits 2), and installs the
  run-time check: a ``ros2 param set`` outside the declared range or choices is refused with a
  reason, before the node's own ``on_change`` callback runs.
* An integer literal for a double parameter (``-p actuator_delay:=1``, a YAML ``1``, or
  ``ros2 param set … 1``) is accepted as that float, as users expect; rclpy alone rejects it.
* :meth:`NodeSpec.help_text` is what ``<executable> --help`` prints: parameters (name, type,
  default, range, description) and topics. ``run_node(…, spec=SPEC)`` prints it and exits 0
  before ``rclpy.init``: no node is created and nothing is sent.

The type of a parameter is the type of its default (bool, int, float → double, str, or a
non-empty list of one of them). ``read_only`` parameters are fixed at start-up (connection
settings, hardware constants): the descriptor refuses a run-time change, so a change can never
silently not apply.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult

ParameterValue = bool | int | float | str | list[bool] | list[int] | list[float] | list[str]

_SCALAR_TYPES = {bool: 'bool', int: 'int', float: 'double', str: 'string'}
DIRECTIONS = ('pub', 'sub', 'service', 'client', 'action', 'action_client')


class ParameterSpecError(ValueError):
    """A parameter value that its declaration does not allow (one line, names the parameter)."""


def _scalar_type(value: object) -> str:
    for kind, name in _SCALAR_TYPES.items():
        if type(value) is kind:
            return name
    raise TypeError(f'unsupported parameter value {value!r} (bool, int, float, str or a list of one)')


def type_of(default: object) -> str:
    """The ROS parameter type name of a default value: ``double``, ``int[]``, …; raises TypeError."""
    if isinstance(default, (list, tuple)):
        if not default:
            raise TypeError('an array parameter needs a non-empty default (its element type)')
        kinds = {_scalar_type(v) for v in default}
        if kinds == {'int', 'double'}:
            return 'double[]'
        if len(kinds) != 1:
            raise TypeError(f'array default {list(default)!r} mixes element types')
        return kinds.pop() + '[]'
    return _scalar_type(default)


@dataclass(frozen=True)
class ParamSpec:
    """One parameter: name, default (which gives its type), description, limits, read-only.

    ``low``/``high`` are an inclusive range (for an array, of every element); ``choices`` the
    allowed values of a string (or int) parameter; ``unit`` is shown in ``--help``. A double
    parameter must be finite unless ``finite`` is false.
    """

    name: str
    default: ParameterValue | tuple
    description: str
    low: float | None = None
    high: float | None = None
    choices: tuple = ()
    read_only: bool = False
    unit: str = ''
    finite: bool = True

    def __post_init__(self) -> None:
        kind = type_of(self.default)  # raises TypeError for an unsupported default
        if isinstance(self.default, tuple):
            object.__setattr__(self, 'default', list(self.default))
        if kind == 'double[]':
            object.__setattr__(self, 'default', [float(v) for v in self.default])  # type: ignore[union-attr]
        if (self.low is not None or self.high is not None) and kind in ('bool', 'string', 'bool[]', 'string[]'):
            raise TypeError(f'{self.name}: a {kind} parameter has no range')
        problem = self.problem(self.default)
        if problem:
            raise ValueError(f'{self.name}: the default {self.default!r} is not allowed: {problem}')

    @property
    def type_name(self) -> str:
        """``bool``, ``int``, ``double``, ``string`` or one of them with ``[]``."""
        return type_of(self.default)

    def with_default(self, default: ParameterValue) -> ParamSpec:
        """The same parameter with another default (a pair table's entry, specialised)."""
        return replace(self, default=default)

    def constraints(self) -> str:
        """The range and choices in words, for the descriptor and ``--help`` ('' if none)."""
        parts = []
        if self.low is not None or self.high is not None:
            low = '-inf' if self.low is None else _format_value(self.low)
            high = 'inf' if self.high is None else _format_value(self.high)
            parts.append(f'[{low}, {high}]')
        if self.choices:
            parts.append('one of ' + ', '.join(str(c) for c in self.choices))
        return '; '.join(parts)

    def descriptor(self) -> ParameterDescriptor:
        """The ``ParameterDescriptor`` ROS tools show (``ros2 param describe``)."""
        with_unit = self.unit and f'[{self.unit}]' not in self.description
        description = self.description + (f' [{self.unit}]' if with_unit else '')
        descriptor = ParameterDescriptor(
            description=description, read_only=self.read_only, additional_constraints=self.constraints()
        )
        if self.low is not None or self.high is not None:
            if self.type_name == 'int':
                descriptor.integer_range = [
                    IntegerRange(
                        from_value=int(self.low if self.low is not None else -(2**63)),
                        to_value=int(self.high if self.high is not None else 2**63 - 1),
                        step=0,
                    )
                ]
            elif self.type_name == 'double':
                descriptor.floating_point_range = [
                    FloatingPointRange(
                        from_value=float(self.low if self.low is not None else -math.inf),
                        to_value=float(self.high if self.high is not None else math.inf),
                        step=0.0,
                    )
                ]
        return descriptor

    def coerce(self, value: Any) -> Any:
        """``value`` with integer literals turned into floats for a double (array) parameter."""
        kind = self.type_name
        if kind == 'double' and type(value) is int:
            return float(value)
        if kind == 'double[]' and isinstance(value, (list, tuple)) and all(type(v) in (int, float) for v in value):
            return [float(v) for v in value]
        return value

    def problem(self, value: Any) -> str | None:
        """Why ``value`` is not allowed (range, choices, finiteness, element type), or None."""
        values = list(value) if isinstance(value, (list, tuple)) else [value]
        if isinstance(value, (list, tuple)) and not self.type_name.endswith('[]'):
            return f'expected a {self.type_name}, got a list'
        for v in values:
            if isinstance(v, float) and self.finite and not math.isfinite(v):
                return f'must be finite, got {v}'
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                if self.low is not None and v < self.low:
                    return f'{v:g} is below the minimum {self.low:g}'
                if self.high is not None and v > self.high:
                    return f'{v:g} is above the maximum {self.high:g}'
        if self.choices:
            bad = [v for v in values if v not in self.choices]
            if bad:
                return f'{bad[0]!r} is not one of {", ".join(str(c) for c in self.choices)}'
        return None


@dataclass(frozen=True)
class TopicSpec:
    """One endpoint a node uses: a topic it publishes (``pub``) or subscribes (``sub``), or a
    service / action it offers (``service``, ``action``) or calls (``client``, ``action_client``).

    ``qos`` names a profile of :mod:`robot_common.qos` (topics only); ``name`` is as the node
    creates it (relative names resolve in the node's namespace).
    """

    name: str
    type: str
    direction: str
    qos: str = ''
    description: str = ''

    def __post_init__(self) -> None:
        if self.direction not in DIRECTIONS:
            raise ValueError(f'{self.name}: direction must be one of {", ".join(DIRECTIONS)}')
        if self.direction in ('pub', 'sub'):
            from robot_common.qos import profile

            profile(self.qos or 'reliable')  # raises KeyError for an unknown profile name

    @property
    def qos_name(self) -> str:
        """The QoS profile's name in :mod:`robot_common.qos` (``'reliable'`` when none is given)."""
        return self.qos or 'reliable'


OnChange = Callable[[list], SetParametersResult | str | None]


@dataclass(frozen=True)
class NodeSpec:
    """A node's parameters and endpoints, declared once (see the module docstring)."""

    executable: str
    node_name: str
    description: str
    parameters: tuple[ParamSpec, ...] = ()
    topics: tuple[TopicSpec, ...] = ()
    notes: str = ''
    _index: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, 'parameters', tuple(self.parameters))
        object.__setattr__(self, 'topics', tuple(self.topics))
        for spec in self.parameters:
            if spec.name in self._index:
                raise ValueError(f'{self.executable}: parameter {spec.name} declared twice')
            self._index[spec.name] = spec

    # ------------------------------------------------------------------ table access
    def __getitem__(self, name: str) -> ParamSpec:
        return self._index[name]

    def __contains__(self, name: object) -> bool:
        return name in self._index

    @property
    def names(self) -> list[str]:
        """The parameter names, in declaration order."""
        return [spec.name for spec in self.parameters]

    def defaults(self) -> dict[str, Any]:
        """{name: default} of every parameter."""
        return {spec.name: spec.default for spec in self.parameters}

    def topic(self, name: str) -> TopicSpec:
        """The endpoint called ``name``; raises KeyError."""
        for topic in self.topics:
            if topic.name == name:
                return topic
        raise KeyError(f'{self.executable} has no endpoint {name!r}')

    def extended(
        self,
        parameters: Iterable[ParamSpec] = (),
        topics: Iterable[TopicSpec] = (),
        *,
        before: Iterable[ParamSpec] = (),
        topics_before: Iterable[TopicSpec] = (),
        **changes: Any,
    ) -> NodeSpec:
        """A copy with more parameters/endpoints (and other fields changed).

        ``parameters``/``topics`` come after the spec's own, ``before``/``topics_before`` ahead of
        them (the order of ``--help``). Raises ValueError for a parameter declared twice.
        """
        return replace(
            self,
            parameters=(*before, *self.parameters, *parameters),
            topics=(*topics_before, *self.topics, *topics),
            **changes,
        )

    @classmethod
    def from_yaml(cls, path: str | Path) -> NodeSpec:
        """The spec declared by a YAML file (:func:`node_spec_from_yaml`); raises ParameterSpecError."""
        return node_spec_from_yaml(path)

    # ------------------------------------------------------------------ checks
    def check(self, parameters: Sequence[Any]) -> SetParametersResult:
        """Whether rclpy ``Parameter`` changes are allowed by the declarations, with a reason."""
        for param in parameters:
            spec = self._index.get(param.name)
            if spec is None:
                continue
            if spec.read_only:
                return SetParametersResult(successful=False, reason=f'{param.name} is read-only (fixed at start-up)')
            problem = spec.problem(param.value)
            if problem:
                return SetParametersResult(successful=False, reason=f'{param.name}: {problem}')
        return SetParametersResult(successful=True)

    def check_values(self, values: dict[str, Any]) -> None:
        """Raise :class:`ParameterSpecError` for the first value its declaration does not allow."""
        for name, value in values.items():
            spec = self._index.get(name)
            problem = spec.problem(value) if spec is not None else None
            if problem:
                raise ParameterSpecError(f'parameter {name}: {problem}')

    # ------------------------------------------------------------------ ROS
    def declare(self, node: Any, on_change: OnChange | None = None) -> dict[str, Any]:
        """Declare every parameter on ``node``; return {name: start-up value}.

        Start-up values that violate a declaration raise :class:`ParameterSpecError`. Run-time
        changes are checked against the declarations first; ``on_change(parameters)`` is then
        called with the rclpy ``Parameter`` list and may refuse (return a reason string or an
        unsuccessful ``SetParametersResult``) or apply the change (return None or success).
        """
        # rclpy keeps the overrides (-p, --params-file) in a private dict and rejects an int for a
        # double at declaration; convert them there, before declaring.
        from rclpy.parameter import Parameter

        overrides = getattr(node, '_parameter_overrides', {})
        for spec in self.parameters:
            override = overrides.get(spec.name)
            if override is not None:
                coerced = spec.coerce(override.value)
                if coerced is not override.value:
                    overrides[spec.name] = Parameter(spec.name, value=coerced)
        values: dict[str, Any] = {}
        for spec in self.parameters:
            default = spec.default
            declared = node.declare_parameter(spec.name, default, spec.descriptor())
            value = declared.value
            is_sequence = isinstance(value, (list, tuple)) or type(value).__name__ == 'array'
            values[spec.name] = list(value) if is_sequence else value
        self.check_values(values)

        def coerce(parameters: list) -> list:
            out = []
            for param in parameters:
                spec = self._index.get(param.name)
                if spec is not None:
                    coerced = spec.coerce(param.value)
                    if coerced is not param.value:
                        param = Parameter(param.name, value=coerced)
                out.append(param)
            return out

        def validate(parameters: list) -> SetParametersResult:
            result = self.check(parameters)
            if not result.successful or on_change is None:
                return result
            answer = on_change(parameters)
            if answer is None:
                return SetParametersResult(successful=True)
            if isinstance(answer, str):
                return SetParametersResult(successful=False, reason=answer)
            return answer

        node.add_pre_set_parameters_callback(coerce)
        node.add_on_set_parameters_callback(validate)
        return values

    # ------------------------------------------------------------------ --help
    def help_text(self, prog: str | None = None) -> str:
        """The ``--help`` page: usage, description, parameters and endpoints."""
        prog = prog or self.executable
        lines = [
            f'usage: {prog} [-h] [--ros-args [-r FROM:=TO] [-p NAME:=VALUE] [--params-file FILE] ...]',
            '',
            f'{self.description}',
            '',
            f'ROS 2 node "{self.node_name}". Without --help it starts the node; stop it with Ctrl-C.',
            '',
            'parameters (-p NAME:=VALUE, --params-file FILE; ros2 param set at run time unless read-only):',
        ]
        for spec in self.parameters:
            default = _format_value(spec.default)
            flags = [spec.type_name, f'default {default}']
            if spec.constraints():
                flags.append(spec.constraints())
            if spec.unit:
                flags.append(spec.unit)
            if spec.read_only:
                flags.append('read-only')
            lines.append(f'  {spec.name}  ({", ".join(flags)})')
            lines.append(f'      {spec.description}')
        if self.topics:
            from robot_common.qos import describe

            titles = {
                'pub': 'publishes',
                'sub': 'subscribes',
                'service': 'services offered',
                'client': 'services called',
                'action': 'actions offered',
                'action_client': 'actions called',
            }
            for direction, title in titles.items():
                endpoints = [t for t in self.topics if t.direction == direction]
                if not endpoints:
                    continue
                lines += ['', f'{title}:']
                for t in endpoints:
                    qos = f'  [{describe(t.qos_name)}]' if direction in ('pub', 'sub') else ''
                    lines.append(f'  {t.name}  {t.type}{qos}')
                    if t.description:
                        lines.append(f'      {t.description}')
        if self.notes:
            lines += ['', self.notes]
        lines += ['', 'exit status: 0 stopped (SIGINT/SIGTERM), 1 run-time error, 2 usage or configuration error']
        return '\n'.join(lines) + '\n'


def _format_value(value: Any) -> str:
    if isinstance(value, str):
        return repr(value)
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, list):
        return '[' + ', '.join(_format_value(v) for v in value) + ']'
    if isinstance(value, float):
        return f'{value:g}' if abs(value) < 1e6 or not value.is_integer() else str(int(value))
    return str(value)


def wants_help(args: Sequence[str]) -> bool:
    """True if ``-h``/``--help`` is on the command line outside a ``--ros-args`` section."""
    inside = False
    for token in list(args)[1:]:
        if token == '--ros-args':
            inside = True
        elif token == '--' and inside:
            inside = False
        elif not inside and token in ('-h', '--help'):
            return True
    return False


def interface_class(type_name: str) -> Any:
    """The Python class of an interface type name (``sensor_msgs/msg/Range``); raises ValueError."""
    import importlib

    parts = type_name.split('/')
    if len(parts) != 3 or parts[1] not in ('msg', 'srv', 'action'):
        raise ValueError(f'interface type {type_name!r} is not package/(msg|srv|action)/Name')
    try:
        return getattr(importlib.import_module(f'{parts[0]}.{parts[1]}'), parts[2])
    except (ImportError, AttributeError):
        raise ValueError(f'unknown interface type {type_name!r}') from None


def create_endpoints(
    node: Any, endpoints: Iterable[TopicSpec], handlers: dict[str, Callable] | None = None
) -> dict[str, Any]:
    """Create ``endpoints`` (an interface table) on ``node``: publishers, subscriptions, services.

    The callback of a subscription ``name`` is ``handlers[name]``, else the node's method
    ``_on_<name>``; of a service, ``handlers[name]`` else ``_srv_<name>``. QoS comes from the
    table's profile names (:mod:`robot_common.qos`). Returns {name: publisher} of the publishers;
    raises AttributeError naming a missing callback. Action endpoints are left to the node.
    """
    handlers = handlers or {}

    def callback(endpoint: TopicSpec, prefix: str) -> Callable:
        if endpoint.name in handlers:
            return handlers[endpoint.name]
        method = prefix + endpoint.name.strip('/').replace('/', '_')
        if not hasattr(node, method):
            raise AttributeError(f'{type(node).__name__} has no {method} for the {endpoint.direction} {endpoint.name}')
        return getattr(node, method)

    from robot_common.qos import profile

    publishers: dict[str, Any] = {}
    for endpoint in endpoints:
        if endpoint.direction == 'pub':
            publishers[endpoint.name] = node.create_publisher(
                interface_class(endpoint.type), endpoint.name, profile(endpoint.qos_name)
            )
        elif endpoint.direction == 'sub':
            node.create_subscription(
                interface_class(endpoint.type), endpoint.name, callback(endpoint, '_on_'), profile(endpoint.qos_name)
            )
        elif endpoint.direction == 'service':
            node.create_service(interface_class(endpoint.type), endpoint.name, callback(endpoint, '_srv_'))
    return publishers


# ---------------------------------------------------------------------------- declarations as data

TYPES = ('bool', 'int', 'double', 'string', 'bool[]', 'int[]', 'double[]', 'string[]')
NODE_KEYS = ('executable', 'node_name', 'description', 'notes', 'parameters', 'topics')
TABLE_KEYS = ('description', 'notes', 'parameters', 'topics', 'frames')
PARAMETER_KEYS = ('type', 'default_value', 'description', 'read_only', 'validation', 'unit', 'finite')
TOPIC_KEYS = ('name', 'type', 'direction', 'qos', 'description')
# generate_parameter_library's validators that our ParamSpec expresses: (low, high) bounds of a
# number, of every element of an array, and the allowed values of a scalar.
SCALAR_BOUNDS = {'bounds<>': 2, 'gt_eq<>': 1, 'lt_eq<>': 1}
ELEMENT_BOUNDS = {'element_bounds<>': 2, 'lower_element_bounds<>': 1, 'upper_element_bounds<>': 1}
SPEC_DIRECTORY = 'node_specs'


@dataclass(frozen=True)
class SpecTable:
    """Parameters, endpoints and frame ids that several nodes share (a pair's one table)."""

    description: str = ''
    parameters: tuple[ParamSpec, ...] = ()
    topics: tuple[TopicSpec, ...] = ()
    frames: dict[str, str] = field(default_factory=dict)
    notes: str = ''

    def __getitem__(self, name: str) -> ParamSpec:
        for spec in self.parameters:
            if spec.name == name:
                return spec
        raise KeyError(name)


def _fail(source: str, key: str, problem: str) -> ParameterSpecError:
    return ParameterSpecError(f'{source}: {key}: {problem}')


def _check_keys(source: str, where: str, entry: Any, allowed: Sequence[str], required: Sequence[str] = ()) -> dict:
    if not isinstance(entry, dict):
        raise _fail(source, where or 'top level', f'expected a mapping, got {type(entry).__name__}')
    for key in entry:
        if key not in allowed:
            raise _fail(source, f'{where}.{key}' if where else str(key), f'unknown key (allowed: {", ".join(allowed)})')
    for key in required:
        if key not in entry:
            raise _fail(source, f'{where}.{key}' if where else key, 'missing')
    return entry


def _text(source: str, key: str, value: Any) -> str:
    if not isinstance(value, str):
        raise _fail(source, key, f'expected a string, got {value!r}')
    return value


def _flag(source: str, key: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise _fail(source, key, f'expected true or false, got {value!r}')
    return value


def _number_list(source: str, key: str, value: Any, length: int) -> list[float]:
    numeric = isinstance(value, list) and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
    if not numeric or len(value) != length:
        shape = '[low, high]' if length == 2 else '[limit]'
        raise _fail(source, key, f'expected a list {shape} of numbers, got {value!r}')
    if length == 2 and not value[0] <= value[1]:
        raise _fail(source, key, f'low {value[0]!r} is above high {value[1]!r}')
    return value


def _parameter_from_data(source: str, name: Any, entry: Any) -> ParamSpec:
    """One ``parameters:`` entry as a :class:`ParamSpec`; raises ParameterSpecError naming the key."""
    key = f'parameters.{name}'
    if not isinstance(name, str) or not name:
        raise _fail(source, key, 'a parameter name must be a non-empty string')
    _check_keys(source, key, entry, PARAMETER_KEYS, ('type', 'default_value', 'description'))
    kind = entry['type']
    if kind not in TYPES:
        raise _fail(source, f'{key}.type', f'{kind!r} is not one of {", ".join(TYPES)}')
    default = entry['default_value']
    if kind == 'double' and type(default) is int:
        default = float(default)  # a YAML 1 for a double, as -p actuator_delay:=1
    elif kind == 'double[]' and isinstance(default, list) and all(type(v) in (int, float) for v in default):
        default = [float(v) for v in default]
    try:
        actual = type_of(default)
    except TypeError as exc:
        raise _fail(source, f'{key}.default_value', str(exc)) from None
    if actual != kind:
        raise _fail(source, f'{key}.default_value', f'{default!r} is a {actual}, not a {kind}')
    low = high = None
    choices: tuple = ()
    validation = _check_keys(
        source, f'{key}.validation', entry.get('validation', {}), (*SCALAR_BOUNDS, *ELEMENT_BOUNDS, 'one_of<>')
    )
    for rule, value in validation.items():
        here = f'{key}.validation.{rule}'
        if rule == 'one_of<>':
            if not (isinstance(value, list) and len(value) == 1 and isinstance(value[0], list) and value[0]):
                raise _fail(source, here, f'expected [[choice, ...]], got {value!r}')
            choices = tuple(value[0])
            continue
        is_array = kind.endswith('[]')
        if is_array != (rule in ELEMENT_BOUNDS):
            wanted = ', '.join(ELEMENT_BOUNDS if is_array else SCALAR_BOUNDS)
            raise _fail(source, here, f'a {kind} parameter takes {wanted}')
        limits = _number_list(source, here, value, {**SCALAR_BOUNDS, **ELEMENT_BOUNDS}[rule])
        if rule in ('bounds<>', 'element_bounds<>'):
            low, high = limits
        elif rule in ('gt_eq<>', 'lower_element_bounds<>'):
            low = limits[0]
        else:
            high = limits[0]
    try:
        return ParamSpec(
            name,
            default,
            _text(source, f'{key}.description', entry['description']),
            low=low,
            high=high,
            choices=choices,
            read_only=_flag(source, f'{key}.read_only', entry.get('read_only', False)),
            unit=_text(source, f'{key}.unit', entry.get('unit', '')),
            finite=_flag(source, f'{key}.finite', entry.get('finite', True)),
        )
    except (TypeError, ValueError) as exc:
        if isinstance(exc, ParameterSpecError):
            raise
        raise _fail(source, key, str(exc).removeprefix(f'{name}: ')) from None


def _topic_from_data(source: str, index: int, entry: Any) -> TopicSpec:
    key = f'topics[{index}]'
    _check_keys(source, key, entry, TOPIC_KEYS, ('name', 'type', 'direction'))
    fields_ = {k: _text(source, f'{key}.{k}', v) for k, v in entry.items()}
    try:
        return TopicSpec(**fields_)
    except (KeyError, ValueError) as exc:
        problem = str(exc.args[0] if exc.args else exc).removeprefix(f'{fields_["name"]}: ')
        raise _fail(source, f'{key} ({fields_["name"]})', problem) from None


def _read_yaml(path: str | Path) -> tuple[str, Any]:
    import yaml

    source = str(path)
    try:
        text = Path(path).read_text(encoding='utf-8')
    except OSError as exc:
        raise ParameterSpecError(f'{source}: cannot read the spec file: {exc.strerror or exc}') from None
    try:
        return source, yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ParameterSpecError(f'{source}: not valid YAML: {str(exc).splitlines()[0]}') from None


def _tables_from_data(source: str, data: dict) -> tuple[tuple[ParamSpec, ...], tuple[TopicSpec, ...]]:
    entries = data.get('parameters') or {}
    if not isinstance(entries, dict):
        raise _fail(source, 'parameters', 'expected a mapping name -> {type, default_value, description, ...}')
    topics = data.get('topics') or []
    if not isinstance(topics, list):
        raise _fail(source, 'topics', 'expected a list of {name, type, direction, qos, description}')
    parameters = tuple(_parameter_from_data(source, name, entry) for name, entry in entries.items())
    return parameters, tuple(_topic_from_data(source, i, entry) for i, entry in enumerate(topics))


def node_spec_from_yaml(path: str | Path) -> NodeSpec:
    """The :class:`NodeSpec` declared by the YAML file ``path`` (schema: robot_common/README.md).

    Raises :class:`ParameterSpecError` (one line naming the file and the key) for an unreadable
    file, an unknown key, a type that does not match its default, bad bounds or choices.
    """
    source, data = _read_yaml(path)
    _check_keys(source, '', data, NODE_KEYS, ('executable', 'node_name', 'description'))
    parameters, topics = _tables_from_data(source, data)
    head = {key: _text(source, key, data.get(key, '')) for key in ('executable', 'node_name', 'description', 'notes')}
    try:
        return NodeSpec(**head, parameters=parameters, topics=topics)
    except ValueError as exc:
        raise _fail(source, 'parameters', str(exc)) from None


def spec_table_from_yaml(path: str | Path) -> SpecTable:
    """The :class:`SpecTable` (shared parameters, topics, ``frames:`` topic → frame id) of ``path``.

    Raises :class:`ParameterSpecError` as :func:`node_spec_from_yaml` does.
    """
    source, data = _read_yaml(path)
    _check_keys(source, '', data, TABLE_KEYS)
    parameters, topics = _tables_from_data(source, data)
    frames = _check_keys(source, 'frames', data.get('frames') or {}, tuple(t.name for t in topics))
    return SpecTable(
        description=_text(source, 'description', data.get('description', '')),
        parameters=parameters,
        topics=topics,
        frames={name: _text(source, f'frames.{name}', frame) for name, frame in frames.items()},
        notes=_text(source, 'notes', data.get('notes', '')),
    )


def spec_path(package: str, name: str) -> Path:
    """``<share of package>/node_specs/<name>.yaml``, else the source tree's ``<package>/node_specs/``.

    The share directory comes from the ament index (installed package); the source tree is found
    from the Python package's location (a checkout without ``colcon build``).
    """
    try:
        from ament_index_python.packages import get_package_share_directory

        installed = Path(get_package_share_directory(package)) / SPEC_DIRECTORY / f'{name}.yaml'
        if installed.is_file():
            return installed
    except Exception:  # not installed / no ament index: use the source tree
        pass
    import importlib.util

    found = importlib.util.find_spec(package)
    origin = found.origin if found is not None else None
    if origin is None:
        raise ParameterSpecError(f'{package}/{SPEC_DIRECTORY}/{name}.yaml: package {package} not found')
    return Path(origin).resolve().parents[1] / SPEC_DIRECTORY / f'{name}.yaml'


def load_node_spec(package: str, name: str) -> NodeSpec:
    """The NodeSpec of executable ``name`` of ``package`` (its ``node_specs/<name>.yaml``).

    Raises :class:`ParameterSpecError` (one line) for a missing or invalid file.
    """
    return node_spec_from_yaml(spec_path(package, name))


def load_spec_table(package: str, name: str) -> SpecTable:
    """The shared table ``node_specs/<name>.yaml`` of ``package``; raises ParameterSpecError."""
    return spec_table_from_yaml(spec_path(package, name))

"""The tags and attributes of ROS 2 Jazzy's YAML launch frontend (``launch_yaml``), as a table.

A shipped launch file must load unchanged in stock ``ros2 launch``, whose YAML parser refuses an
unknown key (``assert_entity_completely_parsed``) and type-checks without coercion: a string
attribute given a YAML number is an error, a float attribute takes a float or a string (which may
hold substitutions). This table is what :func:`check_entity` enforces; the interpreter of
``./launch`` supports a subset of it (``interpreter.SUPPORTED``).

Sources of the facts: launch ``actions/*.py`` ``parse`` methods, launch_ros ``actions/node.py``,
launch_yaml ``entity.py`` (Jazzy).
"""

from __future__ import annotations

from dataclasses import dataclass, field

#: Attribute kinds: 'str' must be a YAML string; 'bool', 'float', 'int' take that YAML type or a
#: string; 'any' takes any scalar or list (a parameter value); 'children' is a list of sub-entities.
STR, BOOL, FLOAT, INT, ANY, CHILDREN = 'str', 'bool', 'float', 'int', 'any', 'children'

#: ``if`` / ``unless`` are accepted on every action (launch ``action.py``), never on sub-entities.
CONDITIONS = {'if': STR, 'unless': STR}

_EXECUTE = {  # launch actions/execute_process.py: what both `executable` and `node` accept
    'cwd': STR,
    'name': STR,
    'launch-prefix': STR,
    'output': STR,
    'shell': BOOL,
    'emulate_tty': BOOL,
    'respawn': BOOL,
    'respawn_delay': FLOAT,
    'respawn_max_retries': INT,
    'sigterm_timeout': FLOAT,
    'sigkill_timeout': FLOAT,
    'on_exit': STR,
    'env': CHILDREN,
}


@dataclass(frozen=True)
class Tag:
    """One entity kind: its attributes (name → kind), the required ones, and its sub-entities."""

    attributes: dict
    required: frozenset = frozenset()
    #: child key → sub-entity tag name in SUB_ENTITIES (param, remap, env, ...)
    sub_entities: dict = field(default_factory=dict)
    #: True when the entity's children are actions (group, timer): a YAML list, or `children:`.
    has_actions: bool = False
    #: The tag is exposed by Jazzy but its attributes are not tabulated here; a file that uses it is
    #: refused by the strict reader rather than half-checked.
    untabulated: bool = False


ACTIONS: dict[str, Tag] = {
    'arg': Tag(
        {'name': STR, 'default': STR, 'description': STR, 'choice': CHILDREN}, frozenset({'name'}), {'choice': 'choice'}
    ),
    'let': Tag({'name': STR, 'value': STR}, frozenset({'name', 'value'})),
    'node': Tag(
        {
            **_EXECUTE,
            'pkg': STR,
            'exec': STR,
            'name': STR,
            'namespace': STR,
            'exec_name': STR,
            'args': STR,
            'ros_args': STR,
            'param': CHILDREN,
            'remap': CHILDREN,
        },
        frozenset({'exec'}),
        {'param': 'param', 'remap': 'remap', 'env': 'env'},
    ),
    'executable': Tag({**_EXECUTE, 'cmd': STR}, frozenset({'cmd'}), {'env': 'env'}),
    'include': Tag({'file': STR, 'arg': CHILDREN}, frozenset({'file'}), {'arg': 'include_arg'}),
    'group': Tag(
        {'scoped': BOOL, 'forwarding': BOOL, 'keep': CHILDREN, 'children': CHILDREN},
        sub_entities={'keep': 'keep'},
        has_actions=True,
    ),
    'push-ros-namespace': Tag({'namespace': STR}, frozenset({'namespace'})),
    'push_ros_namespace': Tag({'namespace': STR}, frozenset({'namespace'})),
    'set_remap': Tag({'from': STR, 'to': STR}, frozenset({'from', 'to'})),
    'set_parameter': Tag({'name': STR, 'value': ANY}, frozenset({'name', 'value'})),
    'set_parameters_from_file': Tag({'filename': STR}, frozenset({'filename'})),
    'set_use_sim_time': Tag({'value': BOOL}, frozenset({'value'})),
    'set_env': Tag({'name': STR, 'value': STR}, frozenset({'name', 'value'})),
    'unset_env': Tag({'name': STR}, frozenset({'name'})),
    'append_env': Tag({'name': STR, 'value': STR, 'prepend': BOOL, 'separator': STR}, frozenset({'name', 'value'})),
    'reset_env': Tag({}),
    'timer': Tag(
        {'period': FLOAT, 'cancel_on_shutdown': BOOL, 'children': CHILDREN}, frozenset({'period'}), has_actions=True
    ),
    'log': Tag({'message': STR}, frozenset({'message'})),
    **{
        name: Tag({}, untabulated=True)
        for name in ('shutdown', 'reset', 'node_container', 'load_composable_node', 'ros_timer', 'set_ros_log_dir')
    },
}

SUB_ENTITIES: dict[str, Tag] = {
    'choice': Tag({'value': STR}, frozenset({'value'})),
    # name + value (optional type) | name + nested params | from (+ allow_substs)
    'param': Tag(
        {'name': STR, 'value': ANY, 'type': STR, 'from': STR, 'allow_substs': BOOL, 'param': CHILDREN},
        sub_entities={'param': 'param'},
    ),
    'remap': Tag({'from': STR, 'to': STR}, frozenset({'from', 'to'})),
    'env': Tag({'name': STR, 'value': STR}, frozenset({'name', 'value'})),
    'include_arg': Tag({'name': STR, 'value': STR}, frozenset({'name', 'value'})),
    'keep': Tag({'name': STR, 'value': STR}, frozenset({'name'})),
}

#: launch frontend type_utils: the values of a param's ``type``.
PARAM_TYPES = ('str', 'bool', 'float', 'int', 'list_of_str', 'list_of_bool', 'list_of_float', 'list_of_int', 'yaml')

#: Every substitution Jazzy's frontend exposes, with its (min, max) argument count.
SUBSTITUTIONS: dict[str, tuple[int, int]] = {
    'var': (1, 2),
    'env': (1, 2),
    'find-pkg-share': (1, 1),
    'find-pkg-prefix': (1, 1),
    'exec-in-pkg': (2, 2),
    'eval': (1, 2),
    'anon': (1, 1),
    'dirname': (0, 0),
    'filename': (0, 0),
    'command': (1, 2),
    'file-content': (1, 1),
    'find-exec': (1, 1),
    'not': (1, 1),
    'and': (2, 2),
    'or': (2, 2),
    'any': (1, 99),
    'all': (1, 99),
    'equals': (2, 2),
    'not-equals': (2, 2),
    'if': (2, 3),
    'param': (1, 2),
    'log_dir': (0, 0),
    'launch_log_dir': (0, 0),
}

#: launch logging: the values of ``output``.
OUTPUTS = ('screen', 'log', 'both', 'own_log', 'full')


def kind_ok(kind: str, value: object) -> bool:
    """Whether a YAML value is acceptable for an attribute of ``kind`` (launch_yaml get_attr: a type
    check without coercion; a string is accepted wherever a substitution may stand)."""
    if kind == STR:
        return isinstance(value, str)
    if kind == BOOL:
        return isinstance(value, (bool, str))
    if kind == FLOAT:
        return isinstance(value, (float, str)) and not isinstance(value, bool)
    if kind == INT:
        return isinstance(value, (int, str)) and not isinstance(value, bool)
    if kind == ANY:
        return value is not None and not isinstance(value, dict)
    return isinstance(value, list)

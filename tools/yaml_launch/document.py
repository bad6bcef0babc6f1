"""Reading a YAML launch file into entities that remember their line, checked against the schema.

:func:`read_file` is the strict reader: every tag and attribute must be one that Jazzy's
``launch_yaml`` accepts (:mod:`.schema`), with a YAML type it accepts, and the document must have
the one shape that parser loads (a mapping with the single key ``launch`` holding a list of
one-key mappings). Anything else raises :class:`LaunchError` naming the file and line.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import yaml

from . import schema


class LaunchError(Exception):
    """A launch file or command line the interpreter refuses; ``str()`` is the one line to print."""

    def __init__(self, path: str | Path | None, line: int | None, message: str):
        where = f'{path}:{line}: ' if path and line else f'{path}: ' if path else ''
        super().__init__(f'{where}{message}')
        self.path, self.line, self.message = path, line, message


@dataclass
class Entity:
    """One tag of a launch file (an action such as ``node``, or a sub-entity such as ``param``)."""

    tag: str
    path: Path
    line: int
    attrs: dict = field(default_factory=dict)  # attribute → YAML value (children excluded)
    attr_lines: dict = field(default_factory=dict)  # attribute → line
    subs: dict = field(default_factory=dict)  # child key → [Entity] (param, remap, env, arg, ...)
    children: list = field(default_factory=list)  # actions (group, timer)

    def error(self, message: str, attr: str | None = None) -> LaunchError:
        return LaunchError(self.path, self.attr_lines.get(attr, self.line), message)


class _Mapping(dict):
    line = 0
    key_lines: dict


class _Sequence(list):
    line = 0
    item_lines: list


def _convert(loader: yaml.SafeLoader, node: yaml.Node, path: Path):
    """The Python value of a composed YAML node, mappings and lists annotated with lines."""
    line = node.start_mark.line + 1
    if isinstance(node, yaml.MappingNode):
        out = _Mapping()
        out.line, out.key_lines = line, {}
        for key_node, value_node in node.value:
            key = loader.construct_object(key_node)
            if not isinstance(key, str):
                raise LaunchError(path, key_node.start_mark.line + 1, f'key {key!r} is not a string')
            if key in out:
                raise LaunchError(path, key_node.start_mark.line + 1, f'duplicate key {key!r}')
            out[key] = _convert(loader, value_node, path)
            out.key_lines[key] = key_node.start_mark.line + 1
        return out
    if isinstance(node, yaml.SequenceNode):
        seq = _Sequence(_convert(loader, item, path) for item in node.value)
        seq.line, seq.item_lines = line, [item.start_mark.line + 1 for item in node.value]
        return seq
    return loader.construct_object(node)


def load_yaml(path: Path):
    """The annotated YAML document of ``path``; raises LaunchError on unreadable or malformed YAML."""
    try:
        text = path.read_text(encoding='utf-8')
    except (OSError, UnicodeDecodeError) as exc:
        raise LaunchError(path, None, f'cannot read the launch file: {exc}') from None
    loader = yaml.SafeLoader(text)
    try:
        node = loader.get_single_node()
        return None if node is None else _convert(loader, node, path)
    except yaml.YAMLError as exc:
        mark = getattr(exc, 'problem_mark', None)
        problem = getattr(exc, 'problem', None) or str(exc)
        raise LaunchError(path, mark.line + 1 if mark else None, f'invalid YAML: {problem}') from None
    finally:
        loader.dispose()


def read_file(path: str | Path) -> list[Entity]:
    """The top-level actions of a YAML launch file, every entity checked against the Jazzy schema.

    Raises LaunchError (file and line) for a wrong root, an unknown tag or attribute, a missing
    required attribute or a value of a type launch_yaml refuses.
    """
    path = Path(path)
    doc = load_yaml(path)
    if not isinstance(doc, _Mapping) or list(doc) != ['launch']:
        line = doc.line if isinstance(doc, (_Mapping, _Sequence)) else 1
        raise LaunchError(path, line, "expected a mapping with the single root key 'launch'")
    actions = doc['launch']
    if actions is None:
        return []
    if not isinstance(actions, _Sequence):
        raise LaunchError(path, doc.key_lines['launch'], "'launch' must hold a list of actions")
    return _actions(actions, path)


def _actions(items: _Sequence, path: Path) -> list[Entity]:
    out = []
    for item, line in zip(items, items.item_lines):
        if not isinstance(item, _Mapping) or len(item) != 1:
            raise LaunchError(
                path,
                line,
                'each action must be a mapping with exactly one key, the tag '
                '(for example "- node: {pkg: ..., exec: ...}")',
            )
        ((tag, body),) = item.items()
        out.append(_action(tag, body, path, item.key_lines[tag]))
    return out


def _action(tag: str, body, path: Path, line: int) -> Entity:
    spec = schema.ACTIONS.get(tag)
    if spec is None:
        raise LaunchError(
            path, line, f"unknown tag '{tag}' (Jazzy's YAML launch actions: {', '.join(sorted(schema.ACTIONS))})"
        )
    if spec.untabulated:
        raise LaunchError(path, line, f"tag '{tag}' is not covered by this schema (nor run by ./launch)")
    entity = Entity(tag, path, line)
    if isinstance(body, _Sequence) and spec.has_actions:
        entity.children = _actions(body, path)
        return entity
    if body is None:
        body = _Mapping()
        body.line, body.key_lines = line, {}
    if not isinstance(body, _Mapping):
        raise LaunchError(
            path, line, f"'{tag}' takes a mapping of attributes" + (' or a list of actions' if spec.has_actions else '')
        )
    _fill(entity, spec, body, {**spec.attributes, **schema.CONDITIONS})
    if 'children' in body:
        entity.children = _actions(body['children'], path)
    if 'if' in entity.attrs and 'unless' in entity.attrs:
        raise entity.error("'if' and 'unless' cannot both be given", 'unless')
    return entity


def _fill(entity: Entity, spec: schema.Tag, body: _Mapping, allowed: dict) -> None:
    for key, value in body.items():
        line = body.key_lines[key]
        kind = allowed.get(key)
        if kind is None:
            raise LaunchError(
                entity.path,
                line,
                f"unknown attribute '{key}' of '{entity.tag}' (allowed: {', '.join(sorted(allowed))})",
            )
        if not schema.kind_ok(kind, value):
            expected = {'children': 'a list'}.get(kind, f"'{kind}'")
            raise LaunchError(
                entity.path,
                line,
                f"attribute '{key}' of '{entity.tag}' expects {expected}, got "
                f"{type(value).__name__} {value!r}" + (' (quote it)' if kind == 'str' else ''),
            )
        entity.attr_lines[key] = line
        if kind != schema.CHILDREN:
            entity.attrs[key] = value
        elif key in spec.sub_entities:
            entity.subs[key] = [
                _sub(spec.sub_entities[key], item, entity.path, item_line)
                for item, item_line in zip(value, value.item_lines)
            ]
    missing = spec.required - set(body)
    if missing:
        raise entity.error(f"'{entity.tag}' needs the attribute(s) {', '.join(sorted(missing))}")


def _sub(tag: str, body, path: Path, line: int) -> Entity:
    spec = schema.SUB_ENTITIES[tag]
    shown = 'arg' if tag == 'include_arg' else tag
    if not isinstance(body, _Mapping):
        raise LaunchError(path, line, f"each '{shown}' entry must be a mapping of attributes")
    entity = Entity(shown, path, line)
    _fill(entity, spec, body, spec.attributes)
    if tag == 'param':
        has = set(entity.attrs) | set(entity.subs)
        if 'from' in has and has & {'name', 'value', 'type', 'param'}:
            raise entity.error("a 'param' takes either 'from' (a parameter file) or 'name' with 'value'")
        if 'from' not in has and ('name' not in has or len(has & {'value', 'param'}) != 1):
            raise entity.error("a 'param' needs 'name' and exactly one of 'value' or nested 'param'")
        if 'type' in entity.attrs and entity.attrs['type'] not in schema.PARAM_TYPES:
            raise entity.error(
                f"unknown parameter type {entity.attrs['type']!r} (one of {', '.join(schema.PARAM_TYPES)})", 'type'
            )
    return entity

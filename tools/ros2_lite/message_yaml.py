"""Message <-> YAML conversion with ros2cli's conventions, from the generated classes' own
introspection (``get_fields_and_field_types`` and ``SLOT_TYPES``), since rosidl_runtime_py is not on
PyPI.

* input (``topic pub``, ``service call``, ``action send_goal``): a YAML mapping, usually flow
  style (``'{linear: {z: 0.5}}'``); missing fields keep their defaults;
* output (``topic echo``, responses): the block YAML layout of ``ros2 topic echo`` (fields in
  declaration order, arrays as block lists, bytes as one-character strings, strings and arrays
  longer than the truncate length cut with ``...``).
"""

from __future__ import annotations

import array
import importlib
import sys
from typing import Any

import numpy
import yaml
from rosidl_parser import definition as idl

FLOAT_TYPES = {'float', 'double', 'long double'}
INT_TYPES = {'char', 'int8', 'uint8', 'int16', 'uint16', 'int32', 'uint32', 'int64', 'uint64'}
DEFAULT_TRUNCATE_LENGTH = 128


class MessageYamlError(ValueError):
    """A type name, YAML text or field value that cannot be turned into a message."""


def split_type_name(type_name: str, kind: str) -> tuple[str, str]:
    """``pkg/msg/Name`` or ``pkg/Name`` → (pkg, Name); raises MessageYamlError for other forms."""
    parts = type_name.strip('/').split('/')
    if len(parts) == 2 and all(parts):
        return parts[0], parts[1]
    if len(parts) == 3 and all(parts) and parts[1] == kind:
        return parts[0], parts[2]
    raise MessageYamlError(f"the passed {kind} type '{type_name}' is invalid (expected pkg/{kind}/Name)")


def get_interface(type_name: str, kind: str = 'msg'):
    """The generated Python class of ``type_name`` (kind msg, srv or action); raises MessageYamlError."""
    package, name = split_type_name(type_name, kind)
    try:
        module = importlib.import_module(f'{package}.{kind}')
    except ImportError:
        raise MessageYamlError(
            f"the passed {kind} type '{type_name}' is invalid "
            f"(no interface package '{package}' with {kind} definitions)"
        ) from None
    try:
        return getattr(module, name)
    except AttributeError:
        raise MessageYamlError(
            f"the passed {kind} type '{type_name}' is invalid ('{package}' has no {kind} '{name}')"
        ) from None


def type_name_of(msg_or_class) -> str:
    """``pkg/msg/Name`` of a message instance or class."""
    cls = msg_or_class if isinstance(msg_or_class, type) else type(msg_or_class)
    package, kind = cls.__module__.split('.')[:2]
    return f'{package}/{kind}/{cls.__name__}'


def parse_yaml_mapping(text: str) -> dict:
    """The YAML text of pub/call/send_goal as a mapping; '' means all defaults."""
    try:
        values = yaml.safe_load(text) if text.strip() else {}
    except yaml.YAMLError as exc:
        problem = getattr(exc, 'problem', None) or str(exc).splitlines()[0]
        raise MessageYamlError(f'malformed YAML {text!r}: {problem}') from None
    if values is None:
        values = {}
    if not isinstance(values, dict):
        raise MessageYamlError('the passed value needs to be a dictionary in YAML format')
    return values


def _slot_types(msg) -> dict[str, Any]:
    return {slot.lstrip('_'): slot_type for slot, slot_type in zip(msg.__slots__, msg.SLOT_TYPES)}


def _nested_class(slot_type: idl.NamespacedType):
    module = importlib.import_module('.'.join(slot_type.namespaces))
    return getattr(module, slot_type.name)


def _convert_basic(typename: str, value, where: str):
    if typename in FLOAT_TYPES:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise MessageYamlError(f'{where}: expected a number for {typename}, got {value!r}')
        return float(value)
    if typename in INT_TYPES:
        if isinstance(value, bool) or not isinstance(value, int):
            raise MessageYamlError(f'{where}: expected an integer for {typename}, got {value!r}')
        return value
    if typename == 'boolean':
        if not isinstance(value, bool):
            raise MessageYamlError(f'{where}: expected true or false, got {value!r}')
        return value
    if typename == 'octet':
        if isinstance(value, int) and not isinstance(value, bool) and 0 <= value < 256:
            return bytes([value])
        if isinstance(value, (bytes, str)) and len(value) == 1:
            return value.encode('latin-1') if isinstance(value, str) else value
        raise MessageYamlError(f'{where}: expected a byte (0..255), got {value!r}')
    return value


def _convert(slot_type, value, where: str):
    if isinstance(slot_type, idl.AbstractNestedType):
        if not isinstance(value, (list, tuple)):
            raise MessageYamlError(f'{where}: expected a list, got {value!r}')
        return [_convert(slot_type.value_type, item, f'{where}[{i}]') for i, item in enumerate(value)]
    if isinstance(slot_type, idl.NamespacedType):
        nested = _nested_class(slot_type)()
        if not isinstance(value, dict):
            raise MessageYamlError(f'{where}: expected a mapping for {type_name_of(nested)}, got {value!r}')
        set_message_fields(nested, value, where)
        return nested
    if isinstance(slot_type, idl.AbstractGenericString):
        if isinstance(value, (dict, list)):
            raise MessageYamlError(f'{where}: expected a string, got {value!r}')
        return value if isinstance(value, str) else str(value)
    return _convert_basic(slot_type.typename, value, where)


def set_message_fields(msg, values: dict, where: str = '') -> None:
    """Set the fields of ``msg`` named in ``values`` (nested mappings for nested messages, lists for
    arrays); raises MessageYamlError naming the field for an unknown field or a wrong value."""
    slots = _slot_types(msg)
    for key, value in values.items():
        path = f'{where}.{key}' if where else str(key)
        if key not in slots:
            raise MessageYamlError(f"{type_name_of(msg)} has no field '{path}' (fields: {', '.join(slots) or 'none'})")
        converted = _convert(slots[key], value, path)
        try:
            setattr(msg, key, converted)
        except (AssertionError, ValueError, TypeError) as exc:
            detail = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise MessageYamlError(f'{path}: invalid value {value!r} ({detail})') from None


def message_from_yaml(msg_class, text: str):
    """A new ``msg_class`` instance with the fields given in the YAML mapping ``text``."""
    msg = msg_class()
    set_message_fields(msg, parse_yaml_mapping(text))
    return msg


def convert_value(value, truncate_length: int | None = None):
    """A field value as plain Python data for YAML: messages become dicts, arrays lists, bytes
    one-character strings, numpy scalars Python numbers (rosidl_runtime_py's conventions)."""
    if isinstance(value, bytes):
        text = ''.join(chr(c) for c in value)
        if truncate_length is not None and len(text) > truncate_length:
            return text[:truncate_length] + '...'
        return text
    if isinstance(value, str):
        if truncate_length is not None and len(value) > truncate_length:
            return value[:truncate_length] + '...'
        return value
    if isinstance(value, (list, tuple, array.array, numpy.ndarray)):
        items = list(value)
        cut = truncate_length is not None and len(items) > truncate_length
        if cut:
            items = items[:truncate_length]
        out = [convert_value(v, truncate_length) for v in items]
        return out + ['...'] if cut else out
    if hasattr(value, 'get_fields_and_field_types'):
        return message_to_dict(value, truncate_length)
    if isinstance(value, numpy.generic):
        return value.item()
    return value


def message_to_dict(msg, truncate_length: int | None = None) -> dict:
    """Fields of ``msg`` in declaration order, converted by :func:`convert_value`."""
    return {name: convert_value(getattr(msg, name), truncate_length) for name in msg.get_fields_and_field_types()}


class _Dumper(yaml.SafeDumper):
    pass


def _represent_float(dumper, value):
    return yaml.SafeDumper.represent_float(dumper, float(value))


_Dumper.add_representer(numpy.floating, _represent_float)


def message_to_yaml(msg, truncate_length: int | None = DEFAULT_TRUNCATE_LENGTH, flow_style: bool = False) -> str:
    """``msg`` as ``ros2 topic echo`` prints it (block YAML, trailing newline, no separator)."""
    data = message_to_dict(msg, truncate_length)
    return yaml.dump(
        data, Dumper=_Dumper, allow_unicode=True, width=sys.maxsize, default_flow_style=flow_style, sort_keys=False
    )


def value_to_text(value, truncate_length: int | None = DEFAULT_TRUNCATE_LENGTH) -> str:
    """A ``--field`` selection as echo prints it: a message in block YAML, anything else as its
    converted value (arrays as a YAML list)."""
    if hasattr(value, 'get_fields_and_field_types'):
        return message_to_yaml(value, truncate_length)
    converted = convert_value(value, truncate_length)
    if isinstance(converted, list):
        return yaml.dump(converted, Dumper=_Dumper, allow_unicode=True, width=sys.maxsize, default_flow_style=False)
    return f'{converted}\n'

"""Parameter services of a remote node (rcl_interfaces) and ros2param's value conventions."""

from __future__ import annotations

import yaml

from ros2_lite.api import DISCOVERY_TIMEOUT_S, VerbError, find_node, wait_for

TYPE_NAMES = {
    0: 'not set',
    1: 'boolean',
    2: 'integer',
    3: 'double',
    4: 'string',
    5: 'byte array',
    6: 'boolean array',
    7: 'integer array',
    8: 'double array',
    9: 'string array',
}


def call(node, node_name: str, service: str, srv_type, request, timeout: float = DISCOVERY_TIMEOUT_S):
    """Call ``<node>/<service>`` (a parameter service); raises VerbError if the node or service is missing."""
    find_node(node, node_name)
    client = node.create_client(srv_type, f'{node_name.rstrip("/")}/{service}')
    if not wait_for(node, client.service_is_ready, timeout):
        raise VerbError(f"node '{node_name}' offers no {service} service (parameter services disabled?)")
    future = client.call_async(request)
    node.executor_for_cli.spin_until_future_complete(future, timeout_sec=timeout)
    if not future.done():
        raise VerbError(f"no response from '{node_name}/{service}' within {timeout} s")
    return future.result()


def parameter_value(value) -> object:
    """The Python value of an rcl_interfaces/ParameterValue (arrays as lists); None if not set."""
    attr = {
        1: 'bool_value',
        2: 'integer_value',
        3: 'double_value',
        4: 'string_value',
        5: 'byte_array_value',
        6: 'bool_array_value',
        7: 'integer_array_value',
        8: 'double_array_value',
        9: 'string_array_value',
    }.get(value.type)
    if attr is None:
        return None
    result = getattr(value, attr)
    return result if value.type <= 4 else [v.item() if hasattr(v, 'item') else v for v in result]


def value_from_text(text: str):
    """A ParameterValue from the command line's text, typed as YAML types it (ros2param's rule:
    ``1`` integer, ``1.0`` double, ``true`` boolean, ``[1.0, 2.0]`` double array, else string)."""
    from rcl_interfaces.msg import ParameterType, ParameterValue

    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError:
        data = text
    value = ParameterValue()
    if isinstance(data, bool):
        value.type, value.bool_value = ParameterType.PARAMETER_BOOL, data
    elif isinstance(data, int):
        value.type, value.integer_value = ParameterType.PARAMETER_INTEGER, data
    elif isinstance(data, float):
        value.type, value.double_value = ParameterType.PARAMETER_DOUBLE, data
    elif isinstance(data, list) and data:
        kinds = {type(v) for v in data}
        if kinds == {bool}:
            value.type, value.bool_array_value = ParameterType.PARAMETER_BOOL_ARRAY, data
        elif kinds == {int}:
            value.type, value.integer_array_value = ParameterType.PARAMETER_INTEGER_ARRAY, data
        elif kinds <= {int, float}:
            value.type, value.double_array_value = ParameterType.PARAMETER_DOUBLE_ARRAY, [float(v) for v in data]
        elif kinds == {str}:
            value.type, value.string_array_value = ParameterType.PARAMETER_STRING_ARRAY, data
        else:
            raise VerbError(f'parameter arrays must hold one type, got {text!r}')
    else:
        value.type, value.string_value = (
            ParameterType.PARAMETER_STRING,
            text if data is None or isinstance(data, (dict, list)) else str(data),
        )
    return value

"""``ros2 param get NODE NAME``: ``<Type> value is: <value>`` as ros2param prints it."""

from __future__ import annotations

from ros2_lite.api import VerbError, cli_node, full_name
from ros2_lite.param.common import call

DESCRIPTION = 'Get parameter'
LABELS = {
    1: ('Boolean value is:', 'bool_value'),
    2: ('Integer value is:', 'integer_value'),
    3: ('Double value is:', 'double_value'),
    4: ('String value is:', 'string_value'),
    5: ('Byte values are:', 'byte_array_value'),
    6: ('Boolean values are:', 'bool_array_value'),
    7: ('Integer values are:', 'integer_array_value'),
    8: ('Double values are:', 'double_array_value'),
    9: ('String values are:', 'string_array_value'),
}


def add_arguments(parser) -> None:
    parser.add_argument('node_name', help='Name of the ROS node')
    parser.add_argument('parameter_name', help='Name of the parameter')
    parser.add_argument('--hide-type', action='store_true', help='Hide the type information')


def main(args) -> int:
    from rcl_interfaces.srv import GetParameters

    target = full_name(args.node_name)
    with cli_node(0.0) as node:
        response = call(
            node, target, 'get_parameters', GetParameters, GetParameters.Request(names=[args.parameter_name])
        )
    if not response.values or response.values[0].type not in LABELS:
        raise VerbError(f"Parameter not set: '{args.parameter_name}' is not declared by '{target}'")
    value = response.values[0]
    label, attr = LABELS[value.type]
    shown = getattr(value, attr)
    print(shown if args.hide_type else f'{label} {shown}')
    return 0

"""``ros2 param set NODE NAME VALUE``: the value typed as YAML types it; ``Set parameter
successful`` or ``Set parameter failed: <reason>`` (exit 1)."""

from __future__ import annotations

from ros2_lite.api import VerbError, cli_node, full_name
from ros2_lite.param.common import call, value_from_text

DESCRIPTION = 'Set parameter'


def add_arguments(parser) -> None:
    parser.add_argument('node_name', help='Name of the ROS node')
    parser.add_argument('parameter_name', help='Name of the parameter')
    parser.add_argument('value', help='Value of the parameter (YAML: 2, 2.0, true, pv_mrac, [1.0, 2.0])')


def main(args) -> int:
    from rcl_interfaces.msg import Parameter
    from rcl_interfaces.srv import SetParameters

    target = full_name(args.node_name)
    parameter = Parameter(name=args.parameter_name, value=value_from_text(args.value))
    with cli_node(0.0) as node:
        response = call(node, target, 'set_parameters', SetParameters, SetParameters.Request(parameters=[parameter]))
    result = response.results[0]
    if not result.successful:
        raise VerbError(f'Set parameter failed: {result.reason}' if result.reason else 'Set parameter failed')
    print('Set parameter successful')
    return 0

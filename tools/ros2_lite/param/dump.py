"""``ros2 param dump NODE``: every parameter as a params file (``<node>: ros__parameters: ...``),
the YAML ``--params-file`` reads back."""

from __future__ import annotations

import yaml

from ros2_lite.api import cli_node, full_name
from ros2_lite.param.common import call, parameter_value

DESCRIPTION = 'Show all of the parameters of a node in a YAML file format'


def add_arguments(parser) -> None:
    parser.add_argument('node_name', help='Name of the ROS node')


def main(args) -> int:
    from rcl_interfaces.srv import GetParameters, ListParameters

    target = full_name(args.node_name)
    with cli_node(0.0) as node:
        names = sorted(
            call(
                node,
                target,
                'list_parameters',
                ListParameters,
                ListParameters.Request(depth=ListParameters.Request.DEPTH_RECURSIVE),
            ).result.names
        )
        values = call(node, target, 'get_parameters', GetParameters, GetParameters.Request(names=names)).values
    tree: dict = {}
    for name, value in zip(names, values):
        *groups, leaf = name.split('.')
        branch = tree
        for group in groups:
            branch = branch.setdefault(group, {})
        branch[leaf] = parameter_value(value)
    print(yaml.dump({target: {'ros__parameters': tree}}, default_flow_style=False), end='')
    return 0

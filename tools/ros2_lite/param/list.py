"""``ros2 param list NODE``: the node's parameter names, sorted and indented as ros2param prints them."""

from __future__ import annotations

from ros2_lite.api import cli_node, full_name, node_names
from ros2_lite.param.common import call

DESCRIPTION = 'Output a list of available parameters'


def add_arguments(parser) -> None:
    parser.add_argument('node_name', nargs='?', help='Name of the ROS node (all nodes if omitted)')
    parser.add_argument(
        '--param-prefixes', nargs='+', default=[], help='Only list parameters with the provided prefixes'
    )


def main(args) -> int:
    from rcl_interfaces.srv import ListParameters

    with cli_node(0.0) as node:
        targets = [full_name(args.node_name)] if args.node_name else node_names(node)
        results = {}
        for target in targets:
            request = ListParameters.Request(prefixes=args.param_prefixes, depth=ListParameters.Request.DEPTH_RECURSIVE)
            results[target] = sorted(call(node, target, 'list_parameters', ListParameters, request).result.names)
    for target, names in results.items():
        if not args.node_name:
            print(f'{target}:')
        for name in names:
            print(f'  {name}')
    return 0

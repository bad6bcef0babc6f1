"""``ros2 param describe NODE NAME...``: name, type, description and constraints as ros2param prints them."""

from __future__ import annotations

from ros2_lite.api import VerbError, cli_node, full_name
from ros2_lite.param.common import TYPE_NAMES, call

DESCRIPTION = 'Show descriptive information about declared parameters'


def add_arguments(parser) -> None:
    parser.add_argument('node_name', help='Name of the ROS node')
    parser.add_argument('parameter_names', nargs='+', help='Names of the parameters')


def describe(descriptor) -> list[str]:
    lines = [f'Parameter name: {descriptor.name}', f'  Type: {TYPE_NAMES.get(descriptor.type, descriptor.type)}']
    if descriptor.description:
        lines.append(f'  Description: {descriptor.description}')
    if (
        descriptor.additional_constraints
        or descriptor.floating_point_range
        or descriptor.integer_range
        or descriptor.read_only
    ):
        lines.append('  Constraints:')
        if descriptor.read_only:
            lines.append('    Read only: true')
        if descriptor.dynamic_typing:
            lines.append('    Dynamic typing: true')
        for ranges in (descriptor.floating_point_range, descriptor.integer_range):
            if ranges:
                lines += [f'    Min value: {ranges[0].from_value}', f'    Max value: {ranges[0].to_value}']
                if ranges[0].step:
                    lines.append(f'    Step: {ranges[0].step}')
        if descriptor.additional_constraints:
            lines.append(f'    {descriptor.additional_constraints}')
    return lines


def main(args) -> int:
    from rcl_interfaces.srv import DescribeParameters, ListParameters

    target = full_name(args.node_name)
    with cli_node(0.0) as node:
        declared = set(
            call(
                node,
                target,
                'list_parameters',
                ListParameters,
                ListParameters.Request(depth=ListParameters.Request.DEPTH_RECURSIVE),
            ).result.names
        )
        unknown = [n for n in args.parameter_names if n not in declared]
        if unknown:
            raise VerbError(f"'{target}' has no parameter {', '.join(repr(n) for n in unknown)}")
        response = call(
            node,
            target,
            'describe_parameters',
            DescribeParameters,
            DescribeParameters.Request(names=args.parameter_names),
        )
    for descriptor in response.descriptors:
        print('\n'.join(describe(descriptor)))
    return 0

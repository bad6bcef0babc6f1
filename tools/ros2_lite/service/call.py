"""``ros2 service call NAME TYPE 'YAML'``: one request (flow-style YAML, missing fields
defaulted) and its response, printed as ros2cli prints them (``requester: making request: ...``,
``response:`` and the response's repr)."""

from __future__ import annotations

import time

from ros2_lite.api import DISCOVERY_TIMEOUT_S, VerbError, cli_node, full_name, wait_for
from ros2_lite.message_yaml import get_interface, message_from_yaml

DESCRIPTION = 'Call a service'


def add_arguments(parser) -> None:
    parser.add_argument('service_name', help="Name of the ROS service to call to (e.g. '/add_two_ints')")
    parser.add_argument('service_type', help="Type of the ROS service (e.g. 'std_srvs/srv/Empty')")
    parser.add_argument(
        'values',
        nargs='?',
        default='{}',
        help="Values to fill the service request with in YAML format (e.g. '{a: 1, b: 2}'), "
        'otherwise the service request will be published with default values',
    )
    parser.add_argument('-r', '--rate', type=float, default=None, help='Repeat the call at a specific rate in Hz')
    parser.add_argument(
        '--timeout',
        type=float,
        default=DISCOVERY_TIMEOUT_S,
        help='Seconds to wait for the service and for its response (default: 5)',
    )


def main(args) -> int:
    name = full_name(args.service_name)
    srv_class = get_interface(args.service_type, 'srv')
    request = message_from_yaml(srv_class.Request, args.values)
    if args.rate is not None and args.rate <= 0:
        raise VerbError('rate must be greater than zero')
    with cli_node(0.0) as node:
        client = node.create_client(srv_class, name)
        if not client.service_is_ready():
            print('waiting for service to become available...', flush=True)
        if not wait_for(node, client.service_is_ready, args.timeout):
            offered = dict(node.get_service_names_and_types()).get(name)
            if (
                offered
                and args.service_type not in offered
                and args.service_type.replace('/srv/', '/') not in [t.replace('/srv/', '/') for t in offered]
            ):
                raise VerbError(f"service '{name}' is of type {', '.join(offered)}, not {args.service_type}")
            raise VerbError(f"service '{name}' not available within {args.timeout} s")
        while True:
            print(f'requester: making request: {request!r}\n', flush=True)
            start = time.monotonic()
            future = client.call_async(request)
            node.executor_for_cli.spin_until_future_complete(future, timeout_sec=args.timeout)
            if not future.done():
                raise VerbError(f"no response from '{name}' within {args.timeout} s")
            print(f'response:\n{future.result()!r}\n', flush=True)
            if args.rate is None:
                return 0
            wait_for(node, lambda: False, max(0.0, 1.0 / args.rate - (time.monotonic() - start)))

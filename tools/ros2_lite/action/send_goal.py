"""``ros2 action send_goal NAME TYPE 'YAML' [--feedback]``: sends one goal, prints feedback (with
``--feedback``), the result and the final status in ros2action's layout."""

from __future__ import annotations

from ros2_lite.api import DISCOVERY_TIMEOUT_S, VerbError, cli_node, full_name, wait_for
from ros2_lite.message_yaml import get_interface, message_from_yaml, message_to_yaml

DESCRIPTION = 'Send an action goal'
STATUS = {0: 'UNKNOWN', 1: 'ACCEPTED', 2: 'EXECUTING', 3: 'CANCELING', 4: 'SUCCEEDED', 5: 'CANCELED', 6: 'ABORTED'}


def add_arguments(parser) -> None:
    parser.add_argument('action_name', help="Name of the ROS action (e.g. '/fibonacci')")
    parser.add_argument('action_type', help="Type of the ROS action (e.g. 'example_interfaces/action/Fibonacci')")
    parser.add_argument('goal', help="Goal request values in YAML format (e.g. '{order: 10}')")
    parser.add_argument('-f', '--feedback', action='store_true', help='Echo feedback messages for the goal')
    parser.add_argument(
        '--timeout', type=float, default=DISCOVERY_TIMEOUT_S, help='Seconds to wait for the action server (default: 5)'
    )


def main(args) -> int:
    from rclpy.action import ActionClient

    name = full_name(args.action_name)
    action_class = get_interface(args.action_type, 'action')
    goal = message_from_yaml(action_class.Goal, args.goal)
    with cli_node(0.0) as node:
        executor = node.executor_for_cli
        client = ActionClient(node, action_class, name)
        if not client.server_is_ready():
            print('Waiting for an action server to become available...', flush=True)
        if not wait_for(node, client.server_is_ready, args.timeout):
            raise VerbError(f"action server '{name}' not available within {args.timeout} s")
        print(f'Sending goal:\n     {message_to_yaml(goal)}', flush=True)

        def on_feedback(feedback):
            print(f'Feedback:\n    {message_to_yaml(feedback.feedback)}', flush=True)

        future = client.send_goal_async(goal, feedback_callback=on_feedback if args.feedback else None)
        executor.spin_until_future_complete(future)
        handle = future.result()
        if handle is None or not handle.accepted:
            raise VerbError('Goal was rejected.')
        print(f'Goal accepted with ID: {bytes(handle.goal_id.uuid).hex()}\n', flush=True)
        result_future = handle.get_result_async()
        executor.spin_until_future_complete(result_future)
        result = result_future.result()
        client.destroy()
    print(f'Result:\n    {message_to_yaml(result.result)}')
    status = STATUS.get(result.status, str(result.status))
    print(f'Goal finished with status: {status}')
    return 0 if status == 'SUCCEEDED' else 1

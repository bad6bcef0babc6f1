"""The shutdown idiom's parts (stop_requests, shutdown_node) that run_node and mcap_bag's run share."""

import os
import signal

import pytest

from robot_common.node_runtime import shutdown_node, stop_requests


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_a_signal_inside_stop_requests_is_a_request_and_the_old_handler_comes_back(sig):
    seen = []
    previous = signal.signal(sig, lambda signum, _frame: seen.append(('old', signum)))
    try:
        with stop_requests() as stop:
            assert stop == []
            os.kill(os.getpid(), sig)  # Python runs the handler before the next bytecode
            assert stop == [sig]
        assert seen == []  # the old handler did not see it, nor was KeyboardInterrupt raised
        os.kill(os.getpid(), sig)
        assert seen == [('old', sig)]
    finally:
        signal.signal(sig, previous)


def test_stop_requests_restores_the_handlers_when_the_block_raises():
    before = signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)
    with pytest.raises(RuntimeError), stop_requests():
        raise RuntimeError('the node failed')
    assert (signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)) == before


class _Node:
    def __init__(self, hook=None):
        self.events = []
        if hook is not None:
            self.on_shutdown = lambda: (self.events.append('on_shutdown'), hook())

    def destroy_node(self):
        self.events.append('destroyed')


def test_shutdown_node_runs_the_hook_then_destroys_the_node():
    node = _Node(hook=lambda: None)
    failures = []
    assert shutdown_node(node, failures.append) is True
    assert node.events == ['on_shutdown', 'destroyed'] and failures == []
    plain = _Node()  # a node without on_shutdown is only destroyed
    assert shutdown_node(plain, failures.append) is True
    assert plain.events == ['destroyed'] and failures == []


def test_a_failing_hook_is_reported_and_the_node_still_destroyed():
    def hook():
        raise OSError('disk full while flushing')

    node = _Node(hook=hook)
    failures = []
    assert shutdown_node(node, failures.append) is False
    assert node.events == ['on_shutdown', 'destroyed']
    assert [str(e) for e in failures] == ['disk full while flushing']


def test_shutdown_without_a_node_only_shuts_rclpy_down():
    assert shutdown_node(None, pytest.fail) is True  # the factory failed: nothing to destroy

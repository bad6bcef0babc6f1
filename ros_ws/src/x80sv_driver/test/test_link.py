"""RobotLink against a bare UDP socket playing the robot: handshake, ACK policy, address filter."""

import socket

import pytest

from x80sv_driver import protocol as p
from x80sv_driver.framing import StreamDecoder
from x80sv_driver.link import LinkState, RobotLink


@pytest.fixture
def robot():
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(('127.0.0.1', 0))
    sock.settimeout(2.0)
    yield sock
    sock.close()


def received(sock):
    """Every frame waiting on ``sock`` (non-blocking drain)."""
    sock.setblocking(False)
    frames, dec = [], StreamDecoder(accept_rids={p.RID_PMS5005})
    try:
        while True:
            frames += [pk.encode() for pk in dec.feed(sock.recvfrom(4096)[0])]
    except BlockingIOError:
        pass
    sock.settimeout(2.0)
    return frames


def test_handshake_ack_policy_and_address_filter(robot):
    port = robot.getsockname()[1]
    setup = [p.set_control_mode(0, p.ControlMode.VELOCITY)]
    link = RobotLink('localhost', port, keepalive_period=100.0, setup_frames=setup, clock=lambda: 0.0)
    link.open(0.0)
    data, host = robot.recvfrom(4096)
    frames = [data] + received(robot)
    assert frames == [p.ack(), *setup, p.stream_request(123), p.stream_request(125), p.stream_request(124)]
    assert link.state == LinkState.CONNECTING

    robot.sendto(p.system_packet(p.SystemCode.URGENT_DATA, rid=p.RID_HOST), host)
    robot.sendto(p.system_packet(p.SystemCode.ACK, rid=p.RID_HOST), host)
    packets = link.poll(0.01)
    assert [pk.data for pk in packets] == [b'\x02', b'\x01']
    assert link.state == LinkState.UP
    after_up = received(robot)
    # one ACK for the urgent packet (none for the robot's ACK), then the setup is repeated at link-up
    assert after_up.count(p.ack()) == 1 and setup[0] in after_up

    # the socket is connected to the robot: the kernel discards a stranger's datagrams (issue 16
    # item 4), whether from another loopback address or from the robot's address on another port
    assert link.sock.getpeername() == ('127.0.0.1', port)
    for address in ('127.0.0.9', '127.0.0.1'):
        stranger = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        stranger.bind((address, 0))
        stranger.sendto(p.system_packet(p.SystemCode.PING, rid=p.RID_HOST), host)
        stranger.close()
    robot.sendto(p.system_packet(p.SystemCode.ACK, rid=p.RID_HOST), host)
    assert [pk.data for pk in link.poll(0.02)] == [b'\x01']  # only the robot's packet arrives
    assert link.stats['foreign_datagrams'] == 0 and link.stats['datagrams_in'] == 3
    assert (link.stats.handshakes, link.stats.link_up, link.stats.link_lost) == (1, 1, 0)
    assert link.received_by_did == {p.DID.SYSTEM: 3}  # the robot's three system packets, by DID
    assert received(robot) == []  # no ACK for the stranger's ping
    link.close([p.stream_request(123, 0)])
    assert robot.recvfrom(4096)[0] == p.stream_request(123, 0)


def test_bad_settings_are_refused():
    with pytest.raises(ValueError):
        RobotLink('127.0.0.1', 0)
    with pytest.raises(ValueError):
        RobotLink('127.0.0.1', 10001, link_timeout=0.0)
    for name in ('link_timeout', 'keepalive_period', 'backoff_initial', 'backoff_max'):
        for bad in (-1.0, float('nan'), float('inf')):
            with pytest.raises(ValueError, match=f'^{name} must be a finite number of seconds > 0'):
                RobotLink('127.0.0.1', 10001, **{name: bad})

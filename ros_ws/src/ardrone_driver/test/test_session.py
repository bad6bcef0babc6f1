"""ArdroneSession alone: datagrams out as a pure function of time and navdata in (no sockets, no
clock), and the socket shell's transport surface."""

import pytest

from ardrone_driver import at_commands as at
from ardrone_driver import navdata as nd
from ardrone_driver.link import ArdroneLink
from ardrone_driver.session import NAVDATA_WAKEUP, ArdroneSession, Datagram, LinkConfig, LinkPhase, LinkPort

DRONE = ('192.168.1.1', 5554)
RUNNING_STATE = int(nd.DroneState.NAVDATA_DEMO)


def commands_of(datagrams):
    """[(seq, name)] of the AT datagrams in ``datagrams``."""
    out = []
    for d in datagrams:
        if d.port == LinkPort.AT:
            parsed, _ = at.parse_datagram(d.data)
            out += [(c.seq, c.name) for c in parsed]
    return out


def test_the_command_datagram_follows_the_period_and_force():
    s = ArdroneSession(LinkConfig(command_period=0.03))
    assert s.outgoing(0.0) == [] and s.phase == LinkPhase.CLOSED  # not started: silent
    assert s.start(0.0) == Datagram(LinkPort.NAVDATA, NAVDATA_WAKEUP) and s.phase == LinkPhase.WAITING
    first = s.outgoing(0.0)
    assert commands_of(first) == [(1, 'PCMD')]  # no REF before navdata: hover only
    assert s.last_send == 0.0 and s.outgoing(0.029) == [] and s.command_due(0.03)
    assert commands_of(s.outgoing(0.03)) == [(2, 'PCMD')]
    assert commands_of(s.outgoing(0.031, force=True)) == [(3, 'PCMD')]
    s.stop()
    assert s.outgoing(1.0) == [] and not s.link_up


def test_navdata_timeout_loses_the_link_and_retriggers_once_per_timeout():
    s = ArdroneSession(LinkConfig(navdata_timeout=0.5))
    s.start(0.0)
    assert s.handle_navdata(nd.encode(RUNNING_STATE, 1), DRONE, 0.1) is not None
    assert s.link_up and s.phase == LinkPhase.BOOTSTRAP and s.navdata_age(0.3) == pytest.approx(0.2)
    commands = commands_of(s.outgoing(0.1))
    assert commands[:2] == [(1, 'REF'), (2, 'PCMD')] and ('CONFIG' in [n for _, n in commands])
    for t in (0.2, 0.3, 0.4, 0.5, 0.58):
        assert all(d.port == LinkPort.AT for d in s.outgoing(t))
    out = s.outgoing(0.61)  # 0.51 s without navdata
    assert out[0] == Datagram(LinkPort.NAVDATA, NAVDATA_WAKEUP)
    assert not s.link_up and s.stats.link_losses == 1 and s.stats.retriggers == 1
    assert commands_of(out) == [(1, 'PCMD')]  # numbering restarted at 1; no REF while lost
    assert s.phase == LinkPhase.WAITING and s.last_trigger == 0.61
    assert [d.port for d in s.outgoing(1.10, force=True)] == [LinkPort.AT]  # 0.49 s later
    assert [d.port for d in s.outgoing(1.11, force=True)] == [LinkPort.NAVDATA, LinkPort.AT]  # 0.5 s
    assert s.stats.retriggers == 2 and s.stats.link_losses == 1


def test_only_the_drones_valid_fresh_navdata_is_taken():
    s = ArdroneSession(LinkConfig())
    s.start(0.0)
    seen = []
    s.listeners.append(seen.append)
    good = nd.encode(RUNNING_STATE, 5)
    assert s.handle_navdata(good, ('192.168.1.2', 5554), 0.1) is None  # another host
    assert s.handle_navdata(good, ('192.168.1.1', 5555), 0.1) is None  # another port
    bad_sum = good[:-1] + bytes([good[-1] ^ 0xFF])
    assert s.handle_navdata(bad_sum, DRONE, 0.1) is None
    assert s.handle_navdata(b'\x88\x77', DRONE, 0.1) is None
    assert s.handle_navdata(good, DRONE, 0.2).sequence == 5
    assert s.handle_navdata(nd.encode(RUNNING_STATE, 4), DRONE, 0.3) is None  # older than 5
    st = s.stats
    assert (st.foreign_dropped, st.checksum_errors, st.decode_errors, st.stale_dropped, st.navdata_received) == (
        2,
        1,
        1,
        1,
        1,
    )
    assert [p.sequence for p in seen] == [5] and s.last_navdata_time == 0.2


def test_the_emergency_hold_counts_from_the_first_datagram_that_carries_bit_8():
    s = ArdroneSession(LinkConfig(emergency_hold=1.0))
    s.start(0.0)
    s.handle_navdata(nd.encode(RUNNING_STATE, 1), DRONE, 0.0)
    s.outgoing(0.0)
    s.outgoing(0.03)  # two REFs with bit 8 low: a rising edge can follow
    s.toggle_emergency()  # asked at 0.05, first sent at 5.0
    assert s.emergency_pending and not s.fly

    def ref_bit_8(t):
        s.handle_navdata(nd.encode(RUNNING_STATE, int(t * 100)), DRONE, t)  # the drone keeps streaming
        ref = [c for c in at.parse_datagram(b''.join(d.data for d in s.outgoing(t, force=True)))[0] if c.name == 'REF'][
            0
        ]
        return bool(ref.args[0] & at.REF_SELECT)

    assert ref_bit_8(5.0) and ref_bit_8(5.9) and not ref_bit_8(6.01)
    assert not s.emergency_pending


def test_the_shell_sends_the_sessions_datagrams_to_its_transport():
    now = [10.0]
    sent = []
    link = ArdroneLink(LinkConfig(), clock=lambda: now[0], transport=lambda port, data: sent.append((port, data)))
    assert link.tick() is None and not link.is_open  # not opened: nothing
    link.open()
    assert sent == [('navdata', NAVDATA_WAKEUP)] and link.last_trigger == 10.0
    data = link.tick()
    assert sent[-1] == ('at', data) and link.stats.datagrams_sent == 1 and link.last_send == 10.0
    now[0] = 10.01
    assert link.tick() is None and link.navdata_age() == float('inf')
    link.close()
    assert link.phase == LinkPhase.CLOSED and link.tick(force=True) is None

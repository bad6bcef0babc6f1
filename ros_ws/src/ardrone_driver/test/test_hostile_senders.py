"""Hostile senders on loopback (issue 16 §3, §4): a stranger at 127.0.0.9 neither drives nor
redirects the emulated drone, a foreign AT sequence number does not lock the driver out, and a
flood of foreign datagrams does not starve the drone's own navdata at the driver."""

import socket

import pytest

from ardrone_driver import at_commands as at
from ardrone_driver import navdata as nd
from ardrone_driver.conversions import FlightState, telemetry
from ardrone_driver.emulator import EmulatorConfig, SessionGate
from ardrone_driver.link import LinkPhase
from ardrone_driver.loopback import LoopbackEmulator, finish_flood, link_for, pump, running_link, start_flood

STRANGER = '127.0.0.9'
FOREIGN_TAKEOFF = at.ref(takeoff=True).encode(2_000_000_000)
FOREIGN_EMERGENCY = at.ref(emergency=True).encode(2_000_000_001)
FOREIGN_CONFIG = at.config('control:altitude_max', 500).encode(2_000_000_002)
FOREIGN_NAVDATA = nd.encode(nd.DroneState.EMERGENCY | nd.DroneState.NAVDATA_BOOTSTRAP, 10**9)


def running(link):
    return lambda: link.phase == LinkPhase.RUNNING and link.link_up


def stranger_socket():
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind((STRANGER, 0))
    return sock


# --- the session gate ---------------------------------------------------------------------------


def test_session_gate_serves_the_first_peer_until_it_falls_silent():
    gate = SessionGate(timeout=2.0)
    assert gate.admit('navdata', ('127.0.0.1', 4000), 0.0) and gate.admit('at', ('127.0.0.1', 4001), 0.0)
    assert not gate.admit('at', (STRANGER, 4001), 0.5)  # another host
    assert not gate.admit('navdata', ('127.0.0.1', 4999), 0.5)  # same host, another socket
    assert gate.foreign == {'at': 1, 'navdata': 1}
    assert gate.admit('at', ('127.0.0.1', 4001), 1.9)  # the peer keeps its session alive
    assert not gate.admit('at', (STRANGER, 4001), 3.8)
    assert gate.admit('at', (STRANGER, 4001), 4.0) and gate.sessions == 2  # silent > 2 s: new session
    fixed = SessionGate(timeout=2.0, peer_host='127.0.0.1')
    assert not fixed.admit('at', (STRANGER, 1), 0.0) and fixed.host is None
    assert fixed.admit('at', ('127.0.0.1', 1), 0.1)
    with pytest.raises(ValueError):
        SessionGate(timeout=float('nan'))


def test_a_foreign_sequence_number_and_navdata_trigger_have_no_effect():
    """Before: AT*REF with seq 2e9 from anyone was obeyed and locked the real driver out (every
    later sequence number was smaller), and any datagram on 5554 redirected navdata."""
    config = EmulatorConfig(verbose=False, peer='127.0.0.1')
    with LoopbackEmulator(config) as emu:
        stranger = stranger_socket()
        try:
            for data in (FOREIGN_TAKEOFF, FOREIGN_CONFIG):  # before the driver: not a session
                stranger.sendto(data, ('127.0.0.1', emu.ports['at']))
            stranger.sendto(b'\x01\x00\x00\x00', ('127.0.0.1', emu.ports['navdata']))
            link = link_for(emu)
            try:
                assert pump(link, 5.0, running(link))
                assert emu.foreign_datagrams == 3 and emu.protocol.stats.takeoffs == 0
                for data in (FOREIGN_TAKEOFF, FOREIGN_EMERGENCY, FOREIGN_CONFIG):
                    stranger.sendto(data, ('127.0.0.1', emu.ports['at']))
                stranger.sendto(b'\x01\x00\x00\x00', ('127.0.0.1', emu.ports['navdata']))
                stranger.settimeout(0.5)
                with pytest.raises(TimeoutError):
                    stranger.recvfrom(4096)  # no navdata for the stranger
                assert emu.navdata_client == link.nav_sock.getsockname()
                assert emu.protocol.stats.takeoffs == 0 and emu.protocol.stats.emergency_toggles == 0
                assert emu.protocol.config['control:altitude_max'] == '3000'
                link.takeoff()  # the driver is not locked out
                assert pump(link, 8.0, lambda: telemetry(link.last_navdata).flight_state == FlightState.HOVERING)
                assert emu.protocol.stats.sequence_dropped == 0
            finally:
                link.close()
        finally:
            stranger.close()


# --- floods ---------------------------------------------------------------------------------------


def navdata_count(link, seconds):
    start = link.stats.navdata_received
    pump(link, seconds, period=0.002)
    return link.stats.navdata_received - start


def measure_under_flood(emu, link, targets, payloads, seconds=5.0):
    """Navdata received undisturbed and during the flood, the datagrams the flooder sent and its
    duration, and the share of the drone's own output during the flood relative to before (below
    1 only when the shared CPU starves the emulator itself, which is not what is tested)."""
    out = emu.protocol.stats
    before = out.navdata_sent
    quiet = navdata_count(link, seconds)
    middle = out.navdata_sent
    proc = start_flood(STRANGER, targets, payloads, duration=seconds)
    try:
        loud = navdata_count(link, seconds)
    finally:
        sent, elapsed = finish_flood(proc, timeout=seconds + 30)
    produced = min(1.0, (out.navdata_sent - middle) / max(1, middle - before))
    return quiet, loud, sent, elapsed, produced


@pytest.mark.slow
def test_driver_keeps_its_navdata_rate_under_a_foreign_flood():
    """Before: unconnected sockets let ~10^5 foreign datagrams/s fill the kernel queue and the
    drone's own navdata was dropped (navdata-lost hovers)."""
    config = EmulatorConfig(verbose=False)
    with running_link(config, navdata_demo=False) as (emu, link):  # full navdata, 200 Hz
        targets = [('127.0.0.1', link.nav_sock.getsockname()[1]), ('127.0.0.1', link.at_sock.getsockname()[1])]
        quiet, loud, sent, elapsed, produced = measure_under_flood(
            emu, link, targets, [FOREIGN_NAVDATA, FOREIGN_TAKEOFF]
        )
        print(
            f'driver flood: {sent} datagrams in {elapsed:.1f} s ({sent / elapsed:,.0f}/s); navdata '
            f'{quiet} undisturbed vs {loud} under flood = {loud / quiet:.3f} (drone output {produced:.3f})'
        )
        assert sent > 0 and quiet > 500
        assert loud >= 0.9 * produced * quiet
        assert link.stats.link_losses == 0 and not link.emergency and not link.last_navdata.bootstrap


@pytest.mark.slow
def test_emulator_serves_its_session_under_a_foreign_flood():
    """Before: the emulator obeyed any sender and re-targeted navdata to the latest trigger."""
    with running_link(EmulatorConfig(verbose=False), navdata_demo=False) as (emu, link):
        own_client = emu.navdata_client
        targets = [('127.0.0.1', emu.ports['at']), ('127.0.0.1', emu.ports['navdata'])]
        payloads = [FOREIGN_TAKEOFF, b'\x01\x00\x00\x00', FOREIGN_EMERGENCY, FOREIGN_CONFIG]
        quiet, loud, sent, elapsed, produced = measure_under_flood(emu, link, targets, payloads)
        print(
            f'emulator flood: {sent} datagrams in {elapsed:.1f} s ({sent / elapsed:,.0f}/s); navdata '
            f'{quiet} undisturbed vs {loud} under flood = {loud / quiet:.3f} (drone output {produced:.3f}); '
            f'{emu.foreign_datagrams} reached the emulator and were ignored'
        )
        assert sent > 0 and quiet > 500
        assert loud >= 0.9 * produced * quiet
        stats = emu.protocol.stats
        assert stats.takeoffs == 0 and stats.emergency_toggles == 0 and stats.sequence_dropped == 0
        assert emu.protocol.config['control:altitude_max'] == '3000' and emu.navdata_client == own_client
        assert link.stats.link_losses == 0
        link.takeoff()
        assert pump(link, 8.0, lambda: emu.protocol.stats.takeoffs == 1)


def test_a_new_client_is_served_once_the_session_has_timed_out():
    from ardrone_driver.drone_protocol import ProtocolTimings

    config = EmulatorConfig(verbose=False, timings=ProtocolTimings(com_lost=1.5))
    with LoopbackEmulator(config) as emu:
        first = link_for(emu)
        try:
            assert pump(first, 5.0, running(first))
            second = link_for(emu)  # another client while the first is active: ignored
            try:
                pump(second, 0.3)
                assert not second.link_up and emu.navdata_client == first.nav_sock.getsockname()
            finally:
                second.close()
        finally:
            first.close()
        third = link_for(emu)  # the first has gone quiet: a new session
        try:
            assert pump(third, 10.0, running(third))
            assert emu.session.sessions >= 2 and emu.navdata_client == third.nav_sock.getsockname()
        finally:
            third.close()

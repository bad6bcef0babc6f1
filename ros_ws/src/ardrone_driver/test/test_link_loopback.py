"""ArdroneLink ⇄ DroneEmulator over UDP on loopback (in-process, ephemeral ports)."""

import socket
import time

import pytest

from ardrone_driver import at_commands as at
from ardrone_driver import navdata as nd
from ardrone_driver.conversions import FlightState, telemetry
from ardrone_driver.emulator import EmulatorConfig
from robot_common.impairment import Impairment
from ardrone_driver.link import LinkPhase, LinkPort
from ardrone_driver.loopback import LoopbackEmulator, link_for, pump, running_link


def running(link):
    return lambda: link.phase == LinkPhase.RUNNING and link.link_up


def test_bringup_configures_the_drone():
    with running_link(control_vz_max=1.0, euler_angle_max=0.3, control_yaw=2.0, altitude_max=2.5) as (emu, link):
        cfg = emu.protocol.config
        assert cfg['general:navdata_demo'] == 'TRUE'
        assert (
            cfg['control:control_vz_max'],
            cfg['control:euler_angle_max'],
            cfg['control:control_yaw'],
            cfg['control:altitude_max'],
            cfg['control:altitude_min'],
        ) == ('1000', '0.3', '2.0', '2500', '50')
        assert emu.protocol.stats.configs == 7 and link.stats.config_retries == 0
        assert pump(link, 1.0, lambda: not link.drone_state & nd.DroneState.COMMAND)
        assert link.last_navdata.has(nd.DroneState.NAVDATA_DEMO) and not link.last_navdata.bootstrap
        assert emu.protocol.stats.by_name['CTRL'] >= 7  # every CONFIG acknowledged with CTRL 5
        assert emu.protocol.stats.sequence_dropped == 0 and emu.protocol.stats.malformed == 0
        # The emulator starts with the com-watchdog bit set; the link answers with AT*COMWDG.
        assert link.stats.comwdg_sent >= 1 and emu.protocol.stats.by_name['COMWDG'] >= 1
        assert not link.last_navdata.has(nd.DroneState.COM_WATCHDOG)
        # A configuration change at run time goes through the same ACK handshake.
        link.configure('control:control_vz_max', 1500)
        assert pump(link, 3.0, lambda: cfg['control:control_vz_max'] == '1500' and not link.pending_configuration)
        link.flat_trim()
        assert pump(link, 1.0, lambda: emu.protocol.stats.ftrims == 1)


def test_full_mode_streams_every_option_faster_than_demo():
    with running_link(navdata_demo=False) as (emu, link):
        start = link.stats.navdata_received
        pump(link, 0.5)
        assert link.stats.navdata_received - start > 15  # demo mode would give 7.5
        nav = link.last_navdata
        assert len(nav.options) == 28 and not nav.has(nd.DroneState.NAVDATA_DEMO)
        tel = telemetry(nav)
        assert tel.linear_acceleration[2] == pytest.approx(9.81, abs=0.2)  # at rest: +g specific force
        assert tel.battery_voltage is not None


def test_only_the_configured_drone_address_is_accepted():
    with running_link(navdata_demo=False) as (emu, link):
        intruder = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        fake = nd.encode(nd.DroneState.EMERGENCY, 10**9)
        intruder.sendto(fake, ('127.0.0.1', link.nav_sock.getsockname()[1]))
        intruder.close()
        pump(link, 0.3)
        # The socket is connected to the drone: the kernel discards the datagram (issue 16 §4).
        assert link.stats.foreign_dropped == 0 and not link.emergency
        # What still reaches the filter (an unconnected path) is counted, never used.
        assert link.handle_navdata(fake, ('127.0.0.9', emu.ports['navdata']), time.monotonic()) is None
        assert link.stats.foreign_dropped == 1 and not link.emergency


def test_flight_through_the_link():
    with running_link(navdata_demo=False) as (emu, link):
        link.takeoff()
        assert pump(link, 8.0, lambda: telemetry(link.last_navdata).flight_state == FlightState.HOVERING)
        link.set_motion(0.0, 0.0, 1.0, 0.0)  # climb at control_vz_max = 0.7 m/s
        assert pump(link, 4.0, lambda: telemetry(link.last_navdata).altitude > 1.6)
        link.hover()
        assert pump(link, 3.0, lambda: telemetry(link.last_navdata).flight_state == FlightState.HOVERING)
        link.toggle_emergency()
        assert pump(link, 2.0, lambda: telemetry(link.last_navdata).flight_state == FlightState.EMERGENCY)
        assert pump(link, 1.5, lambda: not link.emergency_pending)  # bit 8 dropped on change
        link.toggle_emergency()
        assert pump(link, 2.0, lambda: telemetry(link.last_navdata).flight_state == FlightState.LANDED)
        assert emu.protocol.stats.emergency_toggles == 2


def test_navdata_loss_is_detected_and_recovered():
    loop = LoopbackEmulator()
    emu = loop.__enter__()
    ports = emu.ports
    link = link_for(emu, navdata_timeout=0.3, navdata_demo=False)
    try:
        assert pump(link, 5.0, running(link))
        link.set_motion(0.1, 0.0, 0.0, 0.0)
        loop.stop()
        assert pump(link, 2.0, lambda: not link.link_up)
        pump(link, 0.7)
        assert link.stats.link_losses == 1 and link.stats.retriggers >= 2
        sent, _ = at.parse_datagram(link.tick(force=True))
        pcmd = [c for c in sent if c.name == 'PCMD'][0]
        assert pcmd.args == (0, 0, 0, 0, 0)  # hover while navdata is lost
        assert sent[0].seq == 1 or link.encoder.last_sequence < 200  # numbering restarted
        loop2 = LoopbackEmulator(at_port=ports['at'], navdata_port=ports['navdata'])
        emu2 = loop2.__enter__()
        try:
            assert pump(link, 5.0, running(link))
            assert emu2.protocol.stats.configs == 7 and emu2.protocol.stats.sequence_dropped == 0
            sent, _ = at.parse_datagram(link.tick(force=True))
            assert [c for c in sent if c.name == 'PCMD'][0].args[0] == 1  # motion resumes
        finally:
            loop2.stop()
    finally:
        link.close()
        loop.stop()


def test_delays_shift_the_response():
    with running_link(timeout=6.0, navdata_demo=False) as (emu, link):
        emu.command_line.impairment.delay = 0.1  # the queues read their impairment per datagram
        emu.navdata_line.impairment.delay = 0.1
        pump(link, 0.2)
        start = time.monotonic()
        link.takeoff()
        assert pump(link, 3.0, lambda: telemetry(link.last_navdata).flight_state == FlightState.TAKING_OFF)
        assert time.monotonic() - start >= 0.2  # command delay + navdata delay


def test_reordered_navdata_is_dropped_and_loss_counted():
    config = EmulatorConfig(verbose=False, navdata=Impairment(loss=0.2, reorder=0.3, reorder_delay=0.02))
    with running_link(config, timeout=6.0, navdata_demo=False) as (emu, link):
        pump(link, 0.5)
        assert link.stats.stale_dropped > 0
        assert emu.navdata_line.stats.lost > 0 and emu.navdata_line.stats.reordered > 0
        assert link.link_up


def test_config_dump_on_control_port():
    with LoopbackEmulator() as emu:
        link = link_for(emu, navdata_demo=False)
        conn = socket.create_connection(('127.0.0.1', emu.ports['control']), timeout=2.0)
        video = socket.create_connection(('127.0.0.1', emu.ports['video']), timeout=2.0)
        try:
            assert pump(link, 5.0, running(link))
            link.request_config_dump()
            pump(link, 0.3)
            data = b''
            conn.settimeout(2.0)
            while not data.endswith(b'\0'):
                chunk = conn.recv(4096)
                assert chunk
                data += chunk
            assert b'general:navdata_demo = FALSE\n' in data and b'control:control_vz_max = 700\n' in data
        finally:
            conn.close()
            video.close()
            link.close()


def test_payload_step_after_takeoff():
    config = EmulatorConfig(verbose=False, payload_steps=((0.5, 0.1),))
    with running_link(config, navdata_demo=False) as (emu, link):
        assert emu.protocol.sim.payload_mass == 0.0
        link.takeoff()
        assert pump(link, 3.0, lambda: emu.protocol.sim.payload_mass == pytest.approx(0.1))


def test_link_works_unconnected_until_a_route_exists(monkeypatch):
    """No route to the drone yet (connect() fails): the link sends with sendto, filters by address,
    and connects on the next re-trigger."""
    from ardrone_driver.link import ArdroneLink

    real = ArdroneLink._connect
    failures = {'left': 4}  # the two sockets, at creation and at the first wake-up

    def flaky(self, sock, port):
        if failures['left'] > 0:
            failures['left'] -= 1
            self._unconnected.add(port)
            return False
        return real(self, sock, port)

    monkeypatch.setattr(ArdroneLink, '_connect', flaky)
    with LoopbackEmulator() as emu:
        link = link_for(emu, navdata_timeout=0.3)
        try:
            assert link.unconnected == {LinkPort.AT, LinkPort.NAVDATA}
            assert pump(link, 5.0, running(link))  # sendto + the address filter
            link.retrigger()  # a re-trigger connects them
            assert not link.unconnected
            assert pump(link, 5.0, running(link))
        finally:
            link.close()

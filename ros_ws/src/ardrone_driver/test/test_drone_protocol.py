"""The emulator's drone-side state machine without sockets (deterministic simulated time)."""

import pytest

from ardrone_driver import at_commands as at
from ardrone_driver import navdata as nd
from ardrone_driver.conversions import telemetry
from ardrone_driver.crosscheck import ours_options, pyardrone_options
from ardrone_driver.drone_protocol import DroneProtocol, ProtocolTimings
from ardrone_driver.navdata import DroneState
from robot_common.ardrone_interface import FlightState as FS


class Driver:
    """Feeds numbered commands to a DroneProtocol and steps its physics with a fake clock."""

    def __init__(self, proto=None):
        self.proto = proto or DroneProtocol()
        self.enc = at.ATEncoder()
        self.now = 0.0
        self.proto.navdata_trigger(self.now)

    def send(self, *commands):
        for data in self.enc.datagrams(commands):
            self.proto.handle_datagram(data, self.now)

    def run(self, seconds, *commands, dt=0.03):
        steps = int(round(seconds / dt))
        for _ in range(steps):
            if commands:
                self.send(*commands)
            self.proto.advance(dt, self.now)
            self.now += dt

    def navdata(self):
        return nd.decode(self.proto.build_navdata())


def test_bootstrap_then_demo_handshake_and_ack():
    d = Driver()
    first = d.navdata()
    assert first.bootstrap and first.options == {} and first.has(DroneState.COM_WATCHDOG)
    assert first.sequence == 1 and len(d.proto.build_navdata()) == 24
    d.send(at.config('general:navdata_demo', True))
    nav = d.navdata()
    assert not nav.bootstrap and nav.has(DroneState.NAVDATA_DEMO) and nav.has(DroneState.COMMAND)
    assert nav.sequence == 3 and nav.demo is not None
    assert [o.tag for o in nav.options.values()] == [0, 16]  # default mask 65537 → 500 bytes
    assert len(d.proto.build_navdata()) == 500
    d.send(at.ctrl(at.CtrlMode.ACK))
    assert not d.navdata().has(DroneState.COMMAND)
    d.send(at.comwdg())
    assert not d.navdata().has(DroneState.COM_WATCHDOG)
    d.send(at.config('general:navdata_demo', False))
    full = d.proto.build_navdata()
    nav = nd.decode(full)
    assert not nav.has(DroneState.NAVDATA_DEMO) and len(nav.options) == 28 and len(full) == 1916
    assert d.proto.navdata_rate == 200.0


def test_full_mode_packet_with_firmware_24_gps_block_is_2120_bytes():
    d = Driver(DroneProtocol(gps_block_216=True))
    d.send(at.config('general:navdata_demo', False))
    packet = d.proto.build_navdata()
    assert len(packet) == 2120
    assert nd.decode(packet).options['gps'].size == 216


def test_pyardrone_decodes_emulator_navdata_identically():
    pytest.importorskip('pyardrone')
    d = Driver()
    d.send(at.config('general:navdata_demo', False))
    d.run(3.0, at.ref(takeoff=True), at.pcmd(roll=0.2, pitch=-0.3, gaz=0.4, yaw=0.5))
    for _ in range(5):
        packet = d.proto.build_navdata()
        assert ours_options(packet) == pyardrone_options(packet)
        d.run(0.1, at.ref(takeoff=True), at.pcmd(roll=0.2, pitch=-0.3, gaz=0.4, yaw=0.5))
    d.send(at.config('general:navdata_demo', True))
    packet = d.proto.build_navdata()
    assert ours_options(packet) == pyardrone_options(packet)
    assert ours_options(nd.encode(0x800, 1)) == pyardrone_options(nd.encode(0x800, 1))


def test_sequence_rule_greater_or_one():
    d = Driver()
    proto = d.proto
    for seq, expect in ((5, True), (5, False), (3, False), (6, True), (1, True), (2, True), (0, False)):
        before = proto.stats.commands
        proto.handle_datagram(at.comwdg().encode(seq), 0.0)
        assert (proto.stats.commands == before + 1) is expect, seq
    assert proto.stats.sequence_dropped == 3


def test_takeoff_climb_hover_land_emergency_reset():
    d = Driver()
    d.send(at.config('general:navdata_demo', True), at.ctrl(5))
    d.run(0.3, at.ref(), at.hover())
    assert telemetry(d.navdata()).flight_state == FS.LANDED
    d.run(0.2, at.ref(takeoff=True), at.hover())
    assert telemetry(d.navdata()).flight_state == FS.TAKING_OFF
    assert d.navdata().has(DroneState.FLY) and d.navdata().has(DroneState.USER_FEEDBACK_START)
    d.run(4.0, at.ref(takeoff=True), at.hover())
    tel = telemetry(d.navdata())
    assert tel.flight_state == FS.HOVERING and tel.altitude == pytest.approx(1.0, abs=0.1)
    d.run(2.0, at.ref(takeoff=True), at.pcmd(gaz=0.5))  # 0.5 × 700 mm/s
    tel = telemetry(d.navdata())
    assert tel.flight_state == FS.FLYING and tel.body_velocity[2] == pytest.approx(0.35, abs=0.05)
    assert tel.altitude > 1.5
    high = tel.altitude
    d.run(1.5, at.ref(takeoff=True), at.hover())
    tel = telemetry(d.navdata())
    assert tel.flight_state == FS.HOVERING and abs(tel.body_velocity[2]) < 0.05 and tel.altitude > high
    d.run(6.0, at.ref(), at.hover())
    tel = telemetry(d.navdata())
    assert tel.flight_state == FS.LANDED and tel.altitude < 0.05
    d.run(3.0, at.ref(takeoff=True), at.hover())
    assert telemetry(d.navdata()).flight_state == FS.HOVERING
    d.run(0.1, at.ref(emergency=True), at.hover())
    nav = d.navdata()
    assert telemetry(nav).flight_state == FS.EMERGENCY and nav.has(DroneState.EMERGENCY)
    assert not nav.has(DroneState.FLY)
    d.run(1.0, at.ref(), at.hover())  # bit 8 released: no second toggle
    assert telemetry(d.navdata()).flight_state == FS.EMERGENCY
    d.run(0.1, at.ref(emergency=True), at.hover())  # reset
    d.run(0.3, at.ref(), at.hover())
    assert telemetry(d.navdata()).flight_state == FS.LANDED
    assert d.proto.stats.emergency_toggles == 2


def test_configured_limits_scale_the_commands():
    d = Driver()
    d.send(at.config('general:navdata_demo', True), at.config('control:control_vz_max', 1000))
    d.run(4.0, at.ref(takeoff=True), at.hover())
    d.run(0.9, at.ref(takeoff=True), at.pcmd(gaz=0.5))
    assert d.proto.sim.observation().velocity[2] == pytest.approx(0.5, abs=0.06)
    d.send(at.config('control:altitude_max', 1500))
    d.run(3.0, at.ref(takeoff=True), at.pcmd(gaz=1.0))
    assert d.proto.sim.observation().position[2] == pytest.approx(1.5, abs=0.15)  # ceiling holds
    d.send(at.config('control:euler_angle_max', 0.1))
    d.run(1.0, at.ref(takeoff=True), at.pcmd(pitch=-1.0))  # full forward tilt = 0.1 rad nose down
    assert telemetry(d.navdata()).pitch == pytest.approx(0.1, abs=0.02)


def test_watchdog_bits_hover_and_com_lost():
    d = Driver(DroneProtocol(timings=ProtocolTimings(watchdog_bit=0.05, watchdog_hover=0.25, com_lost=2.0)))
    d.send(at.config('general:navdata_demo', True), at.ctrl(5), at.comwdg())
    d.run(4.0, at.ref(takeoff=True), at.pcmd(gaz=0.3))
    assert d.proto.sim.flight_state == FS.FLYING
    d.run(0.12)  # silence
    nav = d.navdata()
    assert nav.has(DroneState.COM_WATCHDOG) and d.proto.sim.flight_state == FS.FLYING
    d.run(0.3)
    assert d.proto.sim.flight_state == FS.HOVERING and d.navdata().demo['ctrl_state'] & 0xFFFF == 8
    d.run(2.0)
    assert d.proto.com_lost and not d.proto.streaming and d.proto.sim.flight_state in (FS.LANDING, FS.LANDED)
    assert d.proto.stats.com_lost_events == 1
    d.proto.handle_datagram(at.comwdg().encode(500), d.now)  # old numbering is refused...
    assert d.proto.com_lost
    d.proto.navdata_trigger(d.now)
    d.proto.handle_datagram(at.comwdg().encode(1), d.now)  # ...a restart at 1 is accepted
    assert not d.proto.com_lost and d.proto.streaming
    d.run(5.0, at.ref(takeoff=True), at.hover())  # REF bit 9 must drop once before a new take-off
    assert d.proto.sim.flight_state == FS.LANDED
    d.run(0.1, at.ref(), at.hover())
    d.run(0.3, at.ref(takeoff=True), at.hover())
    assert d.proto.sim.flight_state == FS.TAKING_OFF


def test_ctrl4_configuration_dump_and_config_ids():
    d = Driver()
    d.send(at.config_ids('ad1efdac', '992f7f4f', '510acf97'), at.config('control:control_yaw', 3.0), at.ctrl(4))
    assert d.proto.ctrl4_requests == 1
    text = d.proto.configuration_text()
    assert text.endswith(b'\0') and b'control:control_yaw = 3.0\n' in text
    assert b'custom:session_id = ad1efdac\n' in text

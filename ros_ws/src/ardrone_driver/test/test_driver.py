"""ArdroneDriver without ROS or sockets: telemetry validation, odometry, cmd_vel watchdog, and the
take-off flag reconciled with the drone's reported state (issue 16, safety items 1 and 2)."""

import math
from types import SimpleNamespace

import pytest

from ardrone_driver import at_commands as at
from ardrone_driver import navdata as nd
from ardrone_driver.conversions import telemetry
from ardrone_driver.driver import TELEMETRY_GROUPS, ArdroneDriver, DriverSettings, TelemetryLimits, validate_telemetry
from ardrone_driver.drone_protocol import DroneProtocol
from ardrone_driver.conversions import Telemetry
from ardrone_driver.link import ArdroneLink, LinkConfig, LinkPhase
from robot_common.ardrone_interface import FlightState as FS

DRONE = ('192.168.1.1', 5554)
FLYING_STATE = int(nd.DroneState.FLY | nd.DroneState.NAVDATA_DEMO)


def offline_driver(**settings):
    link = ArdroneLink(LinkConfig(), transport=lambda port, data: None)
    link.open()
    return ArdroneDriver(link, DriverSettings(**settings))


# --- safety item 1: non-finite / impossible telemetry ------------------------------------------


def test_infinite_theta_is_dropped_counted_and_never_reaches_the_quaternion(demo_packet):
    packet = demo_packet(1, theta=math.inf)
    raw = telemetry(nd.decode(packet))
    assert raw.pitch == -math.inf  # the checksum passes: this is what used to reach quaternion_from_euler
    driver = offline_driver()
    sample = driver.receive(packet, DRONE, 0.0)  # raised 'math domain error' in the node's poll timer
    assert sample.orientation is None and sample.odometry_xy is None and 'attitude' in sample.rejected
    assert driver.stats['rejected_packets'] == 1 and driver.stats['rejected_attitude'] == 1
    _, _, values = driver.diagnostics(1.0)
    assert values['rejected_packets'] == 1 and values['rejected_attitude'] == 1
    good = driver.receive(demo_packet(2, psi=90000.0), DRONE, 0.1)
    assert good.orientation is not None and all(math.isfinite(q) for q in good.orientation)


def test_every_rejectable_group_has_its_counter_and_every_counter_is_in_the_diagnostics():
    nan = math.nan
    broken = Telemetry(FS.FLYING, nan, nan, nan, nan, nan, (nan,) * 3, nan, nan, (nan,) * 3, (nan,) * 3, nan)
    _, rejected = validate_telemetry(broken, TelemetryLimits())
    assert sorted(rejected) == sorted(TELEMETRY_GROUPS)  # each one is declared as rejected_<group>
    driver = offline_driver()
    for group in rejected:
        driver.stats.count(f'rejected_{group}')
    driver.link.stats.count('decode_errors', 2)
    _, _, values = driver.diagnostics(1.0)
    assert values['rejected_time'] == 1 and values['decode_errors'] == 2
    assert values['takeoff_requests'] == 0 and values['camera_switches'] == 0  # zeros are shown too
    assert set(driver.stats.snapshot()) <= set(values) and set(driver.link.stats.snapshot()) <= set(values)


def test_one_nan_velocity_does_not_poison_the_odometry(demo_packet):
    driver = offline_driver()
    xs = []
    for i in range(1, 41):
        vx = math.nan if i == 10 else 1000.0  # 1 m/s forward, one NaN packet
        sample = driver.receive(demo_packet(i, vx=vx), DRONE, i * 0.05)
        if sample.odometry_xy is not None:
            xs.append(sample.odometry_xy[0])
        else:
            assert i == 10 and sample.rejected == ('velocity',)
    assert len(xs) == 39 and all(math.isfinite(x) for x in xs)
    # 39 integrated packets: 38 steps of 0.05 s, the one around the NaN spans 0.1 s.
    assert xs[-1] == pytest.approx(1.0 * 0.05 * 39, abs=1e-9)
    assert driver.stats['rejected_velocity'] == 1


@pytest.mark.parametrize(
    'fields,group',
    [
        (dict(phi=181000.0), 'attitude'),
        (dict(psi=-math.inf), 'attitude'),
        (dict(theta=math.nan), 'attitude'),
        (dict(vx=20000.0), 'velocity'),
        (dict(vz=math.inf), 'velocity'),
        (dict(vy=3.4e38), 'velocity'),
        (dict(altitude=-5), 'altitude'),
        (dict(altitude=2**31 - 1), 'altitude'),
        (dict(vbat_flying_percentage=2**32 - 1), 'battery'),
    ],
)
def test_each_implausible_value_removes_its_group(demo_packet, fields, group):
    tel, rejected = validate_telemetry(telemetry(nd.decode(demo_packet(1, **fields))), TelemetryLimits())
    assert rejected == [group]
    kept = [
        v
        for v in (tel.roll, tel.pitch, tel.yaw, tel.altitude, tel.battery_percent, *(tel.body_velocity or ()))
        if v is not None
    ]
    assert kept and all(math.isfinite(v) for v in kept)


def test_full_mode_imu_limits():
    phys = dict(accs_temp=45.0, phys_accs=(0.0, 0.0, math.nan), phys_gyros=(0.0, 0.0, 0.0))
    packet = nd.encode(FLYING_STATE, 1, [(3, phys)])
    tel, rejected = validate_telemetry(telemetry(nd.decode(packet)), TelemetryLimits())
    assert rejected == ['imu'] and tel.linear_acceleration is None and tel.angular_velocity is None


# --- cmd_vel watchdog ---------------------------------------------------------------------------


def test_stale_cmd_vel_becomes_hover_and_nan_cmd_vel_hovers(demo_packet):
    driver = offline_driver(cmd_vel_timeout=0.4)
    driver.receive(demo_packet(1), DRONE, 0.0)
    v = SimpleNamespace(x=0.5, y=0.0, z=0.0)
    w = SimpleNamespace(x=0.0, y=0.0, z=0.0)
    assert driver.handle_cmd_vel(v, w, 0.0) and driver.link.progressive
    driver.tick(0.3)
    assert driver.link.progressive
    events = driver.tick(0.5)
    assert not driver.link.progressive and driver.stats['cmd_vel_timeouts'] == 1
    assert [e.key for e in events] == ['cmd_vel_timeout']
    assert not driver.handle_cmd_vel(SimpleNamespace(x=math.nan, y=0.0, z=0.0), w, 0.6)
    assert not driver.link.progressive and driver.stats['invalid_cmd_vel'] == 1


# --- safety item 2: the take-off flag follows the drone ----------------------------------------


class Flight:
    """Driver ⇄ DroneProtocol in lock-step (no sockets, no wall time). ``commands_reach_drone`` and
    ``navdata_reaches_driver`` cut either direction; :meth:`reboot` replaces the drone."""

    def __init__(self, **settings):
        self.now = 0.0
        self.drone = DroneProtocol()
        self.commands_reach_drone = True
        self.navdata_reaches_driver = True
        self.drone_off = False
        self.link = ArdroneLink(LinkConfig(navdata_timeout=0.3), clock=lambda: self.now, transport=self._transport)
        self.driver = ArdroneDriver(self.link, DriverSettings(**settings))
        self.link.open()
        self.takeoffs_seen = 0

    def _transport(self, port, data):
        if self.drone_off:
            return
        if port == 'navdata':
            self.drone.navdata_trigger(self.now)
        elif self.commands_reach_drone:
            self.drone.handle_datagram(data, self.now)

    def step(self, dt=0.03):
        self.now += dt
        self.driver.tick(self.now)
        if self.drone_off:
            return
        self.drone.advance(dt, self.now)
        if self.drone.streaming and self.navdata_reaches_driver:
            self.driver.receive(self.drone.build_navdata(), DRONE, self.now)

    def run(self, seconds, until=None):
        for _ in range(int(round(seconds / 0.03))):
            self.step()
            if until is not None and until():
                return True
        return until is None

    def reboot(self, off_time=3.0):
        """Power the drone off for ``off_time`` s (it hears and sends nothing), then a fresh one
        (landed, bootstrap navdata, AT numbering from 1) answers."""
        self.drone_off = True
        self.run(off_time)
        self.drone = DroneProtocol()
        self.drone_off = False

    @property
    def state(self):
        return self.drone.sim.flight_state

    def takeoff_and_hover(self):
        assert self.run(3.0, lambda: self.link.phase == LinkPhase.RUNNING)
        assert self.driver.request_takeoff(self.now) is None
        assert self.run(10.0, lambda: self.state == FS.HOVERING)


def test_a_rebooted_drone_does_not_take_off_by_itself():
    f = Flight()
    f.takeoff_and_hover()
    f.reboot()  # battery swap / crash: the drone restarts
    f.run(6.0)
    assert f.drone.stats.takeoffs == 0 and f.state == FS.LANDED and not f.link.fly
    assert f.driver.stats['flight_reconciliations'] == 1
    assert f.link.phase == LinkPhase.RUNNING  # reconnected and reconfigured
    assert f.driver.request_takeoff(f.now) is None  # a new request after the reboot flies
    assert f.run(5.0, lambda: f.state == FS.HOVERING) and f.drone.stats.takeoffs == 1


def test_a_reboot_during_a_navdata_outage_is_caught_before_any_take_off_command():
    f = Flight()
    f.takeoff_and_hover()
    f.navdata_reaches_driver = False
    f.run(1.0)  # link lost: no REF goes out any more
    f.reboot(off_time=0.0)  # the drone restarts meanwhile and hears us
    f.run(1.0)
    assert f.drone.stats.takeoffs == 0
    f.navdata_reaches_driver = True
    f.run(4.0)
    assert f.drone.stats.takeoffs == 0 and f.state == FS.LANDED and not f.link.fly
    assert 'rebooted' in f.driver.last_reconciliation or 'navdata loss' in f.driver.last_reconciliation


def test_after_a_com_watchdog_landing_takeoff_works_without_a_prior_land():
    f = Flight()
    f.takeoff_and_hover()
    f.commands_reach_drone = False  # the drone hears nothing for > 2 s: com lost
    assert f.run(6.0, lambda: f.drone.stats.com_lost_events == 1)
    f.commands_reach_drone = True
    assert f.run(10.0, lambda: f.state == FS.LANDED)
    f.run(4.0)  # reconnected: the drone stays down
    assert f.state == FS.LANDED and f.drone.stats.takeoffs == 1 and not f.link.fly
    assert f.driver.stats['flight_reconciliations'] == 1
    events = f.driver.diagnostics(f.now)[2]
    assert events['flight_reconciliations'] == 1 and events['last_reconciliation'] != '-'
    assert f.driver.request_takeoff(f.now) is None  # no land needed first
    assert f.run(5.0, lambda: f.state == FS.HOVERING) and f.drone.stats.takeoffs == 2


def test_after_a_low_battery_landing_the_request_is_withdrawn():
    f = Flight()
    f.takeoff_and_hover()
    f.drone.sim.land()  # the drone lands by itself, link up
    assert f.run(10.0, lambda: f.state == FS.LANDED)
    f.run(1.0)
    assert not f.link.fly and f.driver.stats['flight_reconciliations'] == 1
    assert 'uncommanded landing' in f.driver.last_reconciliation
    f.run(3.0)
    assert f.state == FS.LANDED and f.drone.stats.takeoffs == 1
    assert f.driver.request_takeoff(f.now) is None
    assert f.run(5.0, lambda: f.state == FS.HOVERING)


def test_a_take_off_the_drone_never_confirms_is_withdrawn():
    f = Flight(takeoff_timeout=1.0)
    assert f.run(3.0, lambda: f.link.phase == LinkPhase.RUNNING)
    f.commands_reach_drone = False  # the request never arrives (radio fade)
    assert f.driver.request_takeoff(f.now) is None
    f.run(1.5)
    assert not f.link.fly and f.driver.stats['flight_reconciliations'] == 1
    assert 'not confirmed' in f.driver.last_reconciliation
    f.commands_reach_drone = True  # the link heals: no late, unrequested take-off
    f.run(3.0)
    assert f.drone.stats.takeoffs == 0 and f.state == FS.LANDED


def test_no_ref_is_sent_while_navdata_is_lost():
    f = Flight()
    f.takeoff_and_hover()
    f.navdata_reaches_driver = False
    f.run(1.0)
    assert not f.link.link_up
    sent, _ = at.parse_datagram(f.link.tick(f.now, force=True))
    assert 'REF' not in {c.name for c in sent} and any(c.name == 'PCMD' for c in sent)


def test_com_watchdog_landing_over_udp_needs_a_new_request():
    """The same fault against the emulator over loopback UDP: AT commands lost for longer than the
    com-watchdog (the emulator lands), then the link heals."""
    import time as wall

    from ardrone_driver.emulator import EmulatorConfig
    from ardrone_driver.drone_protocol import ProtocolTimings
    from ardrone_driver.loopback import LoopbackEmulator, link_for

    config = EmulatorConfig(verbose=False, timings=ProtocolTimings(com_lost=1.0))
    with LoopbackEmulator(config) as emu:
        link = link_for(emu, navdata_timeout=0.3)
        driver = ArdroneDriver(link)
        try:

            def pump(seconds, until):
                end = wall.monotonic() + seconds
                while wall.monotonic() < end:
                    now = wall.monotonic()
                    driver.update(now)
                    driver.tick(now)
                    if until():
                        return True
                    wall.sleep(0.005)
                return False

            state = lambda: emu.protocol.sim.flight_state  # noqa: E731
            assert pump(10.0, lambda: link.phase == LinkPhase.RUNNING)
            assert driver.request_takeoff(wall.monotonic()) is None
            assert pump(15.0, lambda: state() == FS.HOVERING)
            emu.command_line.impairment.loss = 1.0  # every AT datagram lost
            assert pump(10.0, lambda: emu.protocol.stats.com_lost_events == 1)
            emu.command_line.impairment.loss = 0.0
            assert pump(15.0, lambda: state() == FS.LANDED and link.link_up and not link.fly)
            assert driver.stats['flight_reconciliations'] == 1
            pump(3.0, lambda: False)
            assert emu.protocol.stats.takeoffs == 1 and state() == FS.LANDED
            assert driver.request_takeoff(wall.monotonic()) is None
            assert pump(10.0, lambda: emu.protocol.stats.takeoffs == 2)
        finally:
            link.close()


# --- ardrone_autonomy's services and cmd_vel semantics, through the wire to the emulated drone ---


def test_services_send_the_real_config_and_the_drone_acts_on_them():
    f = Flight()
    assert f.run(3.0, lambda: f.link.phase == LinkPhase.RUNNING)
    assert f.driver.request_flat_trim() is None
    assert f.run(0.3, lambda: f.drone.stats.ftrims == 1)
    assert f.driver.request_led_animation(1, 4.0, 5) is None  # BLINK_GREEN, 4 Hz, 5 s
    assert f.run(2.0, lambda: f.drone.effects.led_animations == 1)
    assert f.drone.config['leds:leds_anim'] == f'1,{at.float_to_int(4.0)},5'
    assert (f.drone.effects.led_animation, f.drone.effects.led_frequency, f.drone.effects.led_duration) == (1, 4.0, 5)
    assert f.driver.request_led_animation(11, 2.0, 1) is None  # LEFT_GREEN_RIGHT_RED = SDK id 18
    assert f.run(2.0, lambda: f.drone.effects.led_animation == 18)
    assert 'type must be 0..13' in f.driver.request_led_animation(14, 1.0, 1)
    assert f.driver.request_camera_channel(1) is None
    assert f.run(2.0, lambda: f.drone.effects.video_channel == 1)
    assert f.driver.request_camera_channel(None) is None  # togglecam
    assert f.run(2.0, lambda: f.drone.effects.video_channel == 0)
    assert 'front' in f.driver.request_camera_channel(2)
    assert f.driver.request_record(True, '20261217_023000') is None
    assert f.run(2.0, lambda: f.drone.effects.recording)
    assert f.drone.config['video:video_codec'] == '130' and f.drone.config['userbox:userbox_cmd'] == '1,20261217_023000'
    assert f.driver.request_record(False, '') is None
    assert f.run(2.0, lambda: not f.drone.effects.recording)
    assert 'only while flying' in f.driver.request_flight_animation(8, 0)
    f.takeoff_and_hover()
    assert 'only on the ground' in f.driver.request_flat_trim()
    assert f.driver.request_flight_animation(8, 0) is None  # YAW_SHAKE, SDK default 2000 ms
    assert f.run(2.0, lambda: f.drone.effects.flight_animations == 1)
    assert f.drone.config['control:flight_anim'] == '8,2000'
    assert f.run(1.0, lambda: f.driver.last_state == FS.LOOPING)  # the drone reports the animation
    assert f.run(3.0, lambda: f.driver.last_state == FS.HOVERING)
    assert f.drone.stats.ftrims == 1 and f.drone.stats.bad_values == 0


def test_command_receipt_is_counted_and_clipping_is_reported():
    f = Flight()
    assert f.run(3.0, lambda: f.link.phase == LinkPhase.RUNNING)
    f.takeoff_and_hover()
    assert (f.driver.commands_received, f.driver.last_command.value) == (1, 'takeoff')
    up = SimpleNamespace(x=0.0, y=0.0, z=0.5)
    zero = SimpleNamespace(x=0.0, y=0.0, z=0.0)
    for _ in range(50):  # normalized: half of control_vz_max
        assert f.driver.handle_cmd_vel(up, zero, f.now)
        f.step()
    assert f.drone.sim.observation().velocity[2] == pytest.approx(0.35, abs=0.06)
    assert f.driver.handle_cmd_vel(SimpleNamespace(x=0.0, y=0.0, z=3.0), zero, f.now)
    assert f.driver.stats['cmd_vel_clipped'] == 1
    _, _, values = f.driver.diagnostics(f.now)
    assert values['cmd_vel_clipped'] == 1 and values['commands_received'] == 1
    f.driver.request_land(f.now)
    assert (f.driver.commands_received, f.driver.last_command.value) == (2, 'land')

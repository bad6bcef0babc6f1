"""ArdroneSession against DroneProtocol in lock-step, without sockets or wall time (deterministic)."""

import pytest

from ardrone_driver import at_commands as at
from ardrone_driver import navdata as nd
from ardrone_driver.drone_protocol import DroneProtocol
from ardrone_driver.link import ArdroneLink
from ardrone_driver.session import ArdroneSession, Datagram, LinkConfig, LinkPhase, LinkPort

DRONE = ('192.168.1.1', 5554)


class Lockstep:
    def __init__(self, **config):
        self.now = 0.0
        self.link = ArdroneSession(LinkConfig(**config))
        assert self.link.start(0.0) == Datagram(LinkPort.NAVDATA, b'\x01\x00\x00\x00')  # the wake-up
        self.drone = DroneProtocol()
        self.drone.navdata_trigger(0.0)
        self.drop_next_config = False

    def step(self, dt=0.03):
        """One command period: link → drone commands, drone physics, drone → link navdata."""
        self.now += dt
        commands = self.link.next_commands(self.now)
        for command in commands:
            if command.name == 'CONFIG' and self.drop_next_config:
                self.drop_next_config = False
                self.link.encoder.next_sequence()  # lost on the way: its number is used up
                continue
            self.drone.handle_command(at.parse_datagram(self.link.encoder.encode(command))[0][0], self.now)
        self.drone.advance(dt, self.now)
        return self.link.handle_navdata(self.drone.build_navdata(), DRONE, self.now)

    def run(self, seconds):
        for _ in range(int(round(seconds / 0.03))):
            self.step()


def test_bringup_sequence_one_config_in_flight_at_a_time():
    ls = Lockstep()
    ls.step()
    assert ls.link.phase in (LinkPhase.BOOTSTRAP, LinkPhase.CONFIGURING) and ls.link.link_up
    seen = []
    for _ in range(60):
        before = ls.drone.stats.configs
        ls.step()
        if ls.drone.stats.configs > before:
            seen.append(ls.drone.stats.configs)
        assert ls.drone.stats.configs - len(seen) == 0
    assert ls.link.phase == LinkPhase.RUNNING and ls.drone.stats.configs == 7
    assert not ls.drone.ack and not ls.drone.bootstrap and ls.drone.demo_mode


def test_lost_config_is_resent_after_the_ack_timeout():
    ls = Lockstep(ack_timeout=0.3)
    ls.drop_next_config = True
    ls.run(3.0)
    assert ls.link.stats.config_retries == 1 and ls.link.phase == LinkPhase.RUNNING
    assert ls.drone.config['general:navdata_demo'] == 'TRUE'


def test_stale_ack_is_cleared_before_the_first_config():
    ls = Lockstep()
    ls.drone.ack = True  # left over from an earlier client
    ls.drone.bootstrap = False
    ls.step()
    sent = [c.name for c in ls.link.next_commands(ls.now)]
    assert 'CTRL' in sent and 'CONFIG' not in sent
    ls.run(2.0)
    assert ls.link.phase == LinkPhase.RUNNING


def test_emergency_bit_is_held_until_the_state_changes_then_released():
    ls = Lockstep()
    ls.run(2.0)
    ls.link.toggle_emergency()
    refs = []
    for _ in range(10):
        refs.append(ls.link.next_commands(ls.now)[0].args[0] & at.REF_SELECT)
        ls.step()
    assert ls.link.emergency and refs[0] and not refs[-1]
    assert ls.drone.stats.emergency_toggles == 1


def test_comwdg_answers_the_watchdog_bit_and_hover_while_lost():
    ls = Lockstep(navdata_timeout=0.2)
    ls.run(2.0)
    ls.drone.watchdog_bit = True
    ls.step()  # the link sees bit 30 ...
    sent = ls.link.stats.comwdg_sent
    ls.step()  # ... and answers with AT*COMWDG, which clears it
    assert ls.link.stats.comwdg_sent == sent + 1
    assert not ls.drone.state_word() & nd.DroneState.COM_WATCHDOG
    ls.link.set_motion(0.1, 0.2, 0.3, 0.4)
    assert ls.link.next_commands(ls.now)[1].args[0] == at.PCMD_PROGRESSIVE
    ls.link.link_up = False  # as outgoing() does after navdata_timeout
    lost = {c.name: c for c in ls.link.next_commands(ls.now)}
    assert lost['PCMD'].args == (0, 0, 0, 0, 0)
    assert 'REF' not in lost  # no REF while lost: a rebooted drone must not see bit 9 first


def test_link_configuration_is_validated():
    for bad in (
        dict(drone_ip='drone.local'),
        dict(control_vz_max=5.0),
        dict(euler_angle_max=0.0),
        dict(altitude_min=3.0, altitude_max=2.0),
        dict(at_port=0),
        dict(command_period=0.0),
        dict(config_ids=('zz000000', '00000000', '00000000')),
        dict(config_ids=('00000000',)),
    ):
        with pytest.raises(ValueError):
            ArdroneLink(LinkConfig(**bad))
    items = dict(LinkConfig(control_vz_max=1.0, altitude_max=2.5).configuration())
    assert items['general:navdata_demo'] is True and items['control:control_vz_max'] == 1000
    assert items['control:altitude_max'] == 2500 and 'general:navdata_options' not in items
    full = dict(LinkConfig(navdata_demo=False, navdata_options=(1 << 0) | (1 << 3)).configuration())
    assert full['general:navdata_options'] == 9

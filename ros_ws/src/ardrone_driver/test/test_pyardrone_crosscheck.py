"""Cross-check with the independent implementation pyardrone 0.6.1 (PyPI): same AT bytes, same
decoded navdata on the same datagrams (including every option block of a full-mode packet)."""

import random
from pathlib import Path

import pytest

pytest.importorskip('pyardrone')

from pyardrone.navdata import IncorrectChecksum, InvalidSize  # noqa: E402

from ardrone_driver import at_commands as at  # noqa: E402
from ardrone_driver import navdata as nd  # noqa: E402
from ardrone_driver.crosscheck import ours_options, pyardrone_at, pyardrone_options  # noqa: E402
from robot_common.ardrone_interface import FlightState as FS

VECTORS = Path(__file__).parent / 'vectors'

AT_CASES = [
    (at.ref(), 'REF', (0,)),
    (at.ref(takeoff=True), 'REF', (at.REF_START,)),
    (at.ref(emergency=True), 'REF', (at.REF_SELECT,)),
    (at.pcmd(gaz=0.5), 'PCMD', (1, 0, 0, 0.5, 0)),
    (at.pcmd(roll=-0.1, pitch=0.25, yaw=-0.75), 'PCMD', (1, -0.1, 0.25, 0, -0.75)),
    (at.hover(), 'PCMD', (0, 0, 0, 0, 0)),
    (at.pcmd_mag(pitch=-0.5), 'PCMD_MAG', (1, 0, -0.5, 0, 0, 0, 0)),
    (at.ftrim(), 'FTRIM', ()),
    (at.config('general:navdata_demo', True), 'CONFIG', ('general:navdata_demo', True)),
    (at.config('control:control_vz_max', 1000), 'CONFIG', ('control:control_vz_max', 1000)),
    (at.config_ids('ad1efdac', '992f7f4f', '510acf97'), 'CONFIG_IDS', ('ad1efdac', '992f7f4f', '510acf97')),
    (at.comwdg(), 'COMWDG', ()),
    (at.calib(0), 'CALIB', (0,)),
    (at.ctrl(5), 'CTRL', (5,)),
    (at.ctrl(4), 'CTRL', (4,)),
]


@pytest.mark.parametrize('ours, name, args', AT_CASES)
def test_same_at_bytes(ours, name, args):
    for seq in (1, 9, 123456):
        assert ours.encode(seq) == pyardrone_at(name, args, seq)


def test_same_pcmd_bytes_for_random_values():
    rng = random.Random(3)
    for seq in range(1, 500):
        values = [rng.uniform(-1, 1) for _ in range(4)]
        assert at.pcmd(*values).encode(seq) == pyardrone_at('PCMD', (1, *values), seq)


#: Floats of the random option fields: within ±1e5 (and rounded to float32).
FLOAT_BOUND = 1e5


def test_same_decoding_of_spec_vectors():
    for name in ('navdata_demo_example.bin', 'navdata_bootstrap_example.bin', 'forum_bootstrap_capture.bin'):
        data = (VECTORS / name).read_bytes()
        assert ours_options(data) == pyardrone_options(data)


def test_same_decoding_of_random_full_mode_packets(random_option_fields):
    rng = random.Random(11)
    for seq in range(1, 40):
        tags = list(range(28))
        rng.shuffle(tags)
        specs = [(t, random_option_fields(t, rng, FLOAT_BOUND)) for t in tags[: rng.randint(1, 28)]]
        packet = nd.encode(rng.randrange(2**32), seq, specs, vision_flag=rng.randint(0, 1))
        theirs = pyardrone_options(packet)
        ours = ours_options(packet)
        assert set(theirs) == set(ours)
        for key in ours:
            assert ours[key] == theirs[key], key


def test_both_reject_bad_checksum_but_only_ours_accepts_firmware_24_gps_block():
    data = bytearray((VECTORS / 'navdata_demo_example.bin').read_bytes())
    data[56] ^= 1
    with pytest.raises(IncorrectChecksum):
        pyardrone_options(bytes(data))
    with pytest.raises(nd.ChecksumMismatch):
        nd.decode(bytes(data))
    real = (VECTORS / 'node_ar_drone_full_capture.bin').read_bytes()
    with pytest.raises(InvalidSize):  # pyardrone insists on the 12-byte SDK struct for tag 27
        pyardrone_options(real)
    assert len(nd.decode(real).options) == 28
    # Without the 216-byte block both agree on everything else in the real packet.
    nav = nd.decode(real)
    trimmed = nd.encode(
        nav.state,
        nav.sequence,
        [(o.tag, o.raw) for o in nav.options.values() if o.tag != 27],
        vision_flag=nav.vision_flag,
    )
    assert ours_options(trimmed) == pyardrone_options(trimmed)


def test_pyardrone_clients_fly_the_emulator_and_decode_its_navdata():
    """pyardrone's own AT and navdata clients against the emulator over UDP."""
    import time

    from pyardrone.at import ATClient, CONFIG, CTRL, REF
    from pyardrone.navdata import NavDataClient

    from ardrone_driver.conversions import flight_state
    from ardrone_driver.loopback import LoopbackEmulator

    class RecordingClient(NavDataClient):
        def navdata_received(self, data):
            self.raw = getattr(self, 'raw', [])
            self.raw.append(bytes(data))
            super().navdata_received(data)

    with LoopbackEmulator() as emu:
        nav = RecordingClient('127.0.0.1', emu.ports['navdata'])
        cmd = ATClient('127.0.0.1', emu.ports['at'], watchdog_interval=0.03)
        nav.connect()
        cmd.connect()
        try:
            cmd.send(CONFIG('general:navdata_demo', True))
            deadline = time.monotonic() + 5
            while time.monotonic() < deadline and not any(nd.decode(r).demo for r in getattr(nav, 'raw', [])):
                time.sleep(0.02)
            cmd.send(CTRL(CTRL.mode.ACK_CONTROL_MODE))
            states = []
            deadline = time.monotonic() + 5
            while time.monotonic() < deadline and FS.TAKING_OFF not in states:
                cmd.send(REF(REF.input.start))
                time.sleep(0.03)
                states = [flight_state(nd.decode(r)) for r in nav.raw]
            assert FS.TAKING_OFF in states
            for _ in range(15):
                cmd.send(REF(REF.input.start))
                time.sleep(0.03)
            assert nav.navdata.demo.ctrl_state >> 16 in (6, 4)  # pyardrone sees it too
            assert len(nav.raw) > 5 and all(ours_options(r) == pyardrone_options(r) for r in nav.raw)
            assert emu.protocol.stats.sequence_dropped == 0 and emu.protocol.stats.malformed == 0
        finally:
            cmd.close()
            nav.close()

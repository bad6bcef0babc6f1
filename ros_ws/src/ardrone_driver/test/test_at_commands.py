"""AT encoder against the spec's vectors (docs/protocols/ardrone2.md §6.1, §6.2) and the
drone-side parser."""

import math

import pytest

from ardrone_driver import at_commands as at

FLOAT_TABLE = [
    (0.0, 0),
    (0.05, 1028443341),
    (0.1, 1036831949),
    (-0.1, -1110651699),
    (0.25, 1048576000),
    (0.5, 1056964608),
    (-0.5, -1090519040),
    (0.75, 1061158912),
    (-0.75, -1086324736),
    (-0.8, -1085485875),
    (1.0, 1065353216),
    (-1.0, -1082130432),
]


@pytest.mark.parametrize('value, expected', FLOAT_TABLE)
def test_float_encoding_table(value, expected):
    assert at.float_to_int(value) == expected
    assert at.int_to_float(expected) == pytest.approx(value, abs=1e-7)


def test_negative_zero_is_normalised_and_nonfinite_rejected():
    assert at.float_to_int(-0.0) == 0
    assert at.int_to_float(-2147483648) == 0.0 and math.copysign(1, at.int_to_float(-2147483648)) < 0
    for bad in (math.nan, math.inf, -math.inf):
        with pytest.raises(at.ATError):
            at.float_to_int(bad)
    with pytest.raises(at.ATError):
        at.float_to_int(1e39)


VECTORS = [
    (at.pcmd(gaz=0.5), 5, b'AT*PCMD=5,1,0,0,1056964608,0\r'),
    (at.pcmd(roll=-0.1, pitch=0.25, yaw=-0.75), 6, b'AT*PCMD=6,1,-1110651699,1048576000,0,-1086324736\r'),
    (at.pcmd_mag(pitch=-0.5), 7, b'AT*PCMD_MAG=7,1,0,-1090519040,0,0,0,0\r'),
    (at.ref(), 1, b'AT*REF=1,290717696\r'),
    (at.ref(takeoff=True), 2, b'AT*REF=2,290718208\r'),
    (at.ref(emergency=True), 3, b'AT*REF=3,290717952\r'),
    (at.config('general:navdata_demo', True), 4, b'AT*CONFIG=4,"general:navdata_demo","TRUE"\r'),
    (at.config_ids('ad1efdac', '992f7f4f', '510acf97'), 8, b'AT*CONFIG_IDS=8,"ad1efdac","992f7f4f","510acf97"\r'),
    (at.ctrl(at.CtrlMode.ACK), 9, b'AT*CTRL=9,5,0\r'),
    (at.comwdg(), 10, b'AT*COMWDG=10\r'),
    (at.ftrim(), 11, b'AT*FTRIM=11\r'),
    (at.calib(0), 12, b'AT*CALIB=12,0\r'),
]


@pytest.mark.parametrize('command, seq, expected', VECTORS)
def test_spec_byte_vectors(command, seq, expected):
    encoded = command.encode(seq)
    assert encoded == expected
    assert len(encoded) == len(expected)


def test_spec_vector_lengths():
    lengths = [len(c.encode(s)) for c, s, _ in VECTORS]
    assert lengths == [29, 49, 38, 19, 19, 19, 42, 49, 14, 13, 12, 14]


def test_hover_and_flags():
    assert at.hover().encode(3) == b'AT*PCMD=3,0,0,0,0,0\r'
    assert at.pcmd(progressive=True, combined_yaw=True).encode(1) == b'AT*PCMD=1,3,0,0,0,0\r'
    assert at.pcmd_mag(absolute=True, psi=0.5).encode(1) == b'AT*PCMD_MAG=1,5,0,0,0,0,1056964608,0\r'


def test_pcmd_mag_is_a_pcmd_followed_by_the_heading():
    piloting = {'roll': -0.1, 'pitch': 0.25, 'gaz': 0.5, 'yaw': -0.75, 'combined_yaw': True}
    mag = at.pcmd_mag(psi=-0.25, psi_accuracy=0.5, absolute=True, **piloting)
    assert mag.args[1:5] == at.pcmd(**piloting).args[1:5]
    assert mag.encode(9) == (b'AT*PCMD_MAG=9,7,-1110651699,1048576000,1056964608,-1086324736,-1098907648,1056964608\r')
    assert at.pcmd_mag(progressive=False).encode(2) == b'AT*PCMD_MAG=2,0,0,0,0,0,0,0\r'
    for bad in ({'psi': 1.5}, {'psi_accuracy': math.inf}, {'roll': -2.0}):
        with pytest.raises(at.ATError):
            at.pcmd_mag(**bad)
    with pytest.raises(TypeError):
        at.pcmd_mag(throttle=0.1)


def test_config_values_and_bad_arguments():
    assert at.config('control:control_vz_max', 700).encode(1) == b'AT*CONFIG=1,"control:control_vz_max","700"\r'
    assert at.config('control:euler_angle_max', 0.21).encode(1) == b'AT*CONFIG=1,"control:euler_angle_max","0.21"\r'
    assert at.config('general:navdata_demo', False).encode(1).endswith(b'"FALSE"\r')
    with pytest.raises(at.ATError):
        at.config('control:x', 'a"b').encode(1)
    with pytest.raises(at.ATError):
        at.config('nokey', 1)
    with pytest.raises(at.ATError):
        at.config('control:x', math.nan)
    with pytest.raises(at.ATError):
        at.pcmd(roll=1.5)
    with pytest.raises(at.ATError):
        at.pcmd(gaz=math.nan)
    with pytest.raises(at.ATError):
        at.config_ids('xyz', '992f7f4f', '510acf97')


def test_sequence_numbering_and_reset():
    enc = at.ATEncoder()
    assert enc.encode(at.comwdg()) == b'AT*COMWDG=1\r'
    assert enc.encode(at.ref()) == b'AT*REF=2,290717696\r'
    assert enc.last_sequence == 2
    enc.reset()
    assert enc.encode(at.ftrim()) == b'AT*FTRIM=1\r'
    enc._last = 2**31 - 1
    assert enc.next_sequence() == 1  # int32 wrap restarts at the resetting value 1


def test_batching_respects_datagram_limit_and_never_splits():
    enc = at.ATEncoder()
    commands = [at.pcmd(roll=-0.1, pitch=0.25, yaw=-0.75) for _ in range(60)]
    grams = enc.datagrams(commands)
    assert len(grams) > 1
    assert all(len(g) <= at.MAX_DATAGRAM for g in grams)
    parsed = [c for g in grams for c in at.parse_datagram(g)[0]]
    assert [c.seq for c in parsed] == list(range(1, 61))  # nothing lost, order kept
    assert all(g.endswith(b'\r') for g in grams)
    small = at.ATEncoder().datagrams([at.ref(), at.pcmd()])
    assert small == [b'AT*REF=1,290717696\rAT*PCMD=2,1,0,0,0,0\r']


def test_parse_datagram_roundtrip_and_malformed():
    data = at.encode_commands(
        [at.ref(takeoff=True), at.pcmd(gaz=-0.5), at.config('general:navdata_demo', 'TRUE'), at.ctrl(5)], first_seq=7
    )
    cmds, bad = at.parse_datagram(data)
    assert bad == 0
    assert [c.name for c in cmds] == ['REF', 'PCMD', 'CONFIG', 'CTRL']
    assert cmds[0].args == (290718208,) and cmds[0].seq == 7
    assert cmds[1].float_arg(3) == -0.5
    assert cmds[2].args == ('general:navdata_demo', 'TRUE')
    junk = b'AT*PCMD=1,1,0\rHELLO\rAT*REF=x,1\rAT*CONFIG=2,"a:b",3\rAT*COMWDG=3\r'
    cmds, bad = at.parse_datagram(junk)
    assert [c.name for c in cmds] == ['COMWDG'] and bad == 4
    assert at.parse_datagram(b'A' * 1025) == ([], 1)
    # node-ar-drone numbers from 0 and omits the REF base bits: still parsed.
    cmds, bad = at.parse_datagram(b'AT*CTRL=0,5,0\rAT*REF=1,0\r')
    assert bad == 0 and cmds[0].seq == 0 and cmds[1].args == (0,)

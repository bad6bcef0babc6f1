"""Navdata decoder/encoder against the spec's vectors (docs/protocols/ardrone2.md §6.3), a real
2120-byte full-mode AR.Drone 2.0 capture (node-ar-drone's test fixture, expected values from its
unit test) and round trips of every option block."""

import hashlib
import random
import struct
from pathlib import Path

import pytest

from ardrone_driver import navdata as nd
from ardrone_driver.navdata_options import CHECKSUM_TAG, LAYOUTS, default_fields, parse_layouts

VECTORS = Path(__file__).parent / 'vectors'


def vector(name):
    return (VECTORS / name).read_bytes()


def test_demo_example_vector():
    data = vector('navdata_demo_example.bin')
    assert hashlib.sha256(data).hexdigest().startswith('16808444')
    nav = nd.decode(data)
    assert nav.state == 0x401 and nav.has(nd.DroneState.FLY) and nav.has(nd.DroneState.NAVDATA_DEMO)
    assert nav.sequence == 42 and nav.vision_flag == 1 and nav.checksum == 2441
    demo = nav.demo
    assert nav.control_state == nd.ControlState.HOVERING and demo['ctrl_state'] & 0xFFFF == 0
    assert demo['vbat_flying_percentage'] == 87
    assert (demo['theta'], demo['phi'], demo['psi']) == (1000.0, -2000.0, 90000.0)
    assert demo['altitude'] == 1200
    assert (demo['vx'], demo['vy'], demo['vz']) == (10.0, -20.0, 0.0)
    assert nd.reencode(nav) == data
    # Flip one payload bit: checksum error (node: "expected 2442, got 2441").
    bad = bytearray(data)
    bad[56] ^= 1  # num_frames 0 → 1
    with pytest.raises(nd.ChecksumMismatch, match='computed 2442, packet says 2441'):
        nd.decode(bytes(bad))
    assert nd.decode(bytes(bad), verify_checksum=False).demo['num_frames'] == 1


def test_demo_example_built_by_encoder_is_byte_identical():
    fields = default_fields(0)
    fields.update(
        ctrl_state=4 << 16,
        vbat_flying_percentage=87,
        theta=1000.0,
        phi=-2000.0,
        psi=90000.0,
        altitude=1200,
        vx=10.0,
        vy=-20.0,
        vz=0.0,
    )
    assert nd.encode(0x401, 42, [(0, fields)], vision_flag=1) == vector('navdata_demo_example.bin')


@pytest.mark.parametrize(
    'name, state, cks',
    [
        ('navdata_bootstrap_example.bin', 0x40000800, 515),
        ('forum_bootstrap_capture.bin', 0x4F800C10, 678),
    ],
)
def test_bootstrap_vectors(name, state, cks):
    data = vector(name)
    nav = nd.decode(data)
    assert nav.state == state and nav.sequence == 1 and nav.options == {} and nav.checksum == cks
    assert nav.bootstrap and nav.demo is None
    assert nd.encode(state, 1) == data


def test_real_full_mode_capture():
    data = vector('node_ar_drone_full_capture.bin')
    assert len(data) == 2120
    nav = nd.decode(data)
    assert nav.state == 0x4F8000D0 and nav.sequence == 300711 and nav.vision_flag == 1
    assert nd.state_names(nav.state) == [
        'ALTITUDE',
        'COMMAND',
        'CAMERA',
        'PIC_VERSION',
        'ATCODEC_THREAD_ON',
        'NAVDATA_THREAD_ON',
        'VIDEO_THREAD_ON',
        'ACQ_THREAD_ON',
        'COM_WATCHDOG',
    ]
    assert list(nav.options)[:3] == ['demo', 'time', 'raw_measures']
    assert len(nav.options) == 28
    # Every SDK-size option matches except tag 27 (216-byte GPS block of firmware 2.4).
    assert nav.size_mismatches == (27,) and nav.options['gps'].size == 216 and nav.options['gps'].fields == {}
    demo = nav.demo
    assert nav.control_state == nd.ControlState.LANDED
    assert demo['vbat_flying_percentage'] == 50
    assert demo['theta'] / 1000 == 2.974 and demo['phi'] / 1000 == 0.55 and demo['psi'] / 1000 == 1.933
    assert demo['vx'] == pytest.approx(0.0585307739675045, rel=1e-12)
    assert demo['vy'] == pytest.approx(-0.8817979097366333, rel=1e-12)
    t = nav.fields('time')['time']
    assert (t >> 21) + (t & 0x1FFFFF) / 1e6 == pytest.approx(362.979125)
    raw = nav.fields('raw_measures')
    assert raw['raw_accs'] == (2040, 2036, 2528) and raw['raw_gyros'] == (-23, 15, 0)
    assert raw['vbat_raw'] == 11686 and raw['us_association_echo'] == 3758 and raw['sum_echo'] == 3539193
    assert raw['alt_temp_raw'] == 243
    phys = nav.fields('phys_measures')
    assert phys['accs_temp'] == pytest.approx(45.309303283691406) and phys['gyro_temp'] == 55738
    assert phys['phys_accs'][2] == pytest.approx(-942.5283203125)
    assert nav.fields('euler_angles') == {'theta_a': 4866.0, 'phi_a': 2024.0}
    assert nav.fields('trims')['euler_angles_trim_theta'] == pytest.approx(3028.916015625)
    assert nav.fields('pwm')['sat_motor'] == (255, 255, 255, 255)
    alt = nav.fields('altitude')
    assert alt['altitude_vision'] == 243 and alt['altitude_raw'] == 243
    assert nav.fields('vision_raw')['vision_tx_raw'] == pytest.approx(1.3266397714614868)
    vision = nav.fields('vision')
    assert vision['vision_state'] == 2 and vision['altitude_capture'] == 243
    assert vision['body_v'][2] == pytest.approx(0.011505687609314919)
    assert nav.fields('watchdog')['watchdog'] == 4822
    video = nav.fields('video_stream')
    assert video['frame_size'] == 4597 and video['frame_number'] == 46105
    assert nav.fields('pressure_raw') == {'up': 39148, 'ut': 32556, 'temperature_meas': 435, 'pression_meas': 101586}
    mag = nav.fields('magneto')
    assert (mag['mx'], mag['my'], mag['mz']) == (30, -56, 80)
    assert mag['magneto_raw'] == (189.0, -100.8984375, -278.4375)
    assert nd.reencode(nav) == data


def test_unknown_tags_and_odd_sizes_are_tolerated():
    demo = default_fields(0)
    demo['altitude'] = 777
    bigger_demo = nd.encode(
        0,
        5,
        [
            (0, struct.pack('<II', 0, 0) + b'\0' * 140 + b'EXTRA'),
            (99, b'\x01\x02\x03'),
            (1, {'time': 5}),
            (27, b'\0' * 212),
        ],
    )
    nav = nd.decode(bigger_demo)
    assert nav.unknown_tags == (99,) and nav.options['unknown_99'].raw == b'\x01\x02\x03'
    assert nav.size_mismatches == (0, 27)
    assert nav.demo is not None and nav.demo['altitude'] == 0  # known prefix decoded
    assert nav.fields('time') == {'time': 5}
    short_demo = nd.decode(nd.encode(0, 6, [(0, b'\0' * 20)]))
    assert short_demo.demo is None and short_demo.options['demo'].raw == b'\0' * 20
    assert nd.reencode(nav) == bigger_demo


def rechecksum(packet: bytearray) -> bytes:
    struct.pack_into('<I', packet, len(packet) - 4, nd.checksum(packet[:-8]))
    return bytes(packet)


def test_structural_errors():
    good = nd.encode(0, 1, [(1, {'time': 1})])
    with pytest.raises(nd.Truncated):
        nd.decode(good[:20])
    with pytest.raises(nd.BadMagic):
        nd.decode(b'\0' * 24)
    with pytest.raises(nd.MissingChecksum):
        nd.decode(good[:-8])
    zero = bytearray(good)
    struct.pack_into('<H', zero, 18, 0)
    with pytest.raises(nd.ChecksumMismatch):  # the trailing checksum is verified first
        nd.decode(bytes(zero))
    with pytest.raises(nd.BadOption):
        nd.decode(rechecksum(zero))
    longer = bytearray(good)
    struct.pack_into('<H', longer, 18, 400)
    with pytest.raises(nd.Truncated):
        nd.decode(rechecksum(longer))
    assert nd.try_decode(good[:20]) == (None, 'truncated')
    assert nd.decode(nd.encode(0, 1, magic=nd.NAVDATA_MAGIC_ALT)).magic == nd.NAVDATA_MAGIC_ALT


#: Floats of the random option fields: within ±1e6 (and rounded to float32).
FLOAT_BOUND = 1e6


@pytest.mark.parametrize('tag', sorted(t for t in LAYOUTS if t != CHECKSUM_TAG))
def test_every_option_block_round_trips(random_option_fields, tag):
    rng = random.Random(tag)
    fields = random_option_fields(tag, rng, FLOAT_BOUND)
    packet = nd.encode(0x400, 1234, [(tag, fields)])
    assert len(packet) == 16 + LAYOUTS[tag].size + 8
    nav = nd.decode(packet)
    opt = nav.options[LAYOUTS[tag].name]
    assert opt.size == LAYOUTS[tag].size and opt.size_matches
    assert opt.fields == fields
    assert nd.reencode(nav) == packet


def test_all_options_in_one_full_mode_packet(random_option_fields):
    rng = random.Random(7)
    specs = [(tag, random_option_fields(tag, rng, FLOAT_BOUND)) for tag in range(28)]
    packet = nd.encode(0x0F800000, 9, specs)
    nav = nd.decode(packet)
    assert [o.tag for o in nav.options.values()] == list(range(28))
    assert all(nav.options[LAYOUTS[t].name].fields == f for t, f in specs)


def test_sequence_filter():
    f = nd.SequenceFilter(restart_gap=100)
    assert [f.accept(s) for s in (5, 6, 6, 4, 8, 7, 9)] == [True, True, False, False, True, False, True]
    assert f.dropped == 3
    assert not f.accept(1)  # a small jump back is stale
    f.reset()
    assert f.accept(1)  # after a re-trigger any value starts the new session
    assert f.accept(500) and f.accept(2)  # a jump back beyond restart_gap is a drone restart


def test_error_kinds_are_declared_in_the_class_headers():
    errors = (nd.BadMagic, nd.Truncated, nd.BadOption, nd.MissingChecksum, nd.ChecksumMismatch)
    assert [e.kind for e in errors] == ['bad_magic', 'truncated', 'bad_option', 'missing_checksum', 'checksum']
    assert nd.NavdataError.kind == 'malformed' and all(issubclass(e, nd.NavdataError) for e in errors)
    assert issubclass(nd.NavdataError, ValueError)


def test_layout_table_rows():
    (a, b) = parse_layouts("""
7   trims  r:f theta:f
           phi:f
0xFFFF cks cks:I
""")
    assert (a.tag, a.name, a.fields, a.size) == (7, 'trims', (('r', 'f', 1), ('theta', 'f', 1), ('phi', 'f', 1)), 16)
    assert (b.tag, b.fields) == (CHECKSUM_TAG, (('cks', 'I', 1),))
    assert parse_layouts('2 raw raw_accs:3H gradient:h')[0].fields == (('raw_accs', 'H', 3), ('gradient', 'h', 1))


@pytest.mark.parametrize(
    'table, message',
    [
        ('   x:f', 'continuation line before the first option'),
        ('5 euler', 'option euler has no fields'),
        ('5 euler theta', "field 'theta' is not name:code"),
        ('5 euler theta:0f', "field 'theta:0f'"),
        ('5 euler theta:d', "field 'theta:d'"),
    ],
)
def test_layout_table_errors_name_the_row(table, message):
    with pytest.raises(ValueError, match=message):
        parse_layouts(table)

"""Property-based tests: random and mutated datagrams never crash the codecs; encode/decode are
inverse. Seeded via hypothesis' derandomize so runs are deterministic."""

import struct
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ardrone_driver import at_commands as at
from ardrone_driver import navdata as nd
from ardrone_driver.navdata_options import LAYOUTS

SETTINGS = settings(
    max_examples=200, derandomize=True, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow]
)
VECTORS = Path(__file__).parent / 'vectors'
SEEDS = [p.read_bytes() for p in sorted(VECTORS.glob('*.bin'))]


def _decode_never_raises_unexpectedly(data):
    try:
        nav = nd.decode(data)
    except nd.NavdataError:
        nav = None
    result, kind = nd.try_decode(data)
    assert (result is None) == (nav is None)
    assert (kind is None) == (result is not None)
    if result is not None:
        assert result.sequence == nav.sequence and list(result.options) == list(nav.options)


@SETTINGS
@given(st.binary(max_size=3000))
def test_random_bytes(data):
    _decode_never_raises_unexpectedly(data)


@SETTINGS
@given(st.binary(max_size=600))
def test_random_bytes_with_valid_magic(tail):
    _decode_never_raises_unexpectedly(struct.pack('<I', nd.NAVDATA_MAGIC) + tail)


@st.composite
def mutated(draw):
    base = bytearray(draw(st.sampled_from(SEEDS)))
    for _ in range(draw(st.integers(1, 8))):
        op = draw(st.sampled_from(['flip', 'set', 'cut', 'insert', 'delete']))
        if not base:
            break
        i = draw(st.integers(0, len(base) - 1))
        if op == 'flip':
            base[i] ^= 1 << draw(st.integers(0, 7))
        elif op == 'set':
            base[i] = draw(st.integers(0, 255))
        elif op == 'cut':
            del base[i:]
        elif op == 'insert':
            base[i:i] = draw(st.binary(min_size=1, max_size=16))
        else:
            del base[i : i + draw(st.integers(1, 16))]
    return bytes(base)


@SETTINGS
@given(mutated())
def test_mutated_real_packets(data):
    _decode_never_raises_unexpectedly(data)
    try:
        nd.decode(data, verify_checksum=False)
    except nd.NavdataError:
        pass


@SETTINGS
@given(mutated())
def test_mutated_packets_with_repaired_checksum(data):
    # Repairing the checksum drives the mutations past the checksum into the TLV walk.
    _decode_never_raises_unexpectedly(nd.with_checksum(data))


@SETTINGS
@given(
    st.lists(st.tuples(st.integers(0, 0xFFFE), st.binary(max_size=300)), max_size=12),
    st.integers(0, 2**32 - 1),
    st.integers(0, 2**32 - 1),
)
def test_arbitrary_options_round_trip(options, state, seq):
    packet = nd.encode(state, seq, options)
    nav = nd.decode(packet)
    assert nav.state == state and nav.sequence == seq
    assert [(o.tag, o.raw) for o in nav.options.values()] == options
    assert nd.reencode(nav) == packet


def _field_values(draw, layout):
    fields = {}
    for name, code, count in layout.fields:
        if code == 'f':
            elem = st.floats(width=32, allow_nan=False)
        else:
            bits = struct.calcsize(code) * 8
            elem = (
                st.integers(0, 2**bits - 1) if code.isupper() else st.integers(-(2 ** (bits - 1)), 2 ** (bits - 1) - 1)
            )
        fields[name] = tuple(draw(st.lists(elem, min_size=count, max_size=count))) if count > 1 else draw(elem)
    return fields


@SETTINGS
@given(st.data())
def test_known_option_fields_round_trip(data):
    tag = data.draw(st.sampled_from(sorted(t for t in LAYOUTS if t != 0xFFFF)))
    layout = LAYOUTS[tag]
    fields = _field_values(data.draw, layout)
    nav = nd.decode(nd.encode(0, 1, [(tag, fields)]))
    assert nav.options[layout.name].fields == fields


@SETTINGS
@given(st.binary(max_size=1100))
def test_at_parser_never_raises(data):
    commands, malformed = at.parse_datagram(data)
    assert malformed >= 0 and all(isinstance(c.seq, int) for c in commands)


@SETTINGS
@given(st.lists(st.floats(-1.0, 1.0, width=32), min_size=4, max_size=4), st.integers(1, 2**31 - 1))
def test_pcmd_round_trip(values, seq):
    cmds, bad = at.parse_datagram(at.pcmd(*values).encode(seq))
    assert bad == 0 and cmds[0].seq == seq
    assert [cmds[0].float_arg(i) for i in range(1, 5)] == [v + 0.0 for v in values]  # -0.0 → 0.0


@SETTINGS
@given(
    st.lists(
        st.sampled_from(
            [
                at.ref(),
                at.ref(takeoff=True),
                at.pcmd(0.1, -0.2, 0.3, 0.4),
                at.config('general:navdata_demo', True),
                at.comwdg(),
                at.ctrl(5),
            ]
        ),
        max_size=200,
    ),
    st.integers(64, 1024),
)
def test_batching_property(commands, limit):
    enc = at.ATEncoder(max_datagram=limit)
    grams = enc.datagrams(commands)
    assert all(len(g) <= limit for g in grams)
    parsed = [c for g in grams for c in at.parse_datagram(g)[0]]
    assert [c.name for c in parsed] == [c.name for c in commands]
    assert [c.seq for c in parsed] == list(range(1, len(commands) + 1))

"""Stream re-framing (§2.4): split/merged datagrams, junk, 5E 0D in payloads, counters, hypothesis."""

import random

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from x80sv_driver import protocol as p
from x80sv_driver.framing import StreamDecoder
from x80sv_driver.sensor_packets import MotorSensorData

ACK = p.ack(rid=p.RID_HOST)
# encoder 1 = 3422 = 0x0D5E: the payload contains 5E 0D (the tail-scanning parsers' failure, §2.1)
TRICKY = MotorSensorData(encoder_position=(3422, 0x025E), encoder_speed=(0x0D5E, 2)).encode()


def test_payload_containing_etx_and_stx_is_framed_by_length():
    assert b'\x5e\x0d' in TRICKY[6:-3] and b'\x5e\x02' in TRICKY[6:-3]
    packets = StreamDecoder().feed(TRICKY)
    assert [pk.encode() for pk in packets] == [TRICKY]


def test_several_packets_per_datagram_and_split_packets():
    stream = (ACK + TRICKY + p.ack(rid=0)) * 5
    for chunk in (1, 2, 7, 33, 1000):
        dec = StreamDecoder()
        out = []
        for i in range(0, len(stream), chunk):
            out += dec.feed(stream[i : i + chunk])
        assert [pk.encode() for pk in out] == [ACK, TRICKY, ACK] * 5
        assert dec.rejected_bytes == 0 and dec.pending == 0


def test_garbage_between_packets_is_counted():
    dec = StreamDecoder()
    out = dec.feed(b'\x00' * 65 + ACK + b'junk\x5e' + TRICKY + b'\x5e\x02\x00')
    assert [pk.encode() for pk in out] == [ACK, TRICKY]
    assert dec.counters['garbage_bytes'] == 65 + 5
    assert dec.pending == 3  # a possible header start is kept
    assert dec.rejected_bytes == 70


def test_bad_crc_and_bad_etx_are_counted_and_resynchronised():
    bad_crc = bytearray(ACK)
    bad_crc[7] ^= 0xFF
    bad_etx = bytearray(ACK)
    bad_etx[-1] = 0x13  # IUS's ETX1 mistake (§2.2)
    dec = StreamDecoder()
    out = dec.feed(bytes(bad_crc) + bytes(bad_etx) + TRICKY)
    assert [pk.encode() for pk in out] == [TRICKY]
    assert dec.counters['bad_crc'] == 1 and dec.counters['bad_etx'] == 1
    assert dec.rejected_bytes == 2 * len(ACK)


def test_false_stx_inside_junk_does_not_hold_back_the_next_packet():
    # a 5E 02 with LEN 255 in front of a complete real packet: skipped at once, not after 264 bytes
    dec = StreamDecoder()
    out = dec.feed(b'\x5e\x02\x00\x00\x7b\xff' + ACK)
    assert [pk.encode() for pk in out] == [ACK]
    assert dec.counters['bad_length'] == 1 and dec.pending == 0


def test_genuinely_split_packet_waits_for_its_tail():
    dec = StreamDecoder()
    assert dec.feed(TRICKY[:20]) == []
    assert dec.pending == 20
    assert [pk.encode() for pk in dec.feed(TRICKY[20:])] == [TRICKY]
    assert dec.counters['bad_length'] == 0


def test_rid_filter():
    dec = StreamDecoder(accept_rids={p.RID_HOST})
    out = dec.feed(p.ack() + ACK)  # rid 1 (host-bound to robot) + rid 0
    assert [pk.rid for pk in out] == [0]
    assert dec.counters['bad_rid'] == 1


def test_random_mutations_recover_all_intact_packets():
    rng = random.Random(11)
    frames = [ACK, TRICKY, p.motor_command_all('velocity', [-283, 283]), p.stream_request(125)]
    for _ in range(200):
        chosen = [rng.choice(frames) for _ in range(6)]
        damaged = rng.randrange(6)
        parts = []
        for i, f in enumerate(chosen):
            f = bytearray(f)
            if i == damaged:
                f[rng.randrange(2, len(f))] ^= 1 << rng.randrange(8)
            parts.append(bytes(rng.randrange(256) for _ in range(rng.randrange(4))) + bytes(f))
        out = StreamDecoder().feed(b''.join(parts))
        intact = [f for i, f in enumerate(chosen) if i != damaged]
        got = [pk.encode() for pk in out]
        # every intact frame is recovered in order (a junk prefix can at most add frames)
        it = iter(got)
        assert all(any(g == f for g in it) for f in intact)


def _valid(pk) -> bool:
    body = bytes((pk.rid, pk.reserved, pk.did, len(pk.data))) + pk.data
    return pk.encode()[-3] == p.crc8_bitwise(body) and len(pk.data) <= 255


@settings(
    max_examples=300, deadline=None, database=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
@given(st.lists(st.binary(max_size=80), max_size=8))
def test_random_bytes_never_raise_and_never_yield_bad_packets(chunks):
    dec = StreamDecoder()
    for chunk in chunks:
        for pk in dec.feed(chunk):
            assert _valid(pk)
    assert dec.rejected_bytes + dec.bytes_delivered + dec.pending == dec.bytes_in


frames = st.sampled_from(
    [
        ACK,
        TRICKY,
        p.ack(),
        p.motor_command_all('velocity', [-100, 100], 1000),
        p.set_pid('velocity', 0, 15, 0, 0),
        p.stream_request(124, 10),
    ]
)


@settings(
    max_examples=300, deadline=None, database=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
@given(st.lists(frames, min_size=1, max_size=6), st.data())
def test_mutated_streams_never_yield_bad_packets(packet_list, data):
    stream = bytearray(b''.join(packet_list))
    for _ in range(data.draw(st.integers(0, 6))):
        op = data.draw(st.sampled_from(['flip', 'insert', 'delete']))
        at = data.draw(st.integers(0, len(stream)))
        if op == 'flip' and at < len(stream):
            stream[at] ^= data.draw(st.integers(1, 255))
        elif op == 'insert':
            stream[at:at] = data.draw(st.binary(min_size=1, max_size=5))
        elif op == 'delete':
            del stream[at : at + data.draw(st.integers(1, 5))]
    cuts = sorted(data.draw(st.lists(st.integers(0, len(stream)), max_size=4)))
    dec = StreamDecoder()
    prev = 0
    for cut in cuts + [len(stream)]:
        for pk in dec.feed(bytes(stream[prev:cut])):
            assert _valid(pk)
            try:
                p.parse_command(pk)  # typed decoding may refuse, never crash otherwise
            except p.ProtocolError:
                pass
        prev = cut


@settings(max_examples=200, deadline=None, database=None, derandomize=True)
@given(st.lists(frames, min_size=1, max_size=6), st.lists(st.integers(1, 40), min_size=1, max_size=10))
def test_unmutated_streams_decode_exactly_whatever_the_split(packet_list, sizes):
    stream = b''.join(packet_list)
    dec = StreamDecoder()
    out, pos, i = [], 0, 0
    while pos < len(stream):
        n = sizes[i % len(sizes)]
        out += dec.feed(stream[pos : pos + n])
        pos += n
        i += 1
    assert [pk.encode() for pk in out] == packet_list


def crafted_datagram(size=65507, length=255) -> bytes:
    """The most candidate frames with a matching ETX (and a wrong CRC) that fit in ``size`` bytes:
    a frame-by-frame CRC check costs up to 259 table steps per candidate."""
    buf = bytearray(size)
    fixed = bytearray(size)
    HEADER = 6
    for i in range(0, size - length - 9):
        need = (
            (i, 0x5E),
            (i + 1, 0x02),
            (i + 2, 0x01),
            (i + 5, length),
            (i + HEADER + length + 1, 0x5E),
            (i + HEADER + length + 2, 0x0D),
        )
        if all(not fixed[k] or buf[k] == v for k, v in need):
            for k, v in need:
                buf[k], fixed[k] = v, 1
    return bytes(buf)


def test_crafted_datagram_costs_linear_work():
    """Issue 16 item 3: 10,833 false candidates in 64 KB cost 2.7 M CRC steps (181 ms) before."""
    data = crafted_datagram()
    dec = StreamDecoder(accept_rids={p.RID_PMS5005})
    out = dec.feed(data)
    assert dec.counters['bad_crc'] > 10_000
    assert dec.crc_steps <= len(data)  # each byte stepped through the CRC at most once
    assert all(pk.encode() in data for pk in out)
    assert dec.pending < 264 and [pk.encode() for pk in dec.feed(p.ack())] == [p.ack()]  # and resynchronises

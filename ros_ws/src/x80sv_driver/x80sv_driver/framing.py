"""Byte-stream re-framing of PMS5005 frames (spec §2.4), with rejection counters.

UDP payloads are treated as a stream: a datagram may hold several frames, part of one, padding
or junk. Frames are located by ``5E 02``, sized by LENGTH (never by scanning for ``5E 0D``, which
may occur inside DATA) and accepted only when ETX and CRC both match. A failed candidate costs
one byte and the search resumes right after its STX, so a real frame hidden behind a false STX
is still found. Every rejected byte and candidate is counted by reason.

A candidate whose LENGTH reaches past the buffered bytes normally means "wait for the rest".
But a corrupted LENGTH (or a false ``5E 02`` in junk) would then hold back the frames behind it
until up to 264 bytes arrived; so when a complete, valid frame already starts later inside the
incomplete candidate, the candidate is judged bogus (``bad_length``) and skipped at once.

The work per datagram is linear in its size. A crafted datagram can hold a candidate with a
matching ETX every few bytes; checking each CRC byte by byte would cost up to 259 table steps per
candidate (181 ms for 64 KB). CRC-8 with init 0 is linear over GF(2), so the CRC of any slice
follows in O(1) from running CRC states at its ends: crc(b[i:j]) = S[j] ^ Z[j − i][S[i]], with S
the prefix states (each buffered byte stepped once per feed) and Z[k] the state map of k zero
bytes. The look-ahead for a complete frame inside an incomplete candidate remembers its answer,
so it scans the tail once per feed, not once per candidate.
"""

from __future__ import annotations

from collections import Counter

from .protocol import CRC_TABLE, ETX, HEADER_SIZE, OVERHEAD, STX, Packet

REASONS = ('garbage_bytes', 'bad_crc', 'bad_etx', 'bad_rid', 'bad_length')
MAX_CRC_SPAN = HEADER_SIZE - 2 + 255  # RID … last DATA byte of the longest frame


def _zero_maps() -> list[bytes]:
    """``Z[k][s]``: the CRC state after k zero bytes fed from state s (k = 0 … MAX_CRC_SPAN)."""
    maps = [bytes(range(256))]
    for _ in range(MAX_CRC_SPAN):
        maps.append(bytes(CRC_TABLE[s] for s in maps[-1]))
    return maps


ZERO_MAPS = _zero_maps()


class _PrefixCRC:
    """Running CRC-8 states over a buffer, extended on demand; ``crc(i, j)`` of ``buf[i:j]`` in O(1)."""

    __slots__ = ('buf', 'states', 'steps')

    def __init__(self, buf: bytearray):
        self.buf = buf
        self.states = [0]
        self.steps = 0

    def crc(self, i: int, j: int) -> int:
        states = self.states
        if len(states) <= j:
            state = states[-1]
            table = CRC_TABLE
            start = len(states) - 1
            for byte in self.buf[start:j]:
                state = table[state ^ byte]
                states.append(state)
            self.steps += j - start
        return states[j] ^ ZERO_MAPS[j - i][states[i]]


class StreamDecoder:
    """Feed bytes in, get verified :class:`Packet` s out.

    ``accept_rids``: RIDs delivered (the host accepts 0, the emulator 1); others are dropped and
    counted as ``bad_rid``. ``None`` accepts any. Memory is bounded: after :meth:`feed` the buffer
    holds at most one incomplete candidate (< 264 bytes).
    """

    def __init__(self, accept_rids=None):
        self.accept_rids = None if accept_rids is None else frozenset(accept_rids)
        self._buf = bytearray()
        self.counters: Counter = Counter({reason: 0 for reason in REASONS})
        self.packets = 0
        self.bytes_in = 0
        self.bytes_delivered = 0
        self.crc_steps = 0  # bytes stepped through the CRC table (work done, for tests)
        self._lookahead = None

    @property
    def rejected_bytes(self) -> int:
        """Bytes consumed without being delivered in a packet (junk, broken or foreign frames)."""
        return self.bytes_in - self.bytes_delivered - len(self._buf)

    @property
    def pending(self) -> int:
        return len(self._buf)

    def reset(self):
        """Forget a partial frame (after a reconnection); its bytes count as garbage."""
        self.counters['garbage_bytes'] += len(self._buf)
        self._buf.clear()

    def feed(self, data: bytes) -> list[Packet]:
        self.bytes_in += len(data)
        buf = self._buf
        buf += data
        out: list[Packet] = []
        counters = self.counters
        prefix = _PrefixCRC(buf)
        self._lookahead = None
        pos = 0
        end = len(buf)
        while True:
            start = buf.find(STX, pos)
            if start < 0:
                # keep a trailing 5E: it may be the first half of the next STX
                keep = 1 if end > pos and buf[end - 1] == 0x5E else 0
                counters['garbage_bytes'] += end - pos - keep
                pos = end - keep
                break
            counters['garbage_bytes'] += start - pos
            pos = start
            if end - pos < HEADER_SIZE:
                break
            length = buf[pos + 5]
            total = length + OVERHEAD
            if end - pos < total:
                if self._complete_frame_after(pos + 1, end, prefix):
                    counters['bad_length'] += 1
                    pos += 1
                    continue
                break
            crc_at = pos + HEADER_SIZE + length
            if buf[crc_at + 1 : crc_at + 3] != ETX:
                counters['bad_etx'] += 1
                pos += 1
                continue
            if prefix.crc(pos + 2, crc_at) != buf[crc_at]:
                counters['bad_crc'] += 1
                pos += 1
                continue
            rid = buf[pos + 2]
            if self.accept_rids is not None and rid not in self.accept_rids:
                counters['bad_rid'] += 1
            else:
                out.append(
                    Packet(
                        rid=rid, did=buf[pos + 4], data=bytes(buf[pos + HEADER_SIZE : crc_at]), reserved=buf[pos + 3]
                    )
                )
                self.packets += 1
                self.bytes_delivered += total
            pos += total
        self.crc_steps += prefix.steps
        del buf[:pos]
        return out

    def _complete_frame_after(self, pos: int, end: int, prefix: _PrefixCRC) -> bool:
        """Whether a complete, valid frame starts at or after ``pos`` (before ``end``).

        The first such start found is remembered for the rest of the feed: candidates are tried
        at increasing positions, so later calls answer from it without scanning again."""
        found = self._lookahead
        if found is not None:
            searched_from, start = found
            if start is not None and start >= pos:
                return True
            if start is None and searched_from <= pos:
                return False
        buf = self._buf
        first = pos
        while True:
            pos = buf.find(STX, pos, end)
            if pos < 0 or end - pos < OVERHEAD:
                self._lookahead = (first, None)
                return False
            crc_at = pos + HEADER_SIZE + buf[pos + 5]
            if crc_at + 3 <= end and buf[crc_at + 1 : crc_at + 3] == ETX and prefix.crc(pos + 2, crc_at) == buf[crc_at]:
                self._lookahead = (first, pos)
                return True
            pos += 1

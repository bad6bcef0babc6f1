"""The impairment queue both emulators share: exact orders, seeded counts, validation, options."""

import argparse
import random

import pytest

from robot_common.impairment import Impairment, ImpairmentQueue, add_impairment_arguments, impairments_from_args


def datagrams(n):
    return [bytes([i, 0xAA, 0x55, i]) for i in range(n)]


def test_no_impairment_releases_everything_at_once_in_order():
    q = ImpairmentQueue()
    for i, d in enumerate(datagrams(5)):
        assert q.push(1.0, d, meta=('127.0.0.1', i)) == 1
    assert q.next_release() == 1.0
    out = q.pop_due(1.0)
    assert [r.datagram for r in out] == datagrams(5) and [r.meta[1] for r in out] == [0, 1, 2, 3, 4]
    assert len(q) == 0 and q.next_release() is None and q.stats.released == 5
    assert q.stats.snapshot() == dict(submitted=5, lost=0, corrupted=0, duplicated=0, reordered=0, released=5)


def test_a_fixed_delay_holds_every_datagram_exactly_that_long():
    q = ImpairmentQueue(Impairment(delay=0.185))
    q.push(0.0, b'a')
    q.push(0.01, b'b')
    assert q.pop_due(0.184) == [] and q.next_release() == pytest.approx(0.185)
    assert [r.datagram for r in q.pop_due(0.185)] == [b'a']
    assert [r.datagram for r in q.pop_due(0.195)] == [b'b']


def test_a_reordered_datagram_is_overtaken_by_the_ones_within_its_hold():
    imp = Impairment(reorder=1.0, reorder_delay=0.05)
    q = ImpairmentQueue(imp)
    q.push(0.00, b'A')  # held until 0.05
    imp.reorder = 0.0
    q.push(0.01, b'B')
    q.push(0.06, b'C')
    assert [r.datagram for r in q.pop_due(1.0)] == [b'B', b'A', b'C']
    assert q.stats.reordered == 1


def test_loss_draws_one_number_per_datagram_and_nothing_else():
    """A seed gives the same losses whatever else is configured at zero: the exact count is that
    of a bare Random with the same seed."""
    q = ImpairmentQueue(Impairment(loss=0.3, delay=0.1), seed=7)
    reference = random.Random(7)
    expected_kept = [d for d in datagrams(200) if not reference.random() < 0.3]
    for d in datagrams(200):
        q.push(0.0, d)
    kept = [r.datagram for r in q.pop_due(0.1)]
    assert kept == expected_kept
    assert q.stats.lost == 200 - len(expected_kept) and q.stats.submitted == 200
    assert 40 < q.stats.lost < 80


def test_duplicates_are_released_twice_and_counted():
    q = ImpairmentQueue(Impairment(duplicate=1.0))
    for d in datagrams(3):
        assert q.push(0.0, d) == 2
    assert [r.datagram for r in q.pop_due(0.0)] == [d for d in datagrams(3) for _ in range(2)]
    assert q.stats.duplicated == 3 and q.stats.released == 6


def test_corruption_replaces_one_to_three_bytes_and_keeps_the_length():
    q = ImpairmentQueue(Impairment(corrupt=1.0), seed=3)
    original = bytes(range(64))
    for _ in range(50):
        q.push(0.0, original)
    q.push(0.0, b'')  # nothing to corrupt
    out = [r.datagram for r in q.pop_due(0.0)]
    changed = [sum(a != b for a, b in zip(d, original, strict=True)) for d in out[:-1]]
    assert all(len(d) == 64 for d in out[:-1]) and out[-1] == b''
    assert all(0 <= c <= 3 for c in changed) and sum(c > 0 for c in changed) >= 45
    assert q.stats.corrupted == 50


def test_jitter_stays_within_its_bound_and_the_same_seed_repeats_the_run():
    def run(seed):
        q = ImpairmentQueue(
            Impairment(delay=0.02, jitter=0.01, loss=0.1, duplicate=0.1, reorder=0.1, corrupt=0.1), seed=seed
        )
        released = []
        for i, d in enumerate(datagrams(100)):
            q.push(i * 0.005, d)
            released += [(i, r.datagram) for r in q.pop_due(i * 0.005)]
        return released + [(None, r.datagram) for r in q.pop_due(10.0)], q.stats

    first, stats = run('5:sensors')
    again, stats_again = run('5:sensors')
    other, _ = run('6:sensors')
    assert first == again and first != other and stats == stats_again  # the same counts, too
    assert stats.released == stats.submitted - stats.lost + stats.duplicated
    q = ImpairmentQueue(Impairment(delay=0.02, jitter=0.01), seed=1)
    for _ in range(100):
        q.push(0.0, b'x')
    assert q.pop_due(0.0199) == [] and len(q.pop_due(0.03)) == 100


@pytest.mark.parametrize(
    'field,value',
    [
        ('loss', 1.5),
        ('reorder', -0.1),
        ('duplicate', float('nan')),
        ('delay', -1.0),
        ('jitter', float('inf')),
        ('delay', 11.0),
        ('reorder_delay', 6.0),
        ('corrupt', 'x'),
    ],
)
def test_bad_values_are_refused_with_one_line(field, value):
    with pytest.raises(ValueError, match=field):
        Impairment(**{field: value})
    imp = Impairment()
    with pytest.raises(ValueError, match=field):
        setattr(imp, field, value)  # also on a running emulator's impairment
    assert not imp.active


def test_the_command_line_options_of_both_directions():
    parser = argparse.ArgumentParser(prog='emu')
    add_impairment_arguments(parser, 'navdata', aliases={'--navdata-delay': 'delay'})
    commands, stream = impairments_from_args(
        parser.parse_args(
            [
                '--command-loss',
                '0.1',
                '--command-jitter',
                '0.02',
                '--navdata-delay',
                '0.3',
                '--reorder',
                '0.2',
                '--reorder-delay',
                '0.01',
                '--corrupt',
                '0.05',
                '--command-duplicate',
                '0.4',
            ]
        ),
        command_delay=0.185,
    )
    assert commands == Impairment(delay=0.185, jitter=0.02, loss=0.1, duplicate=0.4, reorder_delay=0.01)
    assert stream == Impairment(delay=0.3, reorder=0.2, reorder_delay=0.01, corrupt=0.05)
    assert stream.describe() == 'delay=0.3 reorder=0.2 corrupt=0.05 reorder_delay=0.01'
    assert Impairment().describe() == 'none'
    with pytest.raises(SystemExit):
        parser.parse_args(['--loss', '1.5'])
    with pytest.raises(SystemExit):
        parser.parse_args(['--command-delay', 'nan'])

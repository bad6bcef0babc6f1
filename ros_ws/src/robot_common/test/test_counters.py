import copy

import pytest

from robot_common.counters import EventCounters


class Drops(EventCounters):
    NAMES = ('lost', 'corrupted')


class Other(EventCounters):
    NAMES = 'lost'


def test_counts_start_at_zero_and_grow_by_name():
    d = Drops()
    assert d.snapshot() == {'lost': 0, 'corrupted': 0}
    assert d.count('lost') == 1 and d.count('lost', 3) == 4 and d.count('corrupted', 0) == 0
    assert d.lost == 4 and d['lost'] == 4 and d.corrupted == 0
    assert list(d.snapshot()) == ['lost', 'corrupted']  # declaration order, for diagnostics


def test_snapshot_is_a_copy():
    d = Drops(lost=2)
    snap = d.snapshot()
    d.count('lost')
    assert snap == {'lost': 2, 'corrupted': 0} and d.lost == 3


@pytest.mark.parametrize('read', [lambda d: d.count('lots'), lambda d: d['lots'], lambda d: Drops(lots=1)])
def test_an_undeclared_name_raises_keyerror_at_once(read):
    with pytest.raises(KeyError, match="Drops has no counter 'lots' \\(declared: lost, corrupted\\)"):
        read(Drops())


def test_an_undeclared_attribute_raises_and_counters_are_never_assigned():
    d = Drops()
    with pytest.raises(AttributeError, match="no counter 'lots'"):
        _ = d.lots
    with pytest.raises(AttributeError, match=r"use count\('lost'\)"):
        d.lost = 5
    with pytest.raises(AttributeError, match=r"use count\('lost'\)"):
        d.lost += 1
    assert d.lost == 0


@pytest.mark.parametrize('n', [-1, 1.5, True, '2'])
def test_a_count_only_grows_by_a_whole_number(n):
    d = Drops()
    with pytest.raises(ValueError, match='whole number'):
        d.count('lost', n)
    assert d.lost == 0


def test_add_sums_counts_and_refuses_unknown_names():
    total, part = Drops(lost=1), Drops(lost=2, corrupted=5)
    total.add(part)
    assert total == Drops(lost=3, corrupted=5) and part == Drops(lost=2, corrupted=5)
    total.add(Other(lost=1))  # a subset of the names is fine
    assert total.lost == 4
    with pytest.raises(KeyError):
        Other().add(Drops(corrupted=1))


def test_equality_repr_and_copies():
    d = Drops(lost=1)
    assert d != Other(lost=1) and d != Drops() and d == Drops(lost=1)
    assert repr(d) == 'Drops(lost=1, corrupted=0)'
    clone = copy.deepcopy(d)
    clone.count('lost')
    assert clone.lost == 2 and d.lost == 1


def test_names_as_a_string_or_a_tuple():
    assert Drops.names == ('lost', 'corrupted') and Other.names == ('lost',)
    assert type('Spaced', (EventCounters,), {'NAMES': ' a  b\n c '}).names == ('a', 'b', 'c')


@pytest.mark.parametrize('names', [('a', 'a'), 'a a', ('count',), 'names', ('_hidden',), ('not an identifier',)])
def test_declarations_are_checked(names):
    with pytest.raises(TypeError, match='distinct public identifiers'):
        type('Bad', (EventCounters,), {'NAMES': names})

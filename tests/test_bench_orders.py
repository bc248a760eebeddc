"""The interleaved benchmark's side orders: every side runs right after every other side equally
often, and first equally often (a rotation of one order keeps each side behind one neighbour,
which put the headline side behind networkx's cache-filling searches in every chunk)."""

from collections import Counter

import pytest

from spikenav.bench.timing import balanced_orders, measure_interleaved


@pytest.mark.parametrize("n", range(1, 10))
def test_every_side_follows_every_other_equally_often(n):
    rows = balanced_orders(n)
    assert all(sorted(r) == list(range(n)) for r in rows)
    after = Counter((r[i], r[i + 1]) for r in rows for i in range(n - 1))
    assert len(after) == n * (n - 1) and len(set(after.values())) <= 1
    assert len(set(Counter(r[0] for r in rows).values())) == 1


def test_each_chunk_runs_the_sides_in_a_balanced_order():
    seen = []
    fns = {k: (lambda c, k=k: seen.append((c, k))) for k in "abcde"}
    measure_interleaved(fns, repeats=1, warmup=0, chunks=range(10))
    order = [k for _, k in seen]
    prev = Counter((order[i], order[i + 1]) for i in range(len(order) - 1) if seen[i][0] == seen[i + 1][0])
    assert len(prev) == 20 and set(prev.values()) == {2}  # 10 chunks = the 2n balanced orders of 5 sides
    assert all(sorted(k for c2, k in seen if c2 == c) == list("abcde") for c in range(10))

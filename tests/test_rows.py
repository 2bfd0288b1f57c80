"""vlmm._rows: the distinct rows of a table, by a hash and an exact check."""
import numpy as np
import pytest

from vlmm import _rows


def _check(blocks, rep, inverse):
    n = len(blocks[0])
    assert inverse.shape == (n,) and set(inverse) == set(range(rep.size))
    for b in blocks:
        b = np.asarray(b).reshape(n, -1)
        assert np.array_equal(b, b[rep[inverse]])          # every row is its representative
    rows = {tuple(np.concatenate([np.asarray(b).reshape(n, -1)[i].view(np.uint64) for b in blocks])) for i in rep}
    return rows


def test_equal_rows_share_one_representative():
    rng = np.random.default_rng(3)
    ints = rng.integers(0, 3, size=(500, 4))
    floats = rng.integers(0, 2, size=500) * 0.5
    rep, inverse = _rows.distinct([ints, floats])
    distinct = {tuple(r) + (f,) for r, f in zip(ints.tolist(), floats.tolist())}
    assert rep.size == len(distinct)
    _check([ints, floats], rep, inverse)


@pytest.mark.parametrize("hash", [lambda blocks: np.zeros(blocks[0][0].shape[0], np.uint64),
                                  lambda blocks: np.arange(blocks[0][0].shape[0], dtype=np.uint64) % 3])
def test_a_colliding_hash_never_merges_different_rows(hash):
    """With every row (or every third) given the same hash, rows that differ still get representatives of their
    own: correct, only slower."""
    rng = np.random.default_rng(4)
    ints = rng.integers(0, 2, size=(60, 3))
    rep, inverse = _rows.distinct([ints], hash=hash)
    _check([ints], rep, inverse)


def test_floats_are_compared_by_their_bits():
    """0.0 and -0.0 are equal numbers with different bits: two rows (the caller's results can only be the same)."""
    rep, inverse = _rows.distinct([np.array([0.0, -0.0, 0.0])])
    assert rep.size == 2 and inverse[0] == inverse[2] != inverse[1]


def test_no_rows():
    rep, inverse = _rows.distinct([np.empty((0, 3), np.int64)])
    assert rep.size == inverse.size == 0


def test_only_the_leading_columns_of_a_block_count():
    """(array, n): rows that differ only after the first n columns are the same row."""
    a = np.array([[1, 2, 9], [1, 2, 8], [1, 3, 8]])
    rep, inverse = _rows.distinct([(a, 2)])
    assert rep.size == 2 and inverse[0] == inverse[1] != inverse[2]
    _check([a[:, :2]], rep, inverse)


def test_the_compiled_loops_are_their_python_source():
    """hash_into and same_into as numba compiles them and as written (their .py_func, which line coverage sees)."""
    rng = np.random.default_rng(6)
    rows = rng.integers(0, 3, size=(50, 4)).astype(np.uint64)
    for fn in (_rows.hash_into, _rows.hash_into.py_func):
        h = np.zeros(50, np.uint64)
        with np.errstate(over="ignore"):
            fn(h, rows, 3)
        if fn is _rows.hash_into:
            compiled = h
    assert np.array_equal(compiled, h)
    r = rng.integers(0, 50, 50)
    got = []
    for fn in (_rows.same_into, _rows.same_into.py_func):
        same = np.ones(50, bool)
        fn(same, rows, 3, r)
        got.append(same)
    assert np.array_equal(*got) and np.array_equal(got[0], (rows[:, :3] == rows[r, :3]).all(axis=1))

"""Rows that are the same, found once: a 64-bit hash of each row, then an exact check.

``np.unique(..., axis=0)`` does the same by sorting whole rows: 0.4-0.6 s on the 40 000-64 000
continuations (about 100 columns each) of one of notebook 06's runs, against about 0.03 s here.
"""
import numba
import numpy as np


def _as_bits(block):
    """A block as (C-ordered 2-D unsigned 64-bit array, number of leading columns that count).

    A block is a 1-D or 2-D array, or (2-D array, n): its first n columns only, read in place (no copy of
    a slice). 64-bit types are read by their bits.
    """
    b, n = block if isinstance(block, tuple) else (block, None)
    b = np.asarray(b)
    b = b[:, None] if b.ndim == 1 else b
    b = np.ascontiguousarray(b).view(np.uint64) if b.dtype.itemsize == 8 else np.ascontiguousarray(b, np.uint64)
    return b, b.shape[1] if n is None else int(n)


@numba.njit(cache=True)
def hash_into(h, rows, n):
    """Fold the first ``n`` columns of each row of ``rows`` into ``h`` (FNV-style multiply and shift)."""
    for i in range(rows.shape[0]):
        x = h[i]
        for j in range(n):
            x = (x ^ rows[i, j]) * np.uint64(0x100000001B3)
            x ^= x >> np.uint64(29)
        h[i] = x


@numba.njit(cache=True)
def same_into(same, rows, n, r):
    """``same[i] &= rows[i, :n] == rows[r[i], :n]``, element by element."""
    for i in range(rows.shape[0]):
        if same[i]:
            k = r[i]
            for j in range(n):
                if rows[i, j] != rows[k, j]:
                    same[i] = False
                    break


def hash_rows(blocks):
    """A 64-bit hash of each row of ``blocks``: pairs (2-D unsigned 64-bit array, columns that count)."""
    h = np.zeros(blocks[0][0].shape[0], np.uint64)
    for b, n in blocks:
        hash_into(h, b, n)
    return h


def distinct(blocks, hash=hash_rows):
    """Representatives of the distinct rows and which one each row is: (``rep``, ``inverse``).

    ``blocks`` are 1-D or 2-D arrays with one row per item, or pairs
    (2-D array, n) of which the first n columns count (64-bit values
    compared by their bits, others as unsigned 64-bit integers). Row i
    equals row ``rep[inverse[i]]`` in every block, exactly; ``rep`` lists the
    first row of each group of equal hashes, in hash order, then any row
    that differs from its group's first (a collision), alone. ``hash`` maps
    the blocks (pairs of a 2-D unsigned 64-bit array and its columns that
    count) to one unsigned 64-bit value per row.
    """
    blocks = [_as_bits(b) for b in blocks]
    n = blocks[0][0].shape[0]
    if n == 0:
        return np.arange(0), np.arange(0)
    h = np.asarray(hash(blocks), np.uint64)
    order = np.argsort(h, kind="stable")
    first = np.concatenate([[True], h[order][1:] != h[order][:-1]])
    rep = order[first]
    inverse = np.empty(n, np.int64)
    inverse[order] = np.cumsum(first) - 1
    r = rep[inverse]
    same = np.ones(n, bool)
    for b, m in blocks:
        same_into(same, b, m, r)
    lost = np.flatnonzero(~same)
    if lost.size:
        inverse[lost] = rep.size + np.arange(lost.size)
        rep = np.concatenate([rep, lost])
    return rep, inverse

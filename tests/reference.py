"""Brute-force reference implementations the library is tested against.

Plain Python over dictionaries and tuples, written straight from the paper's
equations; slow, but obviously right on small data.
"""
import math
from collections import Counter, defaultdict


def context_counts(seqs, max_memory):
    """{context: Counter(next symbol)} for every context of length <= N (eq. 6)."""
    nxt = defaultdict(Counter)
    for s in seqs:
        s = [int(v) for v in s]
        for t in range(len(s)):
            for n in range(0, min(max_memory, t) + 1):
                nxt[tuple(s[t - n:t])][s[t]] += 1
    return nxt


def delta_h(nxt, ctx, v0):
    """Equation 5 for context ctx = a·w against w, natural log."""
    child, parent = nxt[ctx], nxt[ctx[1:]]
    vc, vp = sum(child.values()), sum(parent.values())
    return (vc / v0) * sum((c / vc) * math.log((c / vc) / (parent[a] / vp))
                           for a, c in child.items())


def pst(seqs, max_memory, epsilon):
    nxt = context_counts(seqs, max_memory)
    v0 = sum(len(s) for s in seqs)
    keep = {()}
    for ctx in nxt:
        if ctx and delta_h(nxt, ctx, v0) >= epsilon - 1e-15:
            keep.update(ctx[i:] for i in range(len(ctx)))
    return keep, nxt


def states(pst_set):
    """Every substring of every PST context."""
    out = set()
    for ctx in pst_set:
        for i in range(len(ctx) + 1):
            for j in range(i, len(ctx) + 1):
                out.add(ctx[i:j])
    return out


def longest_suffix(string, pool):
    for i in range(len(string) + 1):
        if tuple(string[i:]) in pool:
            return tuple(string[i:])
    raise AssertionError("the empty memory must be in the pool")


def recognise(seq, state_set, pst_set, nxt, max_memory):
    """The paper's recognition with back-off, one symbol at a time."""
    out, cur = [], ()
    for a in (int(v) for v in seq):
        ctx = longest_suffix(cur, pst_set)
        if nxt[ctx][a] == 0:  # unseen event: back to the initial state
            cur = ()
        cur = longest_suffix(cur + (a,), state_set)
        out.append(cur)
    return out


def witten_bell(history, pst_set, nxt, n_symbols, a):
    """Interpolated Witten-Bell P(a | history) along the matching PST context."""
    ctx = longest_suffix(tuple(history), pst_set)
    p = 1.0 / n_symbols
    for n in range(0, len(ctx) + 1):
        w = ctx[len(ctx) - n:]
        v, u = sum(nxt[w].values()), len(nxt[w])
        p = (nxt[w][a] + u * p) / (v + u)
    return p


def dtw(a, b, table=None):
    """DTW cost of aligning two whole sequences, cell by cell from the recursion's definition.

    ``a, b`` are sequences of vectors (Euclidean local cost) or, with
    ``table``, of indices into it.
    """
    import numpy as np
    if table is None:
        a, b = np.asarray(a, float), np.asarray(b, float)
        cost = np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2)
    else:
        cost = np.asarray(table)[np.asarray(a)[:, None], np.asarray(b)[None, :]]
    return float(dtw_table(cost)[-1, -1])


def dtw_table(cost):
    """The DTW recursion, cell by cell, straight from its definition: D[i, j] for every prefix pair."""
    import numpy as np
    n, m = cost.shape
    D = np.full((n + 1, m + 1), np.inf)
    D[0, 0] = 0.0
    for i in range(1, n + 1):
        for j in range(1, m + 1):
            D[i, j] = cost[i - 1, j - 1] + min(D[i - 1, j - 1], D[i - 1, j], D[i, j - 1])
    return D[1:, 1:]


def fold_sequences(seqs, cv):
    """The training and held-out pieces of each fold of :func:`vlmm.selection.fold_ranges`, as separate sequences.

    The folds a fit from scratch sees; the tests compare cross-validation by
    pruning (which never cuts the sequences) with fits on these pieces.
    """
    import numpy as np

    from vlmm.selection import fold_ranges
    seqs = [np.asarray(s) for s in seqs]
    lengths = [s.size for s in seqs]
    first = np.concatenate([[0], np.cumsum(np.asarray(lengths) + 1)[:-1]]) + 1
    out = []
    for s, e in fold_ranges(lengths, cv):
        train, test = [], []
        for seq, b in zip(seqs, first):
            lo, hi = np.clip([s - b, e - b], 0, seq.size)
            test += [seq[lo:hi]] if hi > lo else []
            train += [piece for piece in (seq[:lo], seq[hi:]) if piece.size]
        out.append((train, test))
    return out

"""Counting contexts: the prefix tree, ΔH (equation 5) and pruning to the PST (Section 3.1).

The counting half of a VLMM fit, shared by :class:`vlmm.VLMM` (which builds
its automaton from the pruned counts) and :mod:`vlmm.selection` (which derives
every cross-validation fold's counts from one pass). What is counted as what
is set out in :mod:`vlmm.vlmm`'s docstring.

* :func:`layout` lays the sequences end to end with a boundary symbol between
  them, so that no context spans two sequences.
* :func:`count_levels` counts every context up to length N that can matter at
  threshold ε (:func:`extension_bound` says which cannot), with its next-symbol
  counts and ΔH against its parent (:func:`delta_h`).
* :func:`prune` selects the PST at any ε at least the counting threshold and
  any N up to the counted depth; :func:`assemble` turns a selection into the
  PST's arrays; :func:`count_prefix_tree` does all three at one (N, ε).

Examples
--------
>>> pst = count_prefix_tree([np.array([0, 1, 0, 1, 0, 2])], 3, max_memory=2, epsilon=0.0)
>>> pst["depth"].tolist(), pst["pair_count"][pst["ptr"][0]:pst["ptr"][1]].tolist()
([0, 1, 1, 2, 2], [3, 2, 1])
"""
import numpy as np


def _index_dtype(n):
    """The smaller integer type that holds 0 .. n."""
    return np.int32 if n < np.iinfo(np.int32).max else np.int64


def _unique_inverse(keys, key_range):
    """``np.unique(keys, return_inverse=True, return_counts=True)`` for int keys.

    Uses a counting pass when the key range is small relative to the number of
    keys (the common case at short memories), a sort otherwise. The inverse
    uses the smallest index type that fits.
    """
    if key_range <= max(4 * keys.size, 1 << 16):
        counts = np.bincount(keys, minlength=key_range)
        present = np.flatnonzero(counts)
        remap = np.empty(key_range, dtype=_index_dtype(present.size))
        remap[present] = np.arange(present.size, dtype=remap.dtype)
        return present, remap[keys], counts[present]
    uniq, inverse, counts = np.unique(keys, return_inverse=True, return_counts=True)
    return uniq, inverse.astype(_index_dtype(uniq.size), copy=False), counts


def delta_h(pair_ctx, pair_count, ctx_count, parent_pair_count, parent_count, v0, n_ctx):
    """Equation 5 for every context of one level, from its next-symbol counts.

    ΔH(aw, w) = P(aw) Σ_a' P(a'|aw) log(P(a'|aw) / P(a'|w))
              = (1/v0) Σ_a' v(aw a') log(v(aw a') v(w) / (v(aw) v(w a'))).
    The ratio is formed from integer products, so identical distributions
    give exactly zero; rounding can only make ΔH a hair below zero, so it is
    clipped there (KL divergence is non-negative).

    Parameters
    ----------
    pair_ctx : ndarray of int, shape (n_pairs,)
        For each pair (aw, a'), the index of its context aw in the level.
    pair_count : ndarray of int, shape (n_pairs,)
        v(aw a').
    ctx_count : ndarray of int, shape (n_ctx,)
        v(aw) for every context of the level.
    parent_pair_count, parent_count : ndarray of int, shape (n_pairs,)
        v(w a') and v(w) of each pair's parent context w.
    v0 : int
        The number of training tokens.
    n_ctx : int
        The number of contexts in the level.

    Returns
    -------
    ndarray, shape (n_ctx,)
        ΔH(aw, w) in nats, >= 0.
    """
    num = (pair_count * parent_count).astype(float)
    den = (ctx_count[pair_ctx] * parent_pair_count).astype(float)
    terms = pair_count * np.log(num / den)
    return np.maximum(np.bincount(pair_ctx, weights=terms, minlength=n_ctx) / v0, 0.0)


def extension_bound(count, v0):
    """An upper bound on ΔH of every extension of a context counted ``count`` times.

    For an extension y = u·p of a context p (p = w or one of w's extensions),
    each next symbol a has P(a|p) = v(pa)/v(p) >= v(ya)/v(p), so
    KL(P(·|y) || P(·|p)) <= ln(v(p)/v(y)) and
    ΔH(y, p) <= (v(y)/v0) ln(v(p)/v(y)) <= v(p)/(e v0) <= v(w)/(e v0);
    also ΔH(y, p) <= (v(y)/v0) ln v(p) <= (v(w)/v0) ln v(w). Returns
    min(v ln v, v/e) / v0, non-decreasing in v.

    Parameters
    ----------
    count : ndarray of int
        v(w), each at least 1.
    v0 : int
        The number of training tokens.

    Returns
    -------
    ndarray, same shape as ``count``
        The bound, in nats.
    """
    return np.minimum(count * np.log(count), count / np.e) / v0


def layout(seqs, n_symbols):
    """The sequences laid end to end, each after one boundary symbol |Σ|.

    Parameters
    ----------
    seqs : list of ndarray of int
        The sequences (symbols 0 .. n_symbols - 1).
    n_symbols : int
        |Σ|; the boundary symbol is ``n_symbols``.

    Returns
    -------
    x : ndarray of int, shape (n_tokens + n_sequences,)
        The buffer.
    pos : ndarray of int, shape (n_tokens,)
        The buffer index of every real token, in order: a context that would
        reach a boundary has left its sequence.
    """
    K = n_symbols
    lengths = np.array([s.size for s in seqs])
    x = np.full(int(lengths.sum()) + lengths.size, K, dtype=np.uint8 if K < 255 else _index_dtype(K))
    real = np.ones(x.size, dtype=bool)
    real[np.concatenate([[0], np.cumsum(lengths + 1)[:-1]])] = False
    x[real] = np.concatenate(seqs)
    return x, np.flatnonzero(real).astype(_index_dtype(x.size))


def count_levels(seqs, n_symbols, max_memory, epsilon, track=False):
    """Count every context up to length N that can matter at threshold ε.

    Parameters
    ----------
    seqs : list of ndarray of int
        The training sequences (symbols 0 .. n_symbols - 1).
    n_symbols : int
        |Σ|.
    max_memory : int
        N, the longest context counted.
    epsilon : float
        The smallest threshold the counts will be pruned at (:func:`prune`).
    track : bool
        Also keep, per level, which tokens each context precedes (what
        :mod:`vlmm.selection` derives its folds from).

    Returns
    -------
    list of dict
        One dict per level n = 0 .. (at most) N, with the level's contexts
    sorted by (parent, oldest symbol): ``parent`` (index into level n - 1),
    ``sym``, ``count`` v(w), ``bound`` (:func:`extension_bound`), ``dh`` (equation 5
    against the parent; +inf for the root), and the next-symbol counts as
    sorted pair keys ``pk`` = context * |Σ| + a with counts ``pc``,
    ``parent_pair`` (the pair (w', a) of the parent w' for each pair (w, a)) and
    ``cont``, the continuation count N1+(•w a): the number of distinct symbols
    b with v(b w a) > 0 (0 where the extensions of w were not counted). With
    ``track``, each level also keeps ``pos`` (the buffer index of every token
    the level's contexts precede, see :func:`layout`) and ``pair_of`` (the
    pair each of those tokens is).

    A position whose current context w has a bound below ε is not extended:
    no extension of w, however long, can be significant. A context is
    therefore counted exactly when every proper suffix of it passes this
    bound, and its counts are then complete.
    """
    K = n_symbols
    x, pos = layout(seqs, K)
    v0 = pos.size
    ctx = np.zeros(v0, dtype=np.int32)
    pk, pair_of, pc = _unique_inverse(x[pos], K)
    count = np.array([v0], dtype=np.int64)
    levels = [dict(parent=np.array([-1]), sym=np.array([-1]), count=count, pk=pk, pc=pc,
                   parent_pair=np.zeros(pk.size, dtype=np.intp), dh=np.array([np.inf]))]
    if track:
        levels[0].update(pos=pos, pair_of=pair_of)
    del pair_of
    for n in range(1, max_memory + 1):
        prev = levels[-1]
        c = prev["count"]
        prev["bound"] = extension_bound(c, v0)
        back = x[pos - n]
        keep = back != K
        if epsilon > 0:
            keep &= (prev["bound"] >= epsilon)[ctx]
        if not keep.any():
            break
        if not keep.all():
            pos, back, ctx = pos[keep], back[keep], ctx[keep]
        del keep
        key_type = _index_dtype(c.size * K)
        uniq, ctx, count = _unique_inverse(ctx.astype(key_type) * K + back, c.size * K)
        del back
        pair_type = _index_dtype(uniq.size * K)
        pk, pair_of, pc = _unique_inverse(ctx.astype(pair_type) * K + x[pos], uniq.size * K)
        par = uniq // K
        pair_ctx, pair_sym = pk // K, pk % K
        j = np.searchsorted(prev["pk"], par[pair_ctx] * K + pair_sym)
        prev["cont"] = np.bincount(j, minlength=prev["pk"].size)
        dh = delta_h(pair_ctx, pc, count, prev["pc"][j], c[par[pair_ctx]], v0, uniq.size)
        levels.append(dict(parent=par, sym=uniq % K, count=count, pk=pk, pc=pc, parent_pair=j, dh=dh))
        if track:
            levels[-1].update(pos=pos, pair_of=pair_of)
        del pair_of
    last = levels[-1]
    last["bound"] = extension_bound(last["count"], v0)
    last["cont"] = np.zeros(last["pk"].size, dtype=np.int64)
    return levels


def prune(levels, epsilon, max_memory):
    """Which contexts of counted levels are in the PST at threshold ε and memory N.

    A context is significant when it was counted at ε (every proper suffix
    passes the bound of :func:`count_levels`, and v(w) > 0) and ΔH >= ε; the
    PST is every significant context of length <= N and all their suffixes.
    Counting once at a small ε and pruning here at a larger one gives exactly
    the PST of counting at the larger one.

    Parameters
    ----------
    levels : list of dict
        Counted levels (:func:`count_levels`, at a threshold <= ``epsilon``).
    epsilon : float
        ε.
    max_memory : int
        N (levels beyond those counted are ignored).

    Returns
    -------
    list of ndarray of bool
        Per level up to min(N, counted depth), which contexts are in the PST.
    """
    depth = min(max_memory, len(levels) - 1)
    reach = np.array([np.inf])
    significant = [np.array([True])]
    for n in range(1, depth + 1):
        lv, up = levels[n], levels[n - 1]
        reach = np.minimum(reach, up["bound"])[lv["parent"]]
        significant.append((lv["count"] > 0) & (lv["dh"] >= epsilon) & (reach >= epsilon))
    in_pst = significant
    for n in range(depth, 0, -1):
        in_pst[n - 1][levels[n]["parent"][in_pst[n]]] = True
    return in_pst


def assemble(levels, in_pst, n_symbols):
    """The PST (as :func:`count_prefix_tree` returns it) from counted levels and a selection.

    Pairs with a zero count (possible in counts derived by subtraction) are
    left out. Continuation counts are kept for contexts with an extension in
    the PST (the only ones that ever predict from them) and zero elsewhere.

    Parameters
    ----------
    levels : list of dict
        Counted levels (:func:`count_levels`).
    in_pst : list of ndarray of bool
        The selection (:func:`prune`).
    n_symbols : int
        |Σ|.

    Returns
    -------
    dict of ndarray
        The PST's arrays, as :func:`count_prefix_tree` describes them.
    """
    K = n_symbols
    parent, sym, depth, ptr_counts, pair_sym, pair_count, pair_cont = [], [], [], [], [], [], []
    prev_map, start = None, 0
    for n, sel_mask in enumerate(in_pst):
        lv = levels[n]
        sel = np.flatnonzero(sel_mask)
        new_id = np.full(sel_mask.size, -1, dtype=np.int64)
        new_id[sel] = start + np.arange(sel.size)
        parent.append(prev_map[lv["parent"][sel]] if n else np.array([-1]))
        sym.append(lv["sym"][sel])
        depth.append(np.full(sel.size, n))
        inner = np.zeros(sel_mask.size, dtype=bool)
        if n + 1 < len(in_pst):
            inner[levels[n + 1]["parent"][in_pst[n + 1]]] = True
        pair_ctx = lv["pk"] // K
        keep = sel_mask[pair_ctx] & (lv["pc"] > 0)
        ptr_counts.append(np.bincount(new_id[pair_ctx[keep]] - start, minlength=sel.size))
        pair_sym.append(lv["pk"][keep] % K)
        pair_count.append(lv["pc"][keep])
        pair_cont.append(np.where(inner[pair_ctx[keep]], lv["cont"][keep], 0))
        prev_map, start = new_id, start + sel.size
    ptr = np.concatenate([[0], np.cumsum(np.concatenate(ptr_counts))])
    return dict(parent=np.concatenate(parent).astype(np.int64), sym=np.concatenate(sym).astype(np.int64),
                depth=np.concatenate(depth), ptr=ptr.astype(np.int64),
                pair_sym=np.concatenate(pair_sym).astype(np.int64),
                pair_count=np.concatenate(pair_count).astype(np.int64),
                pair_cont=np.concatenate(pair_cont).astype(np.int64))


def count_prefix_tree(seqs, n_symbols, max_memory, epsilon):
    """Count contexts up to length N and keep the PST (see the module docstring).

    Returns the PST as arrays in depth order: ``parent`` (index of the context
    without its oldest symbol; -1 for the root), ``sym`` (the oldest symbol),
    ``depth``, and the next-symbol counts as CSR (``ptr``, ``pair_sym``,
    ``pair_count``, and ``pair_cont`` the continuation counts of
    :func:`count_levels`).
    """
    levels = count_levels(seqs, n_symbols, max_memory, epsilon)
    return assemble(levels, prune(levels, epsilon, max_memory), n_symbols)

"""Choosing ε (and N) by cross-validated held-out log-loss (beyond the paper).

The paper fixes ε = 0.0001 by hand. How much that matters depends on the data:
a threshold that keeps noise makes the model worse on new data, one that is too
high forgets real structure. :func:`cross_validate` scores a grid of
thresholds (and memory lengths) by the held-out log-loss of the smoothed
predictive distribution (:meth:`vlmm.VLMM.log_loss`), and
``VLMM(epsilon="auto")`` fits at the best one.

Folds
    With at least ``cv`` sequences the folds are contiguous groups of whole
    sequences (``numpy.array_split`` of their indices, as scikit-learn's
    ``KFold`` without shuffling); with fewer, the sequences laid end to end
    are cut into ``cv`` contiguous blocks of (nearly) equal length. A block is
    cut out of its sequence: the parts before and after it are separate
    training sequences, so no context spans the gap, and each held-out piece
    is predicted from its own start. There is no randomness; the same data
    give the same folds.

One counting pass for every fold and every ε
    Counting is the expensive part of a fit, and everything the grid needs can
    be read off a single pass over all the data (:func:`vlmm.counting.count_levels`
    with ``track=True``, which remembers which tokens each context precedes):

    * a fold's training counts are the full counts minus those of the tokens
      whose context window [t - n, t] touches the held-out block;
    * a context is counted at threshold ε exactly when every proper suffix w'
      has min(v(w') ln v(w'), v(w')/e) / v0 >= ε (no extension of a context
      below that bound can be significant), and its counts are then
      complete; the bound grows with v(w'), so the pass is run at
      ε₀ · min(v_f) / v0 (ε₀ the smallest threshold of the grid, v_f a fold's
      training size) and every context any fold counts at any ε of the grid
      is in it;
    * pruning a fold's counts at each ε and N (:func:`vlmm.counting.prune`) then
      gives exactly the PST a fit from scratch on that fold's training pieces
      gives (tests/test_selection.py checks this array for array);
    * each held-out token's matching context is the deepest context on its
      suffix chain whose subtree holds a context with ΔH >= ε; with the
      largest such ε per context precomputed, every ε is scored in one walk
      down the chains.

The final model is pruned from the same pass at the chosen (N, ε), which again
is exactly what a fit from scratch on all the data at that (N, ε) gives.
"""
import numpy as np

from ._checks import check_float, check_int
from .counting import count_levels, delta_h, extension_bound
from .sequences import runs

#: The default grid: decades and half-decades from 1e-6 to 1e-2 nats.
EPSILONS = (1e-6, 3e-6, 1e-5, 3e-5, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2)

#: ``epsilon="auto"`` first tries only thresholds worth at least this many nats
#: of training log-likelihood (ε · v), see :func:`cross_validate`.
STAGE_GAIN = 5.0


def check_epsilon(epsilon, name="epsilon"):
    """A threshold (float >= 0), ``"auto"`` or a grid of thresholds (tuple of floats).

    Returns the float, ``"auto"``, or the grid as a sorted tuple without repeats.
    """
    if isinstance(epsilon, str):
        if epsilon != "auto":  # a number spelled as a string is a type error too
            raise TypeError(f"{name} must be a number >= 0, 'auto' or a list of numbers, got {epsilon!r}")
        return epsilon
    if isinstance(epsilon, (list, tuple, np.ndarray)):
        grid = [check_float(e, f"{name}[{i}]", minimum=0.0) for i, e in enumerate(np.ravel(epsilon).tolist())]
        if not grid:
            raise ValueError(f"{name} is an empty grid: give at least one threshold")
        return tuple(sorted(set(grid)))
    return check_float(epsilon, name, minimum=0.0, allow_inf=True)


def epsilon_grid(epsilon):
    """The thresholds an ``epsilon`` setting chooses from.

    Parameters
    ----------
    epsilon : "auto" or tuple of float
        A setting that chooses (as :func:`check_epsilon` returns it).

    Returns
    -------
    tuple of float
        :data:`EPSILONS` for ``"auto"``, else the grid itself.

    Examples
    --------
    >>> epsilon_grid("auto") == EPSILONS, epsilon_grid((1e-3, 1e-2))
    (True, (0.001, 0.01))
    """
    return EPSILONS if epsilon == "auto" else epsilon


def check_cv(cv):
    """The number of cross-validation folds: an integer >= 2."""
    return check_int(cv, "cv", minimum=2)


# ----------------------------------------------------------------------- folds
def fold_ranges(lengths, cv):
    """Held-out blocks as half-open ranges of buffer indices (:func:`vlmm.counting.layout`).

    Parameters
    ----------
    lengths : sequence of int
        The length of each training sequence.
    cv : int
        The number of folds.

    Returns
    -------
    list of (int, int)
        For each fold, the first and one past the last buffer index it holds
        out (boundary slots inside the range are not tokens).
    """
    lengths = np.asarray(lengths, dtype=np.int64)
    total = int(lengths.sum())
    if total < cv:
        raise ValueError(f"cv={cv} folds need at least {cv} tokens, got {total}")
    first = np.concatenate([[0], np.cumsum(lengths + 1)[:-1]]) + 1   # buffer index of each first token
    if lengths.size >= cv:
        groups = np.array_split(np.arange(lengths.size), cv)
        return [(int(first[g[0]]), int(first[g[-1]] + lengths[g[-1]])) for g in groups]
    # Token g of the concatenation sits at buffer index g + (its sequence) + 1.
    token_start = np.concatenate([[0], np.cumsum(lengths)[:-1]])

    def buffer_index(g):
        i = np.searchsorted(token_start, g, side="right") - 1
        return int(g + i + 1)

    cuts = [total * f // cv for f in range(cv + 1)]
    return [(buffer_index(cuts[f]), buffer_index(cuts[f + 1] - 1) + 1) for f in range(cv)]


# -------------------------------------------------------------- fold counting
def count_for_folds(seqs, n_symbols, max_memory, epsilon, v_folds):
    """The one counting pass every fold's counts are derived from (:func:`fold_levels`).

    The threshold a fold counts at is relative to its own training size, so
    the pass counts at ε · min(v_folds) / (all tokens): every context that
    any fold counts at ε or above is in it (see the module docstring).

    Parameters
    ----------
    seqs : list of ndarray of int
        All the training sequences.
    n_symbols : int
        |Σ|.
    max_memory : int
        The longest memory N any fold will be pruned at.
    epsilon : float
        The smallest threshold any fold will be pruned at.
    v_folds : sequence of int
        Each fold's number of training tokens.

    Returns
    -------
    list of dict
        :func:`vlmm.counting.count_levels` with ``track=True``, each level
        also holding ``owner`` (each pair's context) and ``first_pair`` (each
        context's first pair), which every fold shares.
    """
    total = sum(s.size for s in seqs)
    eps0 = epsilon * min(v_folds) / total * (1 - 1e-9)
    levels = count_levels(seqs, n_symbols, max_memory, eps0, track=True)
    for lv in levels:
        owner = lv["pk"] // n_symbols
        lv["owner"] = owner
        lv["first_pair"] = np.searchsorted(owner, np.arange(lv["count"].size))
    return levels


def _span(pos, lo, hi):
    """Indices of the sorted positions in [lo, hi) (needles cast to ``pos``'s type: no copy)."""
    return pos.searchsorted(np.array([lo, hi], dtype=pos.dtype))


def fold_levels(levels, start, stop, v_fold, continuation=True):
    """The counted levels of one fold's training pieces, derived from the full pass.

    Same layout as :func:`vlmm.counting.count_levels` (contexts and pairs the
    fold never saw are kept with count zero), so :func:`vlmm.counting.prune`
    and :func:`vlmm.counting.assemble` apply unchanged, and give exactly the
    PST of a fit from scratch on the fold's training pieces.

    Parameters
    ----------
    levels : list of dict
        The full pass (:func:`count_for_folds`).
    start, stop : int
        The fold's held-out block (:func:`fold_ranges`).
    v_fold : int
        The fold's number of training tokens.
    continuation : bool
        Whether to derive the continuation counts (only Kneser-Ney needs them).

    Returns
    -------
    list of dict
        The fold's counted levels.
    """
    out = []
    for n, lv in enumerate(levels):
        i0, i1 = _span(lv["pos"], start, stop + n)
        held = np.bincount(lv["pair_of"][i0:i1], minlength=lv["pk"].size)
        pc = lv["pc"] - held
        count = np.add.reduceat(pc, lv["first_pair"])
        if n == 0:
            dh = np.array([np.inf])
        else:
            up = out[-1]
            seen = pc > 0
            owner, pp = lv["owner"][seen], lv["parent_pair"][seen]
            if continuation:
                up["cont"] = np.bincount(pp, minlength=up["pc"].size)
            dh = delta_h(owner, pc[seen], count, up["pc"][pp], up["count"][lv["parent"][owner]],
                         v_fold, count.size)
        bound = np.full(count.size, -np.inf)
        ok = count > 0
        bound[ok] = extension_bound(count[ok], v_fold)
        out.append(dict(parent=lv["parent"], sym=lv["sym"], count=count, pk=lv["pk"], pc=pc,
                        parent_pair=lv["parent_pair"], dh=dh, bound=bound, owner=lv["owner"],
                        first_pair=lv["first_pair"], pos=lv["pos"], pair_of=lv["pair_of"]))
    out[-1]["cont"] = np.zeros(out[-1]["pc"].size, dtype=np.int64)
    return out


def _smoothing_tables(fold, smoothing):
    """Per-context sums the held-out walk needs: u(w) (Witten-Bell), or class counts (Kneser-Ney)."""
    for lv in fold:
        first = lv["first_pair"]
        if smoothing == "witten-bell":
            lv["distinct"] = np.add.reduceat((lv["pc"] > 0).astype(np.int64), first)
            continue
        n_ctx = first.size
        for name, values in (("raw", lv["pc"]), ("cont", lv["cont"])):
            classes = np.bincount(lv["owner"] * 4 + discount_class(values), minlength=4 * n_ctx)
            lv[f"{name}_classes"] = classes.reshape(n_ctx, 4)[:, 1:]
        lv["cont_total"] = np.add.reduceat(lv["cont"], first)


def _subtree_max(levels, max_memory):
    """Per level, the largest ε at which each context is in the PST of memory N.

    A context w is significant at ε when ε <= s(w) = min(ΔH(w), the bounds of
    its proper suffixes) and v(w) > 0; it is in the PST when some context of
    its subtree (w and its extensions up to length N) is: ε <= max s over the
    subtree. Also returns, per level, the same maximum over proper extensions
    only (ε at or below it: the context has an extension in the PST).
    """
    depth = min(max_memory, len(levels) - 1)
    score, reach = [np.array([np.inf])], np.array([np.inf])
    for n in range(1, depth + 1):
        lv, up = levels[n], levels[n - 1]
        reach = np.minimum(reach, up["bound"])[lv["parent"]]
        score.append(np.where(lv["count"] > 0, np.minimum(lv["dh"], reach), -np.inf))
    best = [None] * (depth + 1)
    below = [None] * (depth + 1)
    best[depth] = score[depth]
    below[depth] = np.full(score[depth].size, -np.inf)
    for n in range(depth - 1, -1, -1):
        child = np.full(score[n].size, -np.inf)
        par = levels[n + 1]["parent"]
        if par.size:
            first, _ = runs(par, "parents")
            child[par[first]] = np.maximum.reduceat(best[n + 1], first)
        below[n] = child
        best[n] = np.maximum(score[n], child)
    return best, below


# ------------------------------------------------------------------- smoothing
def kn_discounts(n):
    """Modified Kneser-Ney discounts D1, D2, D3+ from count-of-counts (Chen and Goodman 1998).

    Parameters
    ----------
    n : array_like, shape (..., 5)
        ``n[..., k]`` is the number of events seen exactly k times, k = 1 .. 4
        (``n[..., 0]`` is ignored).

    Returns
    -------
    ndarray, shape (..., 4)
        ``D[..., k]`` is the discount of an event seen k times (k = 3 for
        three or more); ``D[..., 0] = 0``. With Y = n1 / (n1 + 2 n2),
        D_k = k - (k + 1) Y n_{k+1} / n_k, capped at k; where that is
        undefined (n_k = 0) or not positive, D_k = Y (1/2 when n1 = 0), so
        every discount lies in (0, k] and the smoothed distribution is proper
        and strictly positive.
    """
    n = np.asarray(n, dtype=float)
    n1, n2 = n[..., 1], n[..., 2]
    D = np.zeros(n.shape[:-1] + (4,))
    with np.errstate(divide="ignore", invalid="ignore"):
        Y = np.where(n1 > 0, n1 / (n1 + 2 * n2), 0.5)
        for k in (1, 2, 3):
            d = np.minimum(np.where(n[..., k] > 0, k - (k + 1) * Y * n[..., k + 1] / n[..., k], Y), k)
            D[..., k] = np.where(d > 0, d, Y)
    return D


def count_of_counts(values, group, n_groups):
    """``n[g, k]``: how many of ``values`` in group g equal k, for k = 1 .. 4."""
    small = (values >= 1) & (values <= 4)
    return np.bincount(group[small] * 5 + values[small], minlength=n_groups * 5).reshape(n_groups, 5)


def discount_class(values):
    """Which Kneser-Ney discount applies to a count: 0, 1, 2, or 3 for three and more.

    Indexes the last axis of :func:`kn_discounts`' result.
    """
    return np.minimum(values, 3)


# ------------------------------------------------------------------ evaluation
def _fold_losses(fold, start, stop, n_symbols, max_memory, grid, smoothing):
    """Held-out log2-loss of one fold's model at every ε of the grid (memory N).

    Walks the held-out tokens' suffix chains down the levels. A token's
    matching context at ε is the deepest context on its chain that is in the
    PST at ε, so its log-probability telescopes: log P at the root plus, for
    every deeper context in the PST at ε, the change from the level above.
    Being in the PST is inherited by suffixes, so a chain, once out of every
    PST of the grid, stays out.

    Returns (total bits per ε, number of held-out tokens).
    """
    K, G = n_symbols, grid.size
    best_eps, inner_eps = _subtree_max(fold, max_memory)
    kn = smoothing == "kneser-ney"
    # At how many thresholds of the grid each context is in the PST (has an extension in it).
    rank = [np.searchsorted(grid, b, side="right").astype(np.int16) for b in best_eps]
    inner_rank = [np.searchsorted(grid, b, side="right").astype(np.int16) for b in inner_eps] if kn else None
    bits = np.zeros(G)
    # Per buffer slot of the held-out block, the previous level's P (Kneser-Ney: q and the top P, per ε).
    size = stop - start
    prev_p = None if kn else np.zeros(size)
    # Kneser-Ney: a token's q and top P at a level depend on its pair only (a pair's context fixes every
    # shorter one), so they are computed once per distinct pair (tens of thousands, against millions of
    # token-levels) and each buffer slot keeps the row of its pair at the level above.
    prev_row = np.zeros(size, np.int64) if kn else None
    prev_q = prev_top = None
    n_held = 0
    for n in range(len(best_eps)):
        if n and not rank[n].any():
            break
        lv = fold[n]
        j0, j1 = _span(lv["pos"], start + n, stop)
        slot = lv["pos"][j0:j1] - start
        pair = lv["pair_of"][j0:j1]
        node = lv["owner"][pair]
        k = rank[n][node]
        if n == 0:
            n_held = slot.size
        else:
            live = k > 0
            slot, pair, node, k = slot[live], pair[live], node[live], k[live]
            if slot.size == 0:
                break
        if kn:
            w = int(k.max())  # thresholds at which some token still has this level in its PST
            pairs, first, row, count = group_pairs(pair, lv["pc"].size)
            parent = None if n == 0 else prev_row[slot[first]]
            top, q = _kn_level(lv, pairs, node[first], None if n == 0 else prev_q[parent, :w],
                               rank[n], inner_rank[n], w, K)
            change = top if n == 0 else top - prev_top[parent, :w]
            bits[:w] -= (np.where(np.arange(w) < k[first][:, None], change, 0) * count[:, None]).sum(axis=0)
            prev_row[slot], prev_q, prev_top = row, q, top
        else:
            v, u = lv["count"][node], lv["distinct"][node]
            p = (lv["pc"][pair] + u * (1.0 / K if n == 0 else prev_p[slot])) / (v + u)
            change = np.log2(p) if n == 0 else np.log2(p / prev_p[slot])
            # Add each token's change to every ε below its k: a histogram, summed from the top.
            bits -= np.cumsum(np.bincount(k, weights=change, minlength=G + 1)[::-1])[::-1][1:]
            prev_p[slot] = p
    return bits, n_held


def group_pairs(pair, n_pairs):
    """``np.unique(pair, return_index=True, return_inverse=True, return_counts=True)`` for indices below ``n_pairs``.

    By counting rather than sorting where the tokens outnumber the pairs (the
    shallow levels, where most of the tokens are): the same sorted pairs,
    first occurrences, inverse and counts.
    """
    if n_pairs > pair.size:
        pairs, first, row, count = np.unique(pair, return_index=True, return_inverse=True, return_counts=True)
        return pairs, first, row.reshape(-1), count
    count = np.bincount(pair, minlength=n_pairs)
    pairs = np.flatnonzero(count)
    index = np.empty(n_pairs, np.int64)
    index[pairs] = np.arange(pairs.size)
    first = np.empty(n_pairs, np.int64)
    first[pair[::-1]] = np.arange(pair.size - 1, -1, -1)  # the last write per pair is its first occurrence
    return pairs, first[pairs], index[pair], count[pairs]


def _kn_level(lv, pair, node, q_prev, rank, inner_rank, G, K):
    """Kneser-Ney at one level for the G smallest thresholds of the grid.

    ``rank`` (``inner_rank``): per context, at how many thresholds it is in
    the PST (has an extension in it). Returns log2 P(token) with this
    context on top (raw counts) and q, the lower-order probability this
    context passes to its extensions (continuation counts), both of shape
    (tokens, G).
    """
    pc, cont, owner = lv["pc"], lv["cont"], lv["owner"]
    # Discounts per ε from the count-of-counts of the PST's pairs at this depth.
    in_pst = np.minimum(rank, G)[owner]
    inner = np.minimum(inner_rank, G)[owner]
    raw_n = np.cumsum(count_of_counts(pc, in_pst, G + 1)[::-1], axis=0)[::-1][1:]
    cont_n = np.cumsum(count_of_counts(cont, inner, G + 1)[::-1], axis=0)[::-1][1:]
    d_raw, d_cont = kn_discounts(raw_n), kn_discounts(cont_n)     # (ε, 4)
    raw_classes, cont_classes = lv["raw_classes"][node], lv["cont_classes"][node]
    c, cc = pc[pair], cont[pair]
    q = np.full((node.size, G), 1.0 / K) if q_prev is None else q_prev
    top = np.maximum(c[:, None] - d_raw.T[discount_class(c)], 0)
    top += (raw_classes @ d_raw[:, 1:].T) * q
    top /= lv["count"][node][:, None]
    low = np.maximum(cc[:, None] - d_cont.T[discount_class(cc)], 0)
    low += (cont_classes @ d_cont[:, 1:].T) * q
    low /= np.maximum(lv["cont_total"][node], 1)[:, None]
    return np.log2(top, out=top), low


def _evaluate(seqs, n_symbols, max_memories, grid, ranges, v_folds, smoothing):
    """Held-out bits of every (N, ε, fold) from one counting pass; also returns the pass."""
    levels = count_for_folds(seqs, n_symbols, max(max_memories), grid[0], v_folds)
    bits = np.zeros((len(max_memories), len(ranges), grid.size))
    for f, (s, e) in enumerate(ranges):
        fold = fold_levels(levels, s, e, v_folds[f], continuation=smoothing == "kneser-ney")
        _smoothing_tables(fold, smoothing)
        for i, N in enumerate(max_memories):
            bits[i, f] = _fold_losses(fold, s, e, n_symbols, N, grid, smoothing)[0]
    return bits, levels


def cross_validate(seqs, n_symbols, max_memories, epsilons, cv, smoothing="witten-bell", stages=False):
    """Cross-validated held-out bits/symbol of every (N, ε) from one counting pass.

    Parameters
    ----------
    seqs : list of ndarray of int
        The training sequences (checked).
    n_symbols : int
        |Σ|.
    max_memories : sequence of int
        The memory lengths N to try.
    epsilons : sequence of float
        The thresholds ε to try.
    cv : int
        The number of folds (see the module docstring).
    smoothing : {"witten-bell", "kneser-ney"}
        The predictive distribution that is scored.
    stages : bool
        Search coarse to fine (what ``epsilon="auto"`` does): first only the
        thresholds with ε · v >= :data:`STAGE_GAIN` nats (v the smallest
        fold's training size), which are cheap to count; the smaller ones,
        whose counting pass must extend almost every context seen twice, only
        if the best of the first stage is its smallest threshold (the loss
        was still falling). Thresholds not evaluated get NaN.

    Returns
    -------
    table : pandas.DataFrame
        One row per (N, ε): ``max_memory``, ``epsilon``, ``bits_per_symbol``
        (held-out, pooled over folds), ``se`` (standard error of the per-fold
        bits/symbol), ``n_contexts`` (PST size of the model fitted on all the
        data) and ``chosen`` (the lowest held-out loss; ties go to the larger
        ε, then the shorter N).
    levels : list of dict
        The counting pass over all the data, for pruning the final model.
    """
    import pandas as pd

    grid = np.asarray(sorted(set(epsilons)), dtype=float)
    memories = sorted(set(max_memories))
    lengths = [s.size for s in seqs]
    total = sum(lengths)
    ranges = fold_ranges(lengths, cv)
    first = np.concatenate([[0], np.cumsum(np.asarray(lengths) + 1)[:-1]]) + 1
    last = first + np.asarray(lengths)
    # Held-out tokens: the range less the boundary slots inside it.
    sizes = np.array([np.clip(np.minimum(last, e) - np.maximum(first, s), 0, None).sum() for s, e in ranges])
    v_folds = [total - int(h) for h in sizes]
    cheap = grid[grid * min(v_folds) >= STAGE_GAIN]
    plan = [cheap, grid] if stages and 0 < cheap.size < grid.size else [grid]
    bits = np.full((len(memories), cv, grid.size), np.nan)
    for sub in plan:
        part, levels = _evaluate(seqs, n_symbols, memories, sub, ranges, v_folds, smoothing)
        bits[:, :, np.searchsorted(grid, sub)] = part
        pooled = part.sum(axis=1)
        i, g = np.unravel_index(_argmin(pooled, sub, memories), pooled.shape)
        if g > 0:
            break
    per_fold = bits / sizes[None, :, None]
    rows = []
    for i, N in enumerate(memories):
        best_eps, _ = _subtree_max(levels, N)
        ranked = [np.sort(b) for b in best_eps]
        for g, eps in enumerate(grid):
            done = not np.isnan(bits[i, 0, g])
            n_ctx = sum(b.size - np.searchsorted(b, eps, side="left") for b in ranked) if done else pd.NA
            rows.append(dict(max_memory=int(N), epsilon=float(eps),
                             bits_per_symbol=float(bits[i, :, g].sum() / total),
                             se=float(per_fold[i, :, g].std(ddof=1) / np.sqrt(cv)), n_contexts=n_ctx))
    table = pd.DataFrame(rows).astype({"n_contexts": "Int64"})
    pooled = bits.sum(axis=1)
    chosen = np.ravel_multi_index(np.unravel_index(_argmin(pooled, grid, memories), pooled.shape),
                                  pooled.shape)
    table["chosen"] = np.arange(len(table)) == chosen
    return table, levels


def _argmin(pooled, grid, memories):
    """Flat index of the lowest loss in a (N, ε) array; ties: larger ε, then shorter N; NaN last."""
    N = np.repeat(np.asarray(memories), grid.size)
    eps = np.tile(grid, len(memories))
    loss = np.where(np.isnan(pooled), np.inf, pooled).ravel()
    return int(np.lexsort((N, -eps, loss))[0])

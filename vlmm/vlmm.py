"""Variable length Markov models (Section 3.1 of the paper, equations 5-7).

A VLMM predicts the next token from a memory whose length varies with the
history. Training counts every context up to length N (the *prefix tree*),
keeps a longer memory ``aw`` only where it adds information over ``w``
(equation 5), and turns the surviving contexts (the *prediction suffix tree*,
PST) into a probabilistic finite state automaton M = (Q, Σ, τ, γ, π).

What counts as what, since the paper's state counts are compared with ours:

* ``v(w)``, the count of context ``w``: the number of training positions that
  ``w`` immediately precedes within one sequence (occurrences at the very end of
  a sequence predict nothing and are not counted). ``v0`` is the total number of
  training tokens, the count of the empty context.
* Equation 6: P(a|w) = v(wa) / v(w); equation 7: P(w) = v(w) / v0.
* ΔH(aw, w) of equation 5 uses the natural logarithm (ε is in nats).
* A context ``aw`` is *significant* when ΔH(aw, w) >= ε. The paper says
  "exceeds"; the two differ only where ΔH equals ε exactly, in practice only at
  ε = 0, where ">=" makes ``epsilon=0`` the full N-th order model.
* The PST is every significant context of length <= N plus all its suffixes
  (and the empty context).
* The states Q are every substring of a PST context. Prefixes are needed as
  well as suffixes (Ron, Singer and Tishby's PST-to-automaton construction):
  with them, τ(q, a) = the longest suffix of q·a in Q is always the state of
  the whole history. A state added only for closure predicts with its longest
  suffix in the PST, so the automaton and the tree give the same predictions.
  ``n_states`` counts Q; ``n_contexts`` counts the PST.
* γ(q, ·) is the maximum-likelihood estimate of equation 6 at q's PST context.
  Every context was followed by some symbol in training (that is how it was
  counted), so every state has a continuation and generation never stalls;
  nor does it ever take a transition of probability zero.
* π(q) is the relative frequency with which q is the state a training token is
  emitted from. The paper uses π to start "entirely hypothetical" sequences
  anywhere in the routine; with one training sequence (as for the paper's
  silhouettes) the states at sequence starts alone would make π a point mass.

Prediction (:meth:`VLMM.predict_proba`, :meth:`VLMM.log_loss`) needs a proper,
strictly positive distribution, which the paper's back-off is not. We use
interpolated Witten-Bell smoothing (PPM's escape method C, blended) along the
suffix chain of the matching context: with u(w) distinct symbols seen after w,

    P(a | w) = (v(wa) + u(w) P(a | w')) / (v(w) + u(w)),    w' = w without its oldest symbol,

bottoming out in the uniform distribution 1/|Σ|. It has no free parameter.
"""
import json
from pathlib import Path

import numpy as np

from . import _io
from ._checks import check_float, check_int, check_rng, check_sequences, check_symbols

FORMAT = "vlmm-model"
VERSION = 1

_NO_FIT = "this VLMM is not fitted yet: call fit(sequences) first"


def _unique_inverse(keys, key_range):
    """``np.unique(keys, return_inverse=True, return_counts=True)`` for int keys.

    Uses a counting pass when the key range is small relative to the number of
    keys (the common case at short memories), a sort otherwise.
    """
    if key_range <= max(4 * keys.size, 1 << 16):
        counts = np.bincount(keys, minlength=key_range)
        present = np.flatnonzero(counts)
        remap = np.empty(key_range, dtype=np.int64)
        remap[present] = np.arange(present.size)
        return present, remap[keys], counts[present]
    uniq, inverse, counts = np.unique(keys, return_inverse=True, return_counts=True)
    return uniq, inverse, counts


def _delta_h(pair_ctx, pair_count, ctx_count, parent_pair_count, parent_count, v0, n_ctx):
    """Equation 5 for every context of one level, from its next-symbol counts.

    ΔH(aw, w) = P(aw) Σ_a' P(a'|aw) log(P(a'|aw) / P(a'|w))
              = (1/v0) Σ_a' v(aw a') log(v(aw a') v(w) / (v(aw) v(w a'))).
    The ratio is formed from integer products, so identical distributions
    give exactly zero; rounding can only make ΔH a hair below zero, so it is
    clipped there (KL divergence is non-negative).
    """
    num = (pair_count * parent_count).astype(float)
    den = (ctx_count[pair_ctx] * parent_pair_count).astype(float)
    terms = pair_count * np.log(num / den)
    return np.maximum(np.bincount(pair_ctx, weights=terms, minlength=n_ctx) / v0, 0.0)


def _count_prefix_tree(seqs, n_symbols, max_memory, epsilon):
    """Count contexts up to length N and keep the PST (see the module docstring).

    Returns the PST as arrays in depth order: ``parent`` (index of the context
    without its oldest symbol; -1 for the root), ``sym`` (the oldest symbol),
    ``depth``, and the next-symbol counts as CSR (``ptr``, ``pair_sym``,
    ``pair_count``), plus ``v0``.

    Positions whose current context w has (v(w)/v0) ln v(w) < ε are dropped
    before the next level: every extension u·w has P(uw) <= v(w)/v0 and a KL
    divergence of at most ln v(w) (each predicted symbol has probability at
    least 1/v(w) under its parent), so no extension can be significant.
    """
    K = n_symbols
    x = np.concatenate(seqs)
    offset = np.concatenate([np.arange(s.size) for s in seqs])  # index within its sequence
    v0 = x.size

    # Level 0: the empty context precedes every token.
    pos = np.arange(v0)
    ctx = np.zeros(v0, dtype=np.int64)
    count = np.array([v0], dtype=np.int64)
    pk, _, pc = _unique_inverse(x, K)
    levels = [dict(parent=np.array([-1]), sym=np.array([-1]), count=count, pk=pk, pc=pc,
                   significant=np.array([True]))]

    for n in range(1, max_memory + 1):
        prev = levels[-1]
        c = prev["count"]
        extendable = c * np.log(c) / v0 >= epsilon if epsilon > 0 else np.ones(c.size, bool)
        keep = extendable[ctx] & (offset[pos] >= n)
        if not keep.any():
            break
        pos, parent = pos[keep], ctx[keep]
        uniq, ctx, count = _unique_inverse(parent * K + x[pos - n], c.size * K)
        pk, _, pc = _unique_inverse(ctx * K + x[pos], uniq.size * K)
        par = uniq // K
        pair_ctx, pair_sym = pk // K, pk % K
        j = np.searchsorted(prev["pk"], par[pair_ctx] * K + pair_sym)
        dh = _delta_h(pair_ctx, pc, count, prev["pc"][j], c[par[pair_ctx]], v0, uniq.size)
        levels.append(dict(parent=par, sym=uniq % K, count=count, pk=pk, pc=pc,
                           significant=dh >= epsilon))

    # Suffix closure: a context is in the PST when it or an extension is significant.
    in_pst = [lv["significant"].copy() for lv in levels]
    for n in range(len(levels) - 1, 0, -1):
        in_pst[n - 1][levels[n]["parent"][in_pst[n]]] = True

    parent, sym, depth, ptr_counts, pair_sym, pair_count = [], [], [], [], [], []
    prev_map, start = None, 0
    for n, lv in enumerate(levels):
        sel = np.flatnonzero(in_pst[n])
        new_id = np.full(in_pst[n].size, -1, dtype=np.int64)
        new_id[sel] = start + np.arange(sel.size)
        parent.append(prev_map[lv["parent"][sel]] if n else np.array([-1]))
        sym.append(lv["sym"][sel])
        depth.append(np.full(sel.size, n))
        pair_ctx = lv["pk"] // K
        keep = in_pst[n][pair_ctx]
        ptr_counts.append(np.bincount(new_id[pair_ctx[keep]] - start, minlength=sel.size))
        pair_sym.append(lv["pk"][keep] % K)
        pair_count.append(lv["pc"][keep])
        prev_map, start = new_id, start + sel.size
    ptr = np.concatenate([[0], np.cumsum(np.concatenate(ptr_counts))])
    return dict(parent=np.concatenate(parent), sym=np.concatenate(sym),
                depth=np.concatenate(depth), ptr=ptr,
                pair_sym=np.concatenate(pair_sym), pair_count=np.concatenate(pair_count))


def _segment_ranges(starts, lengths):
    """Concatenated ``arange(s, s + l)`` for every (s, l), vectorised."""
    total = int(lengths.sum())
    seg = np.repeat(np.arange(lengths.size), lengths)
    first = np.concatenate([[0], np.cumsum(lengths)[:-1]])
    return np.repeat(starts, lengths) + np.arange(total) - first[seg], seg


class VLMM:
    """Variable length Markov model learned as a prediction suffix tree.

    Parameters
    ----------
    max_memory : int
        N, the longest memory (context length) considered. ``max_memory=1,
        epsilon=0`` is the first-order Markov model of Figure 4.
    epsilon : float
        ε, the threshold on the weighted Kullback-Leibler divergence of
        equation 5, in nats. 0 keeps every observed context up to N.

    Attributes (after :meth:`fit`)
    ------------------------------
    n_symbols : int
        |Σ|, the alphabet size; symbols are ``0 .. n_symbols - 1``.
    n_states : int
        |Q|, the number of automaton states (see the module docstring).
    n_contexts : int
        The number of PST contexts, the empty one included.
    states : list of tuple
        The memory of every state, oldest symbol first; ``states[0] == ()``
        is the initial state.
    start_probs : ndarray, shape (n_states,)
        π, the start-state distribution.

    Examples
    --------
    >>> m = VLMM(max_memory=2, epsilon=0.0).fit([0, 1, 0, 1, 0, 2])
    >>> m.n_states, m.states
    (5, [(), (0,), (1,), (1, 0), (0, 1)])
    >>> m.emission_probs(m.state_index((1, 0))).round(3).tolist()
    [0.0, 0.5, 0.5]
    >>> m.generate(6, mode="ml", start=(0,)).tolist()
    [1, 0, 1, 0, 1, 0]
    """

    def __init__(self, max_memory=5, epsilon=1e-4):
        self.max_memory = check_int(max_memory, "max_memory", minimum=0)
        self.epsilon = check_float(epsilon, "epsilon", minimum=0.0, allow_inf=True)
        self._fitted = False

    def __repr__(self):
        fitted = f", n_states={self.n_states}" if self._fitted else ""
        return f"VLMM(max_memory={self.max_memory}, epsilon={self.epsilon:g}{fitted})"

    # ------------------------------------------------------------------ fitting
    def fit(self, sequences, n_symbols=None):
        """Learn the model from one sequence of symbols or a list of them.

        Parameters
        ----------
        sequences : array_like of int, shape (n,), or list of them
            Symbols ``0 .. n_symbols - 1``. Contexts never span two sequences.
        n_symbols : int, optional
            |Σ|; defaults to the largest symbol + 1.

        Returns
        -------
        self
        """
        seqs = check_sequences(sequences, "sequences")
        top = max(int(s.max()) for s in seqs) + 1
        if n_symbols is None:
            n_symbols = top
        n_symbols = check_int(n_symbols, "n_symbols", minimum=1)
        if n_symbols < top:
            raise ValueError(f"n_symbols={n_symbols} but sequences hold symbol {top - 1}")
        self.n_symbols = n_symbols
        pst = _count_prefix_tree(seqs, n_symbols, self.max_memory, self.epsilon)
        self._build(pst)
        x = np.concatenate(seqs)
        first = np.repeat(np.cumsum([0] + [s.size for s in seqs[:-1]]), [s.size for s in seqs])
        after = self._recognise(x, first)
        before = np.where(np.arange(x.size) == first, 0, np.roll(after, 1))
        self._set_start_counts(np.bincount(before, minlength=self.n_states))
        return self

    def _build(self, pst):
        """Automaton and smoothing tables from the PST arrays of ``_count_prefix_tree``."""
        K = self.n_symbols
        p_parent, p_sym, p_depth = pst["parent"], pst["sym"], pst["depth"]
        p_ptr, p_pair_sym, p_pair_count = pst["ptr"], pst["pair_sym"], pst["pair_count"]
        n_pst = p_parent.size
        p_count = np.add.reduceat(p_pair_count, p_ptr[:-1])
        p_distinct = np.diff(p_ptr)

        # States: every substring of a PST context. The PST is suffix-closed, so
        # those are the prefixes of PST contexts, and the length-n prefix of
        # a·p (a the oldest symbol, p the parent) is a·(length n-1 prefix of p):
        # one integer key, id(prefix of p) * K + a, per context and length.
        depth_max = int(p_depth.max())
        pre = np.zeros(n_pst, dtype=np.int64)  # id of each context's length-n prefix
        last = np.full(n_pst, -1, dtype=np.int64)  # newest symbol of that prefix
        pst_state = np.zeros(n_pst, dtype=np.int64)
        keys_by_depth, parent_by_depth, sym_by_depth = [], [], []
        prefix_of, last_of = [np.array([-1])], [np.array([-1])]
        n_states = 1
        for n in range(1, depth_max + 1):
            w = np.flatnonzero(p_depth >= n)
            keys = pre[p_parent[w]] * K + p_sym[w]
            uniq, inverse = np.unique(keys, return_inverse=True)
            last_w = p_sym[w] if n == 1 else last[p_parent[w]]
            rep = np.zeros(uniq.size, dtype=np.int64)
            rep[inverse[::-1]] = w[::-1]  # one context having each state as prefix
            prefix_of.append(pre[rep] if n > 1 else np.zeros(uniq.size, dtype=np.int64))
            new_pre = np.zeros(n_pst, dtype=np.int64)
            new_pre[w] = n_states + inverse
            new_last = np.full(n_pst, -1, dtype=np.int64)
            new_last[w] = last_w
            last_of.append(new_last[rep])
            pre, last = new_pre, new_last
            at_n = w[p_depth[w] == n]
            pst_state[at_n] = pre[at_n]
            keys_by_depth.append(uniq)
            parent_by_depth.append(uniq // K)
            sym_by_depth.append(uniq % K)
            n_states += uniq.size
        self._child_keys = np.concatenate(keys_by_depth) if keys_by_depth else np.zeros(0, np.int64)
        self._st_parent = np.concatenate([[-1]] + parent_by_depth)
        self._st_sym = np.concatenate([[-1]] + sym_by_depth)
        self._st_depth = np.concatenate([[0]] + [np.full(k.size, n + 1)
                                                 for n, k in enumerate(keys_by_depth)])
        prefix = np.concatenate(prefix_of)
        last = np.concatenate(last_of)
        self.n_states = n_states
        self.n_contexts = n_pst

        # Each state's PST context: itself if it is one, else its parent's.
        is_pst = np.zeros(n_states, dtype=bool)
        is_pst[pst_state] = True
        st_ctx = np.zeros(n_states, dtype=np.int64)  # index into the PST
        st_ctx[pst_state] = np.arange(n_pst)
        st_first = np.searchsorted(self._st_depth, np.arange(depth_max + 2))
        for n in range(1, depth_max + 1):
            block = np.arange(st_first[n], st_first[n + 1])
            plain = block[~is_pst[block]]
            st_ctx[plain] = st_ctx[self._st_parent[plain]]
        self._pst_state, self._st_ctx = pst_state, st_ctx
        self._p_parent, self._p_ptr = p_parent, p_ptr
        self._p_pair_sym, self._p_pair_count = p_pair_sym, p_pair_count
        self._p_count, self._p_distinct = p_count, p_distinct
        self._p_pair_keys = np.repeat(np.arange(n_pst), p_distinct) * K + p_pair_sym

        # ΔH of equation 5 for every PST context against its parent (root: NaN).
        self._p_delta_h = np.full(n_pst, np.nan)
        if n_pst > 1:
            pair_ctx = np.repeat(np.arange(n_pst), p_distinct)
            ok = pair_ctx > 0
            pj = np.searchsorted(self._p_pair_keys, p_parent[pair_ctx[ok]] * K + p_pair_sym[ok])
            dh = _delta_h(pair_ctx[ok], p_pair_count[ok], p_count,
                          p_pair_count[pj], p_count[p_parent[pair_ctx[ok]]], p_count[0], n_pst)
            self._p_delta_h[1:] = dh[1:]

        # Transitions: for each state, the symbols its context has seen.
        ctx = st_ctx
        lengths = p_distinct[ctx]
        src, tr_state = _segment_ranges(p_ptr[ctx], lengths)
        tr_sym = p_pair_sym[src]
        tr_prob = p_pair_count[src] / p_count[ctx[tr_state]]
        self._tr_ptr = np.concatenate([[0], np.cumsum(lengths)])
        self._tr_keys = tr_state * K + tr_sym
        self._tr_sym, self._tr_prob = tr_sym, tr_prob
        # τ(q, a): the state q·a if it exists, else τ(q without its oldest symbol, a).
        app_keys = prefix[1:] * K + last[1:]
        app_order = np.argsort(app_keys)
        app_keys, app_state = app_keys[app_order], app_order + 1
        tr_next = np.zeros(tr_sym.size, dtype=np.int64)
        for n in range(0, depth_max + 1):
            lo, hi = self._tr_ptr[st_first[n]], self._tr_ptr[st_first[n + 1]]
            keys = self._tr_keys[lo:hi]
            k = np.minimum(np.searchsorted(app_keys, keys), max(app_keys.size - 1, 0))
            hit = app_keys[k] == keys if app_keys.size else np.zeros(keys.size, bool)
            nxt = np.where(hit, app_state[k] if app_keys.size else 0, 0)
            if n > 0:
                miss = np.flatnonzero(~hit)
                back = self._st_parent[tr_state[lo:hi][miss]] * K + tr_sym[lo:hi][miss]
                nxt[miss] = tr_next[np.searchsorted(self._tr_keys[:lo], back)]
            tr_next[lo:hi] = nxt
        self._tr_next = tr_next
        # Sampling table: q + cumulative probability within q's segment, from
        # integer cumulative counts so each segment ends at exactly q + 1.
        tr_count = p_pair_count[src]
        cum = np.cumsum(tr_count)
        seg_start = np.concatenate([[0], cum[self._tr_ptr[1:-1] - 1]])
        within = (cum - np.repeat(seg_start, lengths)) / p_count[ctx[tr_state]]
        self._tr_cum = tr_state + within
        # Most likely transition of each state (ties: the smallest symbol).
        order = np.lexsort((tr_sym, -tr_prob, tr_state))
        self._tr_ml = order[self._tr_ptr[:-1]]
        self._states_cache = None
        self._fitted = True

    def _set_start_counts(self, start_counts):
        self._start_counts = start_counts
        self.start_probs = start_counts / start_counts.sum()

    def _walk(self, x, pos, floor):
        """Longest suffix in Q of ``x[floor .. pos]`` for every position, vectorised.

        Returns the state index for each entry of ``pos``; ``floor`` (per
        position) is the first index the memory may reach back to.
        """
        K, keys = self.n_symbols, self._child_keys
        cur = np.zeros(pos.size, dtype=np.int64)
        active = np.flatnonzero(pos >= floor)
        for j in range(self.max_memory):
            if active.size == 0 or keys.size == 0:
                break
            key = cur[active] * K + x[pos[active] - j]
            k = np.minimum(np.searchsorted(keys, key), keys.size - 1)
            hit = keys[k] == key
            active, k = active[hit], k[hit]
            cur[active] = k + 1
            active = active[pos[active] - j - 1 >= floor[active]]
        return cur

    # --------------------------------------------------------------- inspection
    def _check_fitted(self):
        if not self._fitted:
            raise RuntimeError(_NO_FIT)

    def _check_state(self, i, name="i"):
        i = check_int(i, name)
        if not 0 <= i < self.n_states:
            raise ValueError(f"{name}={i} is not a state index (0 .. {self.n_states - 1})")
        return i

    def _check_symbol(self, a, name="a"):
        a = check_int(a, name)
        if not 0 <= a < self.n_symbols:
            raise ValueError(f"{name}={a} is outside the alphabet 0 .. {self.n_symbols - 1}")
        return a

    @property
    def states(self):
        """Memory of every state, oldest symbol first; ``states[0]`` is ``()``."""
        self._check_fitted()
        if self._states_cache is None:
            rows = [np.zeros((1, 0), dtype=np.int64)]
            first = np.searchsorted(self._st_depth, np.arange(self._st_depth[-1] + 2))
            for n in range(1, self._st_depth[-1] + 1):
                block = slice(first[n], first[n + 1])
                up = rows[n - 1][self._st_parent[block] - first[n - 1]]
                rows.append(np.column_stack([self._st_sym[block], up]))
            self._states_cache = [tuple(r) for rows_n in rows for r in rows_n.tolist()]
        return self._states_cache

    def state_index(self, memory):
        """Index of the state whose memory is ``memory`` (oldest symbol first)."""
        self._check_fitted()
        mem = check_symbols(list(memory), "memory", self.n_symbols)
        if mem.size > self.max_memory:
            raise ValueError(f"memory of length {mem.size} is longer than max_memory={self.max_memory}")
        found = self._walk(mem, np.array([mem.size - 1]), np.array([0]))[0] if mem.size else 0
        if self._st_depth[found] != mem.size:
            raise ValueError(f"memory {tuple(mem.tolist())} is not a state of this model")
        return int(found)

    def memory_lengths(self):
        """len(q) for every state q: the data of the histograms of Figures 3 and 8."""
        self._check_fitted()
        return self._st_depth.copy()

    def context_table(self):
        """The PST as a table: memory, count v(w), next-symbol counts, ΔH, significance.

        Returns
        -------
        pandas.DataFrame
            One row per PST context (``memory`` oldest symbol first), with
            ``count`` v(w), ``next_counts`` {a: v(wa)}, ``delta_h`` (equation 5,
            NaN for the empty context) and ``significant`` (ΔH >= ε; a context
            that is not significant is in the tree because an extension is).
        """
        import pandas as pd
        self._check_fitted()
        states = self.states
        rows = []
        for c in range(self.n_contexts):
            lo, hi = self._p_ptr[c], self._p_ptr[c + 1]
            rows.append(dict(
                memory=states[self._pst_state[c]], depth=len(states[self._pst_state[c]]),
                count=int(self._p_count[c]),
                next_counts={int(a): int(v) for a, v in zip(self._p_pair_sym[lo:hi],
                                                           self._p_pair_count[lo:hi])},
                delta_h=float(self._p_delta_h[c]),
                significant=bool(c == 0 or self._p_delta_h[c] >= self.epsilon)))
        return pd.DataFrame(rows)

    def transition(self, i, a):
        """τ(q_i, a): the index of the state reached from state ``i`` on symbol ``a``.

        Where γ(q_i, a) = 0 (an unseen event) this is the paper's back-off: the
        initial state, then ``a`` (Section 3.2.2).
        """
        self._check_fitted()
        i, a = self._check_state(i), self._check_symbol(a)
        return int(self._step(np.array([i]), np.array([a]))[0])

    def _step(self, states, symbols):
        """τ for arrays of states and symbols, with back-off for unseen events."""
        keys = states * self.n_symbols + symbols
        k = np.minimum(np.searchsorted(self._tr_keys, keys), self._tr_keys.size - 1)
        hit = self._tr_keys[k] == keys
        out = self._tr_next[k]
        if not hit.all():
            root_keys = symbols[~hit]
            kr = np.minimum(np.searchsorted(self._tr_keys, root_keys), self._tr_keys.size - 1)
            out[~hit] = np.where(self._tr_keys[kr] == root_keys, self._tr_next[kr], 0)
        return out

    def emission_probs(self, i):
        """γ(q_i, ·), the maximum-likelihood next-symbol distribution (equation 6).

        Returns
        -------
        ndarray, shape (n_symbols,)
            Sums to one; symbols never seen after the state's context are zero.
        """
        self._check_fitted()
        i = self._check_state(i)
        lo, hi = self._tr_ptr[i], self._tr_ptr[i + 1]
        out = np.zeros(self.n_symbols)
        out[self._tr_sym[lo:hi]] = self._tr_prob[lo:hi]
        return out

    # --------------------------------------------------------------- prediction
    def _pst_context(self, x, floor=None):
        """PST context predicting each x[t] from x[floor .. t-1] (no back-off)."""
        pos = np.arange(x.size) - 1
        floor = np.zeros(x.size, dtype=np.int64) if floor is None else floor
        return self._st_ctx[self._walk(x, pos, floor)]

    def _smoothed(self, ctx, symbols):
        """Interpolated Witten-Bell P(symbol | context) for arrays (module docstring)."""
        p = np.zeros(ctx.size)
        weight = np.ones(ctx.size)
        cur = ctx.copy()
        active = np.arange(ctx.size)
        K = self.n_symbols
        while active.size:
            c = cur[active]
            keys = c * K + symbols[active]
            k = np.minimum(np.searchsorted(self._p_pair_keys, keys), self._p_pair_keys.size - 1)
            cnt = np.where(self._p_pair_keys[k] == keys, self._p_pair_count[k], 0)
            v, u = self._p_count[c], self._p_distinct[c]
            p[active] += weight[active] * cnt / (v + u)
            weight[active] *= u / (v + u)
            cur[active] = self._p_parent[c]
            active = active[c > 0]
        return p + weight / K

    def predict_proba(self, history):
        """Smoothed predictive distribution of the next symbol after ``history``.

        Parameters
        ----------
        history : array_like of int, shape (t,)
            The symbols seen so far (may be empty).

        Returns
        -------
        ndarray, shape (n_symbols,)
            Strictly positive and summing to one (interpolated Witten-Bell).
        """
        self._check_fitted()
        h = check_symbols(history, "history", self.n_symbols)
        x = np.concatenate([h, [0]])
        ctx = self._pst_context(x)[-1]
        K = self.n_symbols
        return self._smoothed(np.full(K, ctx), np.arange(K))

    def log_loss(self, sequence):
        """Mean -log2 of :meth:`predict_proba` over a sequence, in bits per symbol.

        ``sequence`` may also be a list of sequences; each is predicted from its
        own start and the mean is over all their symbols.
        """
        self._check_fitted()
        seqs = check_sequences(sequence, "sequence", self.n_symbols)
        total = sum(float(-np.log2(self._smoothed(self._pst_context(s), s)).sum()) for s in seqs)
        return total / sum(s.size for s in seqs)

    def recognise(self, sequence):
        """State after each symbol, in the paper's recognition mode (Section 3.2.2).

        Starting in the initial state, every symbol makes the transition τ;
        a symbol the current state emits with probability zero is an unseen
        event: the model returns to the initial state, losing its memory, and
        takes the symbol from there.

        Returns
        -------
        ndarray of int, shape (len(sequence),)
        """
        self._check_fitted()
        x = check_symbols(sequence, "sequence", self.n_symbols)
        return self._recognise(x)

    def _gamma_positive(self, states, symbols):
        keys = states * self.n_symbols + symbols
        k = np.minimum(np.searchsorted(self._tr_keys, keys), self._tr_keys.size - 1)
        return self._tr_keys[k] == keys

    def _truncate(self, states, length):
        """The suffix of each state's memory with at most ``length`` symbols."""
        states = states.copy()
        for _ in range(self.max_memory):
            long = self._st_depth[states] > length
            if not long.any():
                break
            states[long] = self._st_parent[states[long]]
        return states

    def _recognise(self, x, seq_start=None):
        # Without back-off, the state after x[t] is the longest suffix of x[:t+1]
        # in Q. A shorter memory has seen at least the symbols a longer one has,
        # so unseen events can only occur where they occur without back-off; only
        # those few candidates are checked in order, the rest is vectorised.
        # ``seq_start`` (per position) lets several sequences go through at once.
        T = x.size
        if T == 0:
            return np.zeros(0, dtype=np.int64)
        t_all = np.arange(T)
        seq_start = np.zeros(T, dtype=np.int64) if seq_start is None else seq_start
        free = self._walk(x, t_all, seq_start)
        before = np.where(t_all == seq_start, 0, np.roll(free, 1))
        candidates = np.flatnonzero(~self._gamma_positive(before, x))
        reset = seq_start.copy()  # the position each memory reaches back to
        last = 0
        for t in candidates:
            last = max(last, int(seq_start[t]))
            state = 0 if t == last else int(self._truncate(free[t - 1:t], t - last)[0])
            if not self._gamma_positive(np.array([state]), x[t:t + 1])[0]:
                last = t
                reset[t] = t
        start = np.maximum.accumulate(reset)
        return self._truncate(free, t_all - start + 1)

    # --------------------------------------------------------------- generation
    def _start_states(self, start, n_chains, rng, mode):
        if start is None:
            if mode == "ml":
                return np.full(n_chains, int(np.argmax(self.start_probs)))
            cum = np.cumsum(self._start_counts)
            return np.searchsorted(cum, rng.random(n_chains) * cum[-1], side="right")
        if isinstance(start, (tuple, list)):
            return np.full(n_chains, self.state_index(start))
        return np.full(n_chains, self._check_state(start, "start"))

    def _run(self, states, n_steps, rng, mode):
        """Advance many chains in lockstep: symbols (n_chains, n_steps) and states after."""
        symbols = np.empty((states.size, n_steps), dtype=np.int64)
        visited = np.empty((states.size, n_steps), dtype=np.int64)
        cur = states.astype(np.int64).copy()
        for t in range(n_steps):
            if mode == "ml":
                k = self._tr_ml[cur]
            else:
                k = np.searchsorted(self._tr_cum, cur + rng.random(cur.size), side="right")
                k = np.minimum(k, self._tr_ptr[cur + 1] - 1)  # q + u may round up to q + 1
            symbols[:, t] = self._tr_sym[k]
            cur = self._tr_next[k]
            visited[:, t] = cur
        return symbols, visited

    def generate(self, n, rng=None, mode="stochastic", start=None, return_states=False):
        """Generate ``n`` symbols by traversing the automaton (Section 3.2.1).

        Parameters
        ----------
        n : int
            Number of symbols.
        rng : numpy.random.Generator, int or None
            Source of randomness for ``mode="stochastic"`` and for sampling the
            start state; unused by ``mode="ml"``.
        mode : {"stochastic", "ml"}
            Sample each transition from γ, or take the most likely one
            (ties: the smallest symbol).
        start : int, tuple or None
            Start state (index or memory). None samples it from π
            (``"stochastic"``) or takes the most probable state (``"ml"``).
        return_states : bool
            Also return the state after each symbol.

        Returns
        -------
        symbols : ndarray of int, shape (n,)
        states : ndarray of int, shape (n,)
            Only with ``return_states=True``.
        """
        self._check_fitted()
        n = check_int(n, "n", minimum=0)
        if mode not in ("stochastic", "ml"):
            raise ValueError(f"mode must be 'stochastic' or 'ml', got {mode!r}")
        rng = check_rng(rng)
        s0 = self._start_states(start, 1, rng, mode)
        symbols, states = self._run(s0, n, rng, mode)
        return (symbols[0], states[0]) if return_states else symbols[0]

    # ----------------------------------------------------------- serialisation
    def to_dict(self):
        """The fitted model as plain JSON-ready data (counts only; all else is derived)."""
        self._check_fitted()
        states = self.states
        contexts = []
        for c in range(self.n_contexts):
            lo, hi = self._p_ptr[c], self._p_ptr[c + 1]
            contexts.append([list(states[self._pst_state[c]]),
                             self._p_pair_sym[lo:hi].tolist(), self._p_pair_count[lo:hi].tolist()])
        nz = np.flatnonzero(self._start_counts)
        return {"format": FORMAT, "version": VERSION, "max_memory": self.max_memory,
                "epsilon": self.epsilon, "n_symbols": self.n_symbols, "contexts": contexts,
                "start_counts": [[list(states[i]), int(self._start_counts[i])] for i in nz]}

    def save(self, path):
        """Write the model as versioned JSON (atomically)."""
        data = self.to_dict()
        data["epsilon"] = repr(self.epsilon) if not np.isfinite(self.epsilon) else self.epsilon
        _io.write_text(path, json.dumps(data, separators=(",", ":")) + "\n")

    @classmethod
    def load(cls, path):
        """Read a model written by :meth:`save`; malformed files raise ValueError."""
        path = Path(path)
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except json.JSONDecodeError as exc:
            raise ValueError(f"{path} is not a VLMM model file (truncated or not JSON: {exc})") from None
        return cls.from_dict(data, source=str(path))

    @classmethod
    def from_dict(cls, data, source="model data"):
        """Rebuild a model from :meth:`to_dict` output, checking every field."""
        def bad(why):
            return ValueError(f"{source} is not a valid VLMM model: {why}")
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise bad(f"'format' must be {FORMAT!r}")
        if data.get("version") != VERSION:
            raise bad(f"unsupported version {data.get('version')!r} (this library reads {VERSION})")
        try:
            eps = data["epsilon"]
            model = cls(data["max_memory"], float(eps) if isinstance(eps, str) else eps)
            K = check_int(data["n_symbols"], "n_symbols", minimum=1)
            contexts, start_counts = data["contexts"], data["start_counts"]
            if not isinstance(contexts, list) or not contexts:
                raise ValueError("'contexts' must be a non-empty list")
            by_depth = {}
            for item in contexts:
                memory, syms, counts = item
                mem = tuple(check_symbols(memory, "context memory", K).tolist())
                if len(mem) > model.max_memory:
                    raise ValueError(f"context {mem} is longer than max_memory")
                by_depth.setdefault(len(mem), []).append((mem, syms, counts))
            if [m for m, _, _ in by_depth.get(0, [])] != [()]:
                raise ValueError("the empty context must appear exactly once")
            index = {}
            parent, sym, depth, pair_sym, pair_count, lengths = [], [], [], [], [], []
            for n in sorted(by_depth):
                level = []
                for mem, syms, counts in by_depth[n]:
                    if mem in index or any(mem == m for m, *_ in level):
                        raise ValueError(f"context {mem} appears twice")
                    if n and mem[1:] not in index:
                        raise ValueError(f"context {mem} has no parent {mem[1:]}")
                    level.append((mem, index[mem[1:]] if n else -1, syms, counts))
                for mem, par, syms, counts in sorted(level, key=lambda r: (r[1], r[0][:1])):
                    s = check_symbols(syms, "next symbols", K)
                    c = np.asarray(counts)
                    if (c.dtype.kind not in "iu" or c.shape != s.shape or s.size == 0
                            or (c <= 0).any()):
                        raise ValueError(f"context {mem} needs positive integer counts, "
                                         "one per next symbol")
                    if np.any(np.diff(s) <= 0):
                        raise ValueError(f"context {mem} must list its next symbols in "
                                         "increasing order")
                    if n:
                        seen = dict(zip(pair_sym[par].tolist(), pair_count[par].tolist()))
                        if any(seen.get(a, 0) < v for a, v in zip(s.tolist(), c.tolist())):
                            raise ValueError(f"context {mem} is followed by a symbol more often "
                                             "than its parent is")
                    index[mem] = len(index)
                    parent.append(par)
                    sym.append(mem[0] if mem else -1)
                    depth.append(n)
                    pair_sym.append(s)
                    pair_count.append(c.astype(np.int64))
                    lengths.append(s.size)
            if sorted(by_depth) != list(range(len(by_depth))):
                raise ValueError("context depths must run 0, 1, 2, ... without gaps")
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            raise bad(str(exc)) from None
        model.n_symbols = K
        pst = dict(parent=np.array(parent), sym=np.array(sym), depth=np.array(depth),
                   ptr=np.concatenate([[0], np.cumsum(lengths)]),
                   pair_sym=np.concatenate(pair_sym), pair_count=np.concatenate(pair_count))
        model._build(pst)
        counts = np.zeros(model.n_states, dtype=np.int64)
        try:
            for memory, count in start_counts:
                counts[model.state_index(memory)] += check_int(count, "start count", minimum=1)
        except (TypeError, ValueError) as exc:
            raise bad(f"start_counts: {exc}") from None
        if counts.sum() == 0:
            raise bad("start_counts is empty")
        model._set_start_counts(counts)
        return model

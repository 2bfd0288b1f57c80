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
  (and the empty context). ``n_contexts`` counts its nodes, ``n_leaves`` the
  nodes no longer context extends.
* The states Q are every substring of a PST context. Prefixes are needed as
  well as suffixes (Ron, Singer and Tishby's PST-to-automaton construction):
  with them, τ(q, a) = the longest suffix of q·a in Q is always the state of
  the whole history. A state added only for closure predicts with its longest
  suffix in the PST, so the automaton and the tree give the same predictions.
  ``n_states`` counts Q, the largest of the three counts.
* γ(q, ·) is the maximum-likelihood estimate of equation 6 at q's PST context.
  Every context was followed by some symbol in training (that is how it was
  counted), so every state has a continuation and generation never stalls;
  nor does it ever take a transition of probability zero.
* π(q) is the relative frequency with which q is the PST context that predicts
  a training token (so π is zero on states added only for closure). It is
  read off the counts: v(q) minus the counts of q's one-symbol extensions in
  the PST. The paper uses π to start "entirely hypothetical" sequences
  anywhere in the routine; with one training sequence (as for the paper's
  silhouettes) the states at sequence starts alone would make π a point mass.

Prediction (:meth:`VLMM.predict_proba`, :meth:`VLMM.log_loss`) needs a proper,
strictly positive distribution, which the paper's back-off is not. By default
(``smoothing="witten-bell"``) we use interpolated Witten-Bell smoothing (PPM's
escape method C, blended) along the suffix chain of the matching context: with
u(w) distinct symbols seen after w,

    P(a | w) = (v(wa) + u(w) P(a | w')) / (v(w) + u(w)),    w' = w without its oldest symbol,

bottoming out in the uniform distribution 1/|Σ|. It has no free parameter.

``smoothing="kneser-ney"`` (beyond the paper) is interpolated Kneser-Ney with
modified discounts (Chen and Goodman 1998) on the same chain. The matching
context predicts from its counts, each shorter context on its chain from
continuation counts N1+(•w a), the number of distinct symbols b with
v(b w a) > 0 (how many contexts a is new in, rather than how often it follows):

    P(a | w) = (max(c(wa) - D(c(wa)), 0) + Σ_b D(c(wb)) P(a | w')) / Σ_b c(wb),

with c = v at the matching context and c = N1+ below it, and discounts D1, D2,
D3+ per depth from the count-of-counts of the PST's counts (for the matching
context) and of the continuation counts of contexts with an extension in the
PST (:func:`vlmm.selection.kn_discounts`). It has no free parameter either. A
pruned PST keeps the continuation counts of the contexts that use them, which
the pruned extensions would otherwise take with them.

The batch methods :meth:`VLMM.step` (τ), :meth:`VLMM.sample_start` (π),
:meth:`VLMM.sample` (chains advancing in lockstep) and :meth:`VLMM.recognise`
are what the behaviour models build on.
"""
from dataclasses import dataclass, field

import numpy as np

from . import counting
from ._base import Estimator, deprecated_alias
from ._checks import (
    check_float,
    check_index_array,
    check_int,
    check_mode,
    check_rng,
    check_sequences,
    check_symbols,
)
from .selection import (
    check_cv,
    check_epsilon,
    count_of_counts,
    cross_validate,
    discount_class,
    epsilon_grid,
    kn_discounts,
)

FORMAT = "vlmm-model"
VERSION = 3
SMOOTHINGS = ("witten-bell", "kneser-ney")
SELECTION_COLUMNS = ["max_memory", "epsilon", "bits_per_symbol", "se", "n_contexts", "chosen"]

# --------------------------------------------------------------------- helpers
def _check_training(sequences, n_symbols):
    """Training sequences as int64 arrays, and |Σ| (default: the largest symbol + 1)."""
    seqs = check_sequences(sequences, "sequences")
    top = max(int(s.max()) for s in seqs) + 1
    if n_symbols is None:
        n_symbols = top
    n_symbols = check_int(n_symbols, "n_symbols", minimum=1)
    if n_symbols < top:
        raise ValueError(f"n_symbols={n_symbols} but sequences hold symbol {top - 1}")
    return seqs, n_symbols


def _lookup(sorted_keys, keys):
    """Position of each key in a sorted key array, and whether it is there."""
    if sorted_keys.size == 0:
        return np.zeros(np.shape(keys), dtype=np.intp), np.zeros(np.shape(keys), dtype=bool)
    k = np.searchsorted(sorted_keys, keys)
    np.minimum(k, sorted_keys.size - 1, out=k)
    return k, sorted_keys[k] == keys


def _segment_ranges(starts, lengths):
    """Concatenated ``arange(s, s + l)`` for every (s, l), vectorised."""
    total = int(lengths.sum())
    seg = np.repeat(np.arange(lengths.size), lengths)
    first = np.concatenate([[0], np.cumsum(lengths)[:-1]])
    return np.repeat(starts, lengths) + np.arange(total) - first[seg], seg


# ------------------------------------------------------- the automaton, in parts
@dataclass
class _Tree:
    """The PST: contexts in depth order, next-symbol counts as CSR, smoothing tables."""
    parent: np.ndarray      # context without its oldest symbol (-1 for the root)
    sym: np.ndarray         # its oldest symbol
    depth: np.ndarray
    ptr: np.ndarray         # next symbols of context c: pair_sym[ptr[c]:ptr[c + 1]]
    pair_sym: np.ndarray
    pair_count: np.ndarray  # v(w a)
    count: np.ndarray       # v(w)
    distinct: np.ndarray    # u(w), the number of distinct next symbols (Witten-Bell)
    pair_keys: np.ndarray   # c * |Σ| + a, sorted: for looking up v(w a)
    delta_h: np.ndarray     # equation 5 against the parent (NaN for the root)
    pair_cont: np.ndarray   # N1+(•w a), for contexts with an extension in the PST (Kneser-Ney)
    _kn: list = field(default=None, repr=False, compare=False)

    @classmethod
    def from_counts(cls, raw, n_symbols):
        K = n_symbols
        parent, ptr, pair_sym, pair_count = raw["parent"], raw["ptr"], raw["pair_sym"], raw["pair_count"]
        count = np.add.reduceat(pair_count, ptr[:-1])
        distinct = np.diff(ptr)
        owner = np.repeat(np.arange(parent.size), distinct)
        pair_keys = owner * K + pair_sym
        delta_h = np.full(parent.size, np.nan)
        if parent.size > 1:
            ok = owner > 0
            j = np.searchsorted(pair_keys, parent[owner[ok]] * K + pair_sym[ok])
            dh = counting.delta_h(owner[ok], pair_count[ok], count, pair_count[j], count[parent[owner[ok]]],
                                  count[0], parent.size)
            delta_h[1:] = dh[1:]
        pair_cont = raw.get("pair_cont")
        if pair_cont is None:
            pair_cont = np.zeros(pair_count.size, dtype=np.int64)
        return cls(parent, raw["sym"], raw["depth"], ptr, pair_sym, pair_count, count, distinct,
                   pair_keys, delta_h, pair_cont)

    def kneser_ney(self):
        """Interpolated Kneser-Ney tables (module docstring), computed once.

        Returns per pair the discounted count max(c - D(c), 0) of the raw and
        of the continuation counts, and per context the raw total v(w), the
        continuation total Σ_a N1+(•w a), and the back-off masses Σ_a D(c).
        Discounts are estimated per depth from the count-of-counts of the
        PST's pairs (raw counts) and of its inner contexts' pairs
        (continuation counts).
        """
        if self._kn is None:
            depth_max = int(self.depth.max())
            owner = np.repeat(np.arange(self.parent.size), self.distinct)
            d = self.depth[owner]
            tables = []
            for values in (self.pair_count, self.pair_cont):
                D = kn_discounts(count_of_counts(values, d, depth_max + 1))
                disc = D[d, discount_class(values)]
                mass = np.bincount(owner, weights=disc, minlength=self.parent.size)
                total = np.bincount(owner, weights=values, minlength=self.parent.size)
                tables.append((np.maximum(values - disc, 0), total, mass))
            self._kn = tables
        return self._kn

    @property
    def leaves(self):
        """Contexts that no longer context in the PST extends."""
        has_child = np.zeros(self.parent.size, dtype=bool)
        has_child[self.parent[1:]] = True
        return np.flatnonzero(~has_child)

    def occupancy(self):
        """Training tokens each context predicts: v(w) minus v of its extensions a·w."""
        children = np.bincount(self.parent[1:], weights=self.count[1:], minlength=self.parent.size)
        return self.count - children.astype(np.int64)


@dataclass
class _States:
    """Q: every substring of a PST context, in depth order (``states[0]`` is the root)."""
    parent: np.ndarray      # the state without its oldest symbol
    sym: np.ndarray         # its oldest symbol
    depth: np.ndarray
    child_keys: np.ndarray  # parent * |Σ| + sym of states 1.., sorted: for walking suffixes
    context: np.ndarray     # the PST context each state predicts with (its longest suffix in the PST)
    of_context: np.ndarray  # the state of each PST context
    prefix: np.ndarray      # the state without its newest symbol (-1 for the root)
    last: np.ndarray        # its newest symbol

    @classmethod
    def from_tree(cls, tree, n_symbols):
        """The states of a PST (suffix-closed, so Q is the prefixes of its contexts).

        The length-n prefix of a·p (a the oldest symbol, p the parent) is
        a·(length n-1 prefix of p): one integer key, id(prefix of p) * |Σ| + a,
        per context and length.
        """
        K = n_symbols
        n_pst = tree.parent.size
        depth_max = int(tree.depth.max())
        pre = np.zeros(n_pst, dtype=np.int64)      # id of each context's length-n prefix
        last = np.full(n_pst, -1, dtype=np.int64)  # newest symbol of that prefix
        of_context = np.zeros(n_pst, dtype=np.int64)
        keys_by_depth, prefix_of, last_of = [], [np.array([-1])], [np.array([-1])]
        n_states = 1
        for n in range(1, depth_max + 1):
            w = np.flatnonzero(tree.depth >= n)
            keys = pre[tree.parent[w]] * K + tree.sym[w]
            uniq, inverse = np.unique(keys, return_inverse=True)
            last_w = tree.sym[w] if n == 1 else last[tree.parent[w]]
            rep = np.zeros(uniq.size, dtype=np.int64)
            rep[inverse[::-1]] = w[::-1]  # one context having each state as prefix
            prefix_of.append(pre[rep] if n > 1 else np.zeros(uniq.size, dtype=np.int64))
            pre = np.zeros(n_pst, dtype=np.int64)
            pre[w] = n_states + inverse
            new_last = np.full(n_pst, -1, dtype=np.int64)
            new_last[w] = last_w
            last = new_last
            last_of.append(last[rep])
            at_n = w[tree.depth[w] == n]
            of_context[at_n] = pre[at_n]
            keys_by_depth.append(uniq)
            n_states += uniq.size
        child_keys = np.concatenate(keys_by_depth) if keys_by_depth else np.zeros(0, np.int64)
        depth = np.concatenate([[0]] + [np.full(k.size, n + 1) for n, k in enumerate(keys_by_depth)])
        parent = np.concatenate([[-1], child_keys // K])
        sym = np.concatenate([[-1], child_keys % K])
        # Each state's PST context: itself if it is one, else its parent's.
        context = np.full(n_states, -1, dtype=np.int64)
        context[of_context] = np.arange(n_pst)
        first = np.searchsorted(depth, np.arange(depth_max + 2))
        for n in range(1, depth_max + 1):
            block = np.arange(first[n], first[n + 1])
            plain = block[context[block] < 0]
            context[plain] = context[parent[plain]]
        return cls(parent, sym, depth, child_keys, context, of_context,
                   np.concatenate(prefix_of), np.concatenate(last_of))

    @property
    def size(self):
        return self.parent.size

    @property
    def first(self):
        """Index of the first state of each depth 0 .. N + 1."""
        return np.searchsorted(self.depth, np.arange(self.depth[-1] + 2))

    def walk(self, x, pos, floor, max_memory, n_symbols):
        """Longest suffix in Q of ``x[floor .. pos]`` for every position, vectorised.

        ``floor`` (per position) is the first index the memory may reach back to.
        """
        cur = np.zeros(pos.size, dtype=np.int64)
        active = np.flatnonzero(pos >= floor)
        for j in range(max_memory):
            if active.size == 0 or self.child_keys.size == 0:
                break
            k, hit = _lookup(self.child_keys, cur[active] * n_symbols + x[pos[active] - j])
            active, k = active[hit], k[hit]
            cur[active] = k + 1
            active = active[pos[active] - j - 1 >= floor[active]]
        return cur

    def truncate(self, states, length, max_memory):
        """The suffix of each state's memory with at most ``length`` symbols."""
        states = states.copy()
        for _ in range(max_memory):
            long = self.depth[states] > length
            if not long.any():
                break
            states[long] = self.parent[states[long]]
        return states


@dataclass
class _Transitions:
    """τ and γ as CSR over states: state q's transitions are ``ptr[q]:ptr[q + 1]``."""
    ptr: np.ndarray
    keys: np.ndarray    # q * |Σ| + a, sorted
    sym: np.ndarray
    prob: np.ndarray    # γ(q, a), equation 6
    next: np.ndarray    # τ(q, a)
    cum: np.ndarray     # q + cumulative γ within q's row: one searchsorted samples every chain
    ml: np.ndarray      # the most likely transition of each state (ties: the smallest symbol)

    @classmethod
    def from_states(cls, tree, states, n_symbols):
        K = n_symbols
        ctx = states.context
        lengths = tree.distinct[ctx]
        src, owner = _segment_ranges(tree.ptr[ctx], lengths)
        sym = tree.pair_sym[src]
        ptr = np.concatenate([[0], np.cumsum(lengths)])
        keys = owner * K + sym
        # τ(q, a): the state q·a if it exists, else τ(q without its oldest symbol, a).
        append_keys = states.prefix[1:] * K + states.last[1:]
        order = np.argsort(append_keys)
        append_keys, append_state = append_keys[order], order + 1
        nxt = np.zeros(sym.size, dtype=np.int64)
        first = states.first
        for n in range(0, int(states.depth[-1]) + 1):
            lo, hi = ptr[first[n]], ptr[first[n + 1]]
            k, hit = _lookup(append_keys, keys[lo:hi])
            block = np.where(hit, append_state[k] if append_keys.size else 0, 0)
            if n > 0:
                miss = np.flatnonzero(~hit)
                back = states.parent[owner[lo:hi][miss]] * K + sym[lo:hi][miss]
                block[miss] = nxt[np.searchsorted(keys[:lo], back)]
            nxt[lo:hi] = block
        # Sampling table from integer cumulative counts, so each row ends at exactly q + 1.
        count = tree.pair_count[src]
        total = tree.count[ctx[owner]]
        cum = np.cumsum(count)
        row_start = np.concatenate([[0], cum[ptr[1:-1] - 1]])
        within = (cum - np.repeat(row_start, lengths)) / total
        prob = count / total
        order = np.lexsort((sym, -prob, owner))
        return cls(ptr, keys, sym, prob, nxt, owner + within, order[ptr[:-1]])


class VLMM(Estimator):
    """Variable length Markov model learned as a prediction suffix tree.

    Parameters
    ----------
    max_memory : int or sequence of int
        N, the longest memory (context length) considered. ``max_memory=1,
        epsilon=0`` is the first-order Markov model of Figure 4. A sequence
        of lengths is a grid: N is then chosen with ε by cross-validation
        (:meth:`select`), and the one used is ``max_memory_``.
    epsilon : float, "auto" or sequence of float
        ε, the threshold on the weighted Kullback-Leibler divergence of
        equation 5, in nats. 0 keeps every observed context up to N.
        ``"auto"`` chooses ε from :data:`vlmm.selection.EPSILONS` (decades
        and half-decades from 1e-6 to 1e-2) by ``cv``-fold cross-validated
        held-out log-loss of the ``smoothing`` distribution, then fits all the
        data at that ε; a sequence of thresholds is a grid to choose from in
        the same way (:mod:`vlmm.selection`). ``epsilon`` itself stays as
        given (so a refit chooses again, and on the same data chooses the
        same); the threshold used is ``epsilon_``.
    smoothing : {"witten-bell", "kneser-ney"}
        The predictive distribution of :meth:`predict_proba` and
        :meth:`log_loss` (module docstring). It does not change the PST,
        the automaton or generation, only prediction and, with
        ``epsilon="auto"``, the choice of ε. On data with long exact
        repeats (text) prefer ``"kneser-ney"`` with ``epsilon="auto"``: on
        the benchmark's text Witten-Bell's best ε depended on how much of the
        held-out text repeated the training text, which cross-validation did
        not track (``bench/results.md``, leave-one-licence-out table).
    cv : int
        Number of cross-validation folds when ε is chosen (at least 2).

    Settings are stored as given and checked by :meth:`fit`.

    Attributes (after :meth:`fit`)
    ------------------------------
    max_memory_ : int
        The N the PST was counted to: ``max_memory``, or the one chosen from a grid.
    epsilon_ : float
        The ε the PST was pruned at: ``epsilon``, or the one chosen.
    selection_ : pandas.DataFrame
        Only when N or ε was chosen: one row per candidate (N, ε) with ``max_memory``,
        ``epsilon``, ``bits_per_symbol`` (cross-validated held-out log-loss),
        ``se`` (its standard error over folds), ``n_contexts`` (PST size when
        fitted on all the data) and ``chosen``. With ``"auto"`` the smallest
        thresholds (the costly ones to count) are evaluated only when the loss
        is still falling at the cheaper ones; the others are NaN (NA).
    n_symbols_ : int
        |Σ|, the alphabet size; symbols are ``0 .. n_symbols_ - 1``.
    n_states_ : int
        |Q|, the number of automaton states (see the module docstring).
    n_contexts_ : int
        The number of PST contexts (nodes), the empty one included.
    n_leaves_ : int
        The number of PST leaves.
    states_ : list of tuple
        The memory of every state, oldest symbol first; ``states_[0] == ()``
        is the initial state.
    start_probs_ : ndarray, shape (n_states_,)
        π, the start-state distribution.

    The names without the trailing underscore (``n_states``, ``states``, ...)
    are deprecated aliases, kept for one release.

    Examples
    --------
    >>> m = VLMM(max_memory=2, epsilon=0.0).fit([0, 1, 0, 1, 0, 2])
    >>> m.n_states_, m.states_
    (5, [(), (0,), (1,), (1, 0), (0, 1)])
    >>> m.emission_probs(m.state_index((1, 0))).round(3).tolist()
    [0.0, 0.5, 0.5]
    >>> m.generate(6, mode="ml", start=(0,)).tolist()
    [1, 0, 1, 0, 1, 0]

    Choosing ε by cross-validation:

    >>> x = np.random.default_rng(0).integers(3, size=2000)
    >>> auto = VLMM(max_memory=4, epsilon="auto").fit(x)
    >>> auto.epsilon, auto.epsilon_, auto.n_states_
    ('auto', 0.01, 1)
    """

    _fitted_names = ("n_states_",)
    # The names before vlmm 0.3, kept for one release.
    n_symbols = deprecated_alias("n_symbols_")
    n_states = deprecated_alias("n_states_")
    n_contexts = deprecated_alias("n_contexts_")
    n_leaves = deprecated_alias("n_leaves_")
    start_probs = deprecated_alias("start_probs_")
    states = deprecated_alias("states_")

    def __init__(self, max_memory=5, epsilon=1e-4, smoothing="witten-bell", cv=5):
        self.max_memory = max_memory
        self.epsilon = epsilon
        self.smoothing = smoothing
        self.cv = cv

    def _check_params(self):
        """The settings, checked: (memory lengths to try, ε or the grid, smoothing, folds)."""
        memories = [self.max_memory] if np.ndim(self.max_memory) == 0 else list(np.ravel(self.max_memory))
        if not memories:
            raise ValueError("max_memory is an empty grid: give at least one memory length")
        memories = sorted({check_int(N, "max_memory", minimum=0) for N in memories})
        epsilon = check_epsilon(self.epsilon)
        if not isinstance(self.smoothing, str) or self.smoothing not in SMOOTHINGS:
            raise ValueError(f"smoothing must be one of {', '.join(map(repr, SMOOTHINGS))}, "
                             f"got {self.smoothing!r}")
        return memories, epsilon, check_cv(self.cv)

    # ------------------------------------------------------------------ fitting
    def fit(self, sequences, n_symbols=None):
        """Learn the model from one sequence of symbols or a list of them.

        With one memory length and one ε the PST is counted directly; with
        a grid of either (or ``epsilon="auto"``) the pair is chosen by
        cross-validation first (:meth:`select`).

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
        memories, epsilon, cv = self._check_params()
        seqs, n_symbols = _check_training(sequences, n_symbols)
        self.__dict__.pop("selection_", None)
        if isinstance(epsilon, float) and len(memories) == 1:
            raw = counting.count_prefix_tree(seqs, n_symbols, memories[0], epsilon)
            self.max_memory_, self.epsilon_ = memories[0], epsilon
        else:
            grid = (epsilon,) if isinstance(epsilon, float) else epsilon_grid(epsilon)
            table, levels = cross_validate(seqs, n_symbols, memories, grid, cv, self.smoothing,
                                           stages=epsilon == "auto")
            row = table[table["chosen"]].iloc[0]
            self.max_memory_, self.epsilon_ = int(row["max_memory"]), float(row["epsilon"])
            raw = counting.assemble(levels, counting.prune(levels, self.epsilon_, self.max_memory_), n_symbols)
            self.selection_ = table
        self._set_tree(raw, n_symbols)
        return self

    @classmethod
    def select(cls, sequences, max_memory=(2, 4, 8, 12, 20), epsilon="auto", smoothing="witten-bell",
               cv=5, n_symbols=None):
        """Choose N and ε together by cross-validation and fit all the data there.

        The same as ``VLMM(max_memory, epsilon, smoothing, cv).fit(sequences,
        n_symbols)`` with a grid of memory lengths and of thresholds.

        Parameters
        ----------
        sequences : array_like of int, or list of them
            As for :meth:`fit`.
        max_memory : int or sequence of int
            The memory lengths N to try.
        epsilon : "auto" or sequence of float
            The thresholds to try (``"auto"``: :data:`vlmm.selection.EPSILONS`).
        smoothing, cv :
            As for the constructor.
        n_symbols : int, optional
            As for :meth:`fit`.

        Returns
        -------
        VLMM
            Fitted, with its settings as given (``max_memory`` and
            ``epsilon`` the grids; refitting chooses again, which gives the
            same model on the same data), ``max_memory_`` and ``epsilon_``
            the chosen pair and ``selection_`` one row per (N, ε).
        """
        if isinstance(check_epsilon(epsilon), float):
            raise ValueError(f"epsilon must be 'auto' or a list of thresholds to choose from, "
                             f"got {epsilon!r}")
        return cls(max_memory, epsilon, smoothing, cv).fit(sequences, n_symbols)

    def _set_tree(self, raw, n_symbols):
        """Build the automaton from PST counts (:func:`vlmm.counting.count_prefix_tree`'s arrays)."""
        self.n_symbols_ = n_symbols
        self._tree = _Tree.from_counts(raw, n_symbols)
        self._states = _States.from_tree(self._tree, n_symbols)
        self._tr = _Transitions.from_states(self._tree, self._states, n_symbols)
        self.n_states_ = self._states.size
        self.n_contexts_ = self._tree.parent.size
        self.n_leaves_ = int(self._tree.leaves.size)
        start = np.zeros(self.n_states_, dtype=np.int64)
        start[self._states.of_context] = self._tree.occupancy()
        self._start_cum = np.cumsum(start)
        self.start_probs_ = start / start.sum()
        self._states_cache = None

    # --------------------------------------------------------------- checks

    def _check_state(self, i, name="i"):
        i = check_int(i, name)
        if not 0 <= i < self.n_states_:
            raise ValueError(f"{name}={i} is not a state index (0 .. {self.n_states_ - 1})")
        return i

    def _check_symbol(self, a, name="a"):
        a = check_int(a, name)
        if not 0 <= a < self.n_symbols_:
            raise ValueError(f"{name}={a} is outside the alphabet 0 .. {self.n_symbols_ - 1}")
        return a

    # --------------------------------------------------------------- inspection
    @property
    def states_(self):
        """Memory of every state, oldest symbol first; ``states[0]`` is ``()``."""
        self._check_fitted()
        if self._states_cache is None:
            st = self._states
            rows = [np.zeros((1, 0), dtype=np.int64)]
            first = st.first
            for n in range(1, st.depth[-1] + 1):
                block = slice(first[n], first[n + 1])
                up = rows[n - 1][st.parent[block] - first[n - 1]]
                rows.append(np.column_stack([st.sym[block], up]))
            self._states_cache = [tuple(r) for rows_n in rows for r in rows_n.tolist()]
        return self._states_cache

    def state_index(self, memory):
        """Index of the state whose memory is ``memory`` (oldest symbol first)."""
        self._check_fitted()
        mem = check_symbols(list(memory), "memory", self.n_symbols_)
        if mem.size > self.max_memory_:
            raise ValueError(f"memory of length {mem.size} is longer than max_memory_={self.max_memory_}")
        found = (self._states.walk(mem, np.array([mem.size - 1]), np.array([0]), self.max_memory_,
                                   self.n_symbols_)[0] if mem.size else 0)
        if self._states.depth[found] != mem.size:
            raise ValueError(f"memory {tuple(mem.tolist())} is not a state of this model")
        return int(found)

    def memory_lengths(self):
        """len(q) for every state q: the data of the histograms of Figures 3 and 8."""
        self._check_fitted()
        return self._states.depth.copy()

    def context_table(self):
        """The PST as a table: memory, count v(w), next-symbol counts, ΔH, significance.

        Returns
        -------
        pandas.DataFrame
            One row per PST context (``memory`` oldest symbol first), with
            ``count`` v(w), ``next_counts`` {a: v(wa)}, ``delta_h`` (equation 5,
            NaN for the empty context), ``significant`` (ΔH >= ε; a context
            that is not significant is in the tree because an extension is)
            and ``leaf`` (no longer context extends it).
        """
        import pandas as pd
        self._check_fitted()
        states, tree = self.states_, self._tree
        leaf = np.zeros(self.n_contexts_, dtype=bool)
        leaf[tree.leaves] = True
        rows = []
        for c in range(self.n_contexts_):
            lo, hi = tree.ptr[c], tree.ptr[c + 1]
            memory = states[self._states.of_context[c]]
            rows.append(dict(
                memory=memory, depth=len(memory), count=int(tree.count[c]),
                next_counts={int(a): int(v) for a, v in zip(tree.pair_sym[lo:hi], tree.pair_count[lo:hi])},
                delta_h=float(tree.delta_h[c]),
                significant=bool(c == 0 or tree.delta_h[c] >= self.epsilon_), leaf=bool(leaf[c])))
        return pd.DataFrame(rows)

    def emission_probs(self, i):
        """γ(q_i, ·), the maximum-likelihood next-symbol distribution (equation 6).

        Returns
        -------
        ndarray, shape (n_symbols,)
            Sums to one; symbols never seen after the state's context are zero.
        """
        self._check_fitted()
        i = self._check_state(i)
        lo, hi = self._tr.ptr[i], self._tr.ptr[i + 1]
        out = np.zeros(self.n_symbols_)
        out[self._tr.sym[lo:hi]] = self._tr.prob[lo:hi]
        return out

    # ------------------------------------------------------ the batch interface
    def transition(self, i, a):
        """τ(q_i, a): the index of the state reached from state ``i`` on symbol ``a``.

        Where γ(q_i, a) = 0 (an unseen event) this is the paper's back-off: the
        initial state, then ``a`` (Section 3.2.2).
        """
        self._check_fitted()
        i, a = self._check_state(i), self._check_symbol(a)
        return int(self._tau(np.array([i]), np.array([a]))[0])

    def step(self, states, symbols):
        """τ for arrays of states and symbols, with the paper's back-off on unseen events.

        Parameters
        ----------
        states, symbols : array_like of int, broadcastable to one shape

        Returns
        -------
        ndarray of int
            The state reached from each state on each symbol.
        """
        self._check_fitted()
        states = check_index_array(states, "states", self.n_states_)
        symbols = check_index_array(symbols, "symbols", self.n_symbols_)
        states, symbols = np.broadcast_arrays(states, symbols)
        return self._tau(states.ravel(), symbols.ravel()).reshape(states.shape)

    def _tau(self, states, symbols):
        tr = self._tr
        k, hit = _lookup(tr.keys, states * self.n_symbols_ + symbols)
        out = tr.next[k]
        if not hit.all():
            kr, hit_root = _lookup(tr.keys, symbols[~hit])
            out[~hit] = np.where(hit_root, tr.next[kr], 0)
        return out

    def sample_start(self, n, rng=None, mode="stochastic"):
        """``n`` start states drawn from π (``mode="ml"``: the most probable, n times)."""
        self._check_fitted()
        n = check_int(n, "n", minimum=0)
        mode = check_mode(mode)
        if mode == "ml":
            return np.full(n, int(np.argmax(self.start_probs_)))
        rng = check_rng(rng)
        return np.searchsorted(self._start_cum, rng.random(n) * self._start_cum[-1], side="right")

    def sample(self, n_steps, rng=None, start_states=None, n_chains=None, mode="stochastic"):
        """Advance many chains through the automaton in lockstep (Section 3.2.1).

        Parameters
        ----------
        n_steps : int
            Symbols per chain.
        rng : numpy.random.Generator, int or None
        start_states : array_like of int, optional
            One start state per chain; by default ``n_chains`` states from
            :meth:`sample_start`.
        n_chains : int, optional
            Number of chains when ``start_states`` is not given (default 1).
        mode : {"stochastic", "ml"}
            Sample each transition from γ, or take the most likely one
            (ties: the smallest symbol).

        Returns
        -------
        symbols, states : ndarray of int, shape (n_chains, n_steps)
            The symbols emitted and the state after each.
        """
        self._check_fitted()
        n_steps = check_int(n_steps, "n_steps", minimum=0)
        mode = check_mode(mode)
        rng = check_rng(rng)
        if start_states is None:
            n_chains = 1 if n_chains is None else check_int(n_chains, "n_chains", minimum=0)
            cur = self.sample_start(n_chains, rng, mode)
        else:
            cur = check_index_array(start_states, "start_states", self.n_states_).ravel()
            if n_chains is not None and check_int(n_chains, "n_chains") != cur.size:
                raise ValueError(f"n_chains={n_chains} but {cur.size} start states were given")
        tr = self._tr
        symbols = np.empty((cur.size, n_steps), dtype=np.int64)
        visited = np.empty((cur.size, n_steps), dtype=np.int64)
        for t in range(n_steps):
            if mode == "ml":
                k = tr.ml[cur]
            else:
                k = np.searchsorted(tr.cum, cur + rng.random(cur.size), side="right")
                k = np.minimum(k, tr.ptr[cur + 1] - 1)  # q + u may round up to q + 1
            symbols[:, t] = tr.sym[k]
            cur = tr.next[k]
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
        mode = check_mode(mode)
        rng = check_rng(rng)
        if start is None:
            s0 = self.sample_start(1, rng, mode)
        elif isinstance(start, (tuple, list)):
            s0 = [self.state_index(start)]
        else:
            s0 = [self._check_state(start, "start")]
        symbols, states = self.sample(n, rng, start_states=s0, mode=mode)
        return (symbols[0], states[0]) if return_states else symbols[0]

    # ------------------------------------------------------------- recognition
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
        x = check_symbols(sequence, "sequence", self.n_symbols_)
        # Without back-off, the state after x[t] is the longest suffix of x[:t+1]
        # in Q. A shorter memory has seen at least the symbols a longer one has,
        # so unseen events can only occur where they occur without back-off; only
        # those few candidates are checked in order, the rest is vectorised.
        T = x.size
        if T == 0:
            return np.zeros(0, dtype=np.int64)
        st, N = self._states, self.max_memory_
        t_all = np.arange(T)
        free = st.walk(x, t_all, np.zeros(T, dtype=np.int64), N, self.n_symbols_)
        before = np.concatenate([[0], free[:-1]])
        candidates = np.flatnonzero(~self._gamma_positive(before, x))
        reset = np.zeros(T, dtype=np.int64)  # the position each memory reaches back to
        last = 0
        for t in candidates:
            state = 0 if t == last else int(st.truncate(free[t - 1:t], t - last, N)[0])
            if not self._gamma_positive(np.array([state]), x[t:t + 1])[0]:
                last = t
                reset[t] = t
        start = np.maximum.accumulate(reset)
        return st.truncate(free, t_all - start + 1, N)

    def _gamma_positive(self, states, symbols):
        return _lookup(self._tr.keys, states * self.n_symbols_ + symbols)[1]

    # --------------------------------------------------------------- prediction
    def _smoothed(self, ctx, symbols):
        """Smoothed P(symbol | context) for arrays, walking each suffix chain (module docstring).

        Each step adds weight · (discounted count) / total and passes
        weight · (back-off mass) / total down to the context's parent; below
        the root is the uniform distribution.
        """
        tree = self._tree
        if self.smoothing == "kneser-ney":
            (top_count, top_total, top_mass), (low_count, low_total, low_mass) = tree.kneser_ney()
        else:
            top_count = low_count = tree.pair_count
            top_total = low_total = tree.count + tree.distinct
            top_mass = low_mass = tree.distinct
        p = np.zeros(ctx.size)
        weight = np.ones(ctx.size)
        cur = ctx.copy()
        active = np.arange(ctx.size)
        count, total, mass = top_count, top_total, top_mass   # the matching context: raw counts
        while active.size:
            c = cur[active]
            k, hit = _lookup(tree.pair_keys, c * self.n_symbols_ + symbols[active])
            cnt = np.where(hit, count[k], 0)
            p[active] += weight[active] * cnt / total[c]
            weight[active] *= mass[c] / total[c]
            cur[active] = tree.parent[c]
            active = active[c > 0]
            count, total, mass = low_count, low_total, low_mass
        return p + weight / self.n_symbols_

    def _contexts(self, x):
        """The PST context predicting each x[t] from x[:t] (no back-off)."""
        pos = np.arange(x.size) - 1
        state = self._states.walk(x, pos, np.zeros(x.size, dtype=np.int64), self.max_memory_,
                                  self.n_symbols_)
        return self._states.context[state]

    def predict_proba(self, history):
        """Smoothed predictive distribution of the next symbol after ``history``.

        Parameters
        ----------
        history : array_like of int, shape (t,)
            The symbols seen so far (may be empty).

        Returns
        -------
        ndarray, shape (n_symbols,)
            Strictly positive and summing to one (``smoothing``: interpolated
            Witten-Bell or Kneser-Ney).
        """
        self._check_fitted()
        h = check_symbols(history, "history", self.n_symbols_)
        ctx = self._contexts(np.concatenate([h, [0]]))[-1]
        K = self.n_symbols_
        return self._smoothed(np.full(K, ctx), np.arange(K))

    def log_probs(self, sequence):
        """log2 of :meth:`predict_proba` of every symbol given the symbols before it in its sequence.

        Parameters
        ----------
        sequence : array_like of int, shape (n,)

        Returns
        -------
        ndarray, shape (n,)
            log2 P(x_t | x_0 .. x_{t-1}) with the model's smoothing; their mean
            is minus :meth:`log_loss`.
        """
        self._check_fitted()
        x = check_symbols(sequence, "sequence", self.n_symbols_, allow_empty=False)
        return np.log2(self._smoothed(self._contexts(x), x))

    def log_loss(self, sequence):
        """Mean -log2 of :meth:`predict_proba` over a sequence, in bits per symbol.

        ``sequence`` may also be a list of sequences; each is predicted from its
        own start and the mean is over all their symbols.
        """
        self._check_fitted()
        seqs = check_sequences(sequence, "sequence", self.n_symbols_)
        total = sum(float(-np.log2(self._smoothed(self._contexts(s), s)).sum()) for s in seqs)
        return total / sum(s.size for s in seqs)

    # ----------------------------------------------------------- serialisation
    def to_dict(self):
        """The fitted model as plain JSON-ready data (counts only; all else is derived).

        Each context is ``[memory, next symbols, counts]``, with the
        continuation counts as a fourth list for Kneser-Ney. ``epsilon`` is
        the threshold the PST was pruned at (``epsilon_``); a model whose ε
        was chosen also stores its setting (``"auto"`` or the grid), ``cv``
        and the ``selection`` table.
        """
        self._check_fitted()
        states, tree = self.states_, self._tree
        kn = self.smoothing == "kneser-ney"
        contexts = []
        for c in range(self.n_contexts_):
            lo, hi = tree.ptr[c], tree.ptr[c + 1]
            item = [list(states[self._states.of_context[c]]),
                    tree.pair_sym[lo:hi].tolist(), tree.pair_count[lo:hi].tolist()]
            contexts.append(item + [tree.pair_cont[lo:hi].tolist()] if kn else item)
        epsilon = self.epsilon_ if np.isfinite(self.epsilon_) else repr(self.epsilon_)
        out = {"format": FORMAT, "version": VERSION, "max_memory": self.max_memory_,
               "epsilon": epsilon, "smoothing": self.smoothing, "n_symbols": self.n_symbols_,
               "contexts": contexts}
        if np.ndim(self.max_memory) != 0:
            out["memories_from"] = [int(N) for N in np.ravel(self.max_memory)]
        if not isinstance(self.epsilon, float):
            out["selected_from"] = self.epsilon if self.epsilon == "auto" else list(self.epsilon)
            out["cv"] = self.cv
            table = self.selection_.astype(object).where(self.selection_.notna(), None)
            out["selection"] = table.to_dict(orient="records")   # NaN and NA (not evaluated): null
        return out

    @classmethod
    def from_dict(cls, data, source="model data"):
        """Rebuild a model from :meth:`to_dict` output, checking every field."""
        def bad(why):
            return ValueError(f"{source} is not a valid VLMM model: {why}")
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise bad(f"'format' must be {FORMAT!r}")
        if data.get("version") not in (2, VERSION):
            raise bad(f"unsupported version {data.get('version')!r} (this library reads 2 and "
                      f"{VERSION}; refit the model)")
        try:
            eps = data["epsilon"]
            eps = check_float(float(eps) if isinstance(eps, str) else eps, "epsilon", minimum=0.0,
                              allow_inf=True)
            N = check_int(data["max_memory"], "max_memory", minimum=0)
            model = cls(data.get("memories_from", N), data.get("selected_from", eps),
                        data.get("smoothing", SMOOTHINGS[0]), data.get("cv", 5))
            model._check_params()
            K = check_int(data["n_symbols"], "n_symbols", minimum=1)
            raw = _pst_from_contexts(data["contexts"], K, N, model.smoothing == "kneser-ney")
            if "selected_from" in data:
                import pandas as pd
                table = pd.DataFrame(data["selection"])
                if list(table.columns) != SELECTION_COLUMNS or table["chosen"].sum() != 1:
                    raise ValueError(f"'selection' must be a table with columns {SELECTION_COLUMNS} "
                                     "and one chosen row")
                table = table.astype({"max_memory": int, "epsilon": float, "bits_per_symbol": float,
                                      "se": float, "n_contexts": "Int64", "chosen": bool})
                model.selection_ = table
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            raise bad(str(exc)) from None
        model.max_memory_, model.epsilon_ = N, eps
        model._set_tree(raw, K)
        return model


def _pst_from_contexts(contexts, K, max_memory, continuation=False):
    """PST arrays (as :func:`vlmm.counting.count_prefix_tree` returns them) from a saved context list, checked.

    With ``continuation`` each item carries the continuation counts as a fourth list.
    """
    if not isinstance(contexts, list) or not contexts:
        raise ValueError("'contexts' must be a non-empty list")
    by_depth = {}
    for item in contexts:
        if continuation:
            memory, syms, counts, cont = item
        else:
            (memory, syms, counts), cont = item, [0] * len(item[1])
        mem = tuple(check_symbols(memory, "context memory", K).tolist())
        if len(mem) > max_memory:
            raise ValueError(f"context {mem} is longer than max_memory")
        cc = np.asarray(cont)
        if cc.dtype.kind not in "iu" or cc.shape != (len(syms),) or (cc < 0).any():
            raise ValueError(f"context {mem} needs non-negative integer continuation counts, "
                             "one per next symbol")
        by_depth.setdefault(len(mem), []).append((mem, syms, (counts, cc)))
    if [m for m, _, _ in by_depth.get(0, [])] != [()]:
        raise ValueError("the empty context must appear exactly once")
    if sorted(by_depth) != list(range(len(by_depth))):
        raise ValueError("context depths must run 0, 1, 2, ... without gaps")
    index = {}
    parent, sym, depth, pair_sym, pair_count, pair_cont, lengths = [], [], [], [], [], [], []
    for n in sorted(by_depth):
        level = []
        for mem, syms, counts in by_depth[n]:
            if mem in index or any(mem == m for m, *_ in level):
                raise ValueError(f"context {mem} appears twice")
            if n and mem[1:] not in index:
                raise ValueError(f"context {mem} has no parent {mem[1:]}")
            level.append((mem, index[mem[1:]] if n else -1, syms, counts))
        for mem, par, syms, (counts, cc) in sorted(level, key=lambda r: (r[1], r[0][:1])):
            s = check_symbols(syms, "next symbols", K)
            c = np.asarray(counts)
            if c.dtype.kind not in "iu" or c.shape != s.shape or s.size == 0 or (c <= 0).any():
                raise ValueError(f"context {mem} needs positive integer counts, one per next symbol")
            if np.any(np.diff(s) <= 0):
                raise ValueError(f"context {mem} must list its next symbols in increasing order")
            if n:
                seen = dict(zip(pair_sym[par].tolist(), pair_count[par].tolist()))
                if any(seen.get(a, 0) < v for a, v in zip(s.tolist(), c.tolist())):
                    raise ValueError(f"context {mem} is followed by a symbol more often than its "
                                     "parent is")
            index[mem] = len(index)
            parent.append(par)
            sym.append(mem[0] if mem else -1)
            depth.append(n)
            pair_sym.append(s)
            pair_count.append(c.astype(np.int64))
            pair_cont.append(cc.astype(np.int64))
            lengths.append(s.size)
    raw = dict(parent=np.array(parent), sym=np.array(sym), depth=np.array(depth),
               ptr=np.concatenate([[0], np.cumsum(lengths)]),
               pair_sym=np.concatenate(pair_sym), pair_count=np.concatenate(pair_count),
               pair_cont=np.concatenate(pair_cont))
    # The counts of a context's extensions can never exceed its own.
    tree = _Tree.from_counts(raw, K)
    if (tree.occupancy() < 0).any():
        raise ValueError("a context is counted less often than its extensions together")
    if continuation:
        inner = np.zeros(tree.parent.size, dtype=bool)
        inner[tree.parent[1:]] = True
        total = np.add.reduceat(tree.pair_cont, tree.ptr[:-1])
        if (total[inner] == 0).any():
            raise ValueError("a context with extensions needs positive continuation counts")
    return raw

"""Variable-order Markov sources with a known context tree.

Used to test that a VLMM recovers the tree it was trained on, to benchmark it
against other VLMC libraries, and in the primer notebook. A source is a
*proper* context tree: every internal node has all |Σ| children, so each
history has exactly one leaf context, and each leaf has a next-symbol
distribution.
"""
import numpy as np

from ..._checks import check_float, check_int, check_rng, check_symbols


class ContextTreeSource:
    """A variable-order Markov chain given by a proper context tree.

    Parameters
    ----------
    contexts : dict
        Maps each leaf memory (tuple, oldest symbol first) to its next-symbol
        distribution, an array of shape (n_symbols,). The leaves must form a
        proper context tree: every history longer than the deepest leaf has
        exactly one leaf as a suffix.

    Examples
    --------
    >>> src = ContextTreeSource({(0,): [0.9, 0.1], (0, 1): [0.5, 0.5], (1, 1): [0.1, 0.9]})
    >>> src.depth, src.n_symbols
    (2, 2)
    >>> src.generate(8, rng=0).tolist()
    [1, 0, 0, 0, 1, 1, 1, 1]
    """

    def __init__(self, contexts):
        if not contexts:
            raise ValueError("contexts must hold at least one leaf")
        probs = [np.asarray(p, dtype=float) for p in contexts.values()]
        self.n_symbols = probs[0].size
        self.contexts = {}
        for mem, p in zip(contexts, probs):
            mem = tuple(check_symbols(list(mem), "context memory", self.n_symbols).tolist())
            if p.shape != (self.n_symbols,) or (p < 0).any() or not np.isclose(p.sum(), 1):
                raise ValueError(f"the distribution of context {mem} must be {self.n_symbols} "
                                 "non-negative numbers summing to one")
            self.contexts[mem] = p / p.sum()
        self.depth = max(len(m) for m in self.contexts)
        # Dense child table over the tree's nodes (suffix tree: parent = drop oldest).
        nodes = {(): 0}
        for mem in sorted(self.contexts, key=len):
            for n in range(1, len(mem) + 1):
                nodes.setdefault(mem[-n:], len(nodes))
        self._child = np.full((len(nodes), self.n_symbols), -1, dtype=np.int64)
        self._leaf = np.full(len(nodes), -1, dtype=np.int64)
        for mem, i in nodes.items():
            if mem:
                self._child[nodes[mem[1:]], mem[0]] = i
        self._leaves = list(self.contexts)
        self._probs = np.array([self.contexts[m] for m in self._leaves])
        for k, mem in enumerate(self._leaves):
            if (self._child[nodes[mem]] >= 0).any():
                raise ValueError(f"context {mem} is a leaf but also has children")
            self._leaf[nodes[mem]] = k
        internal = self._leaf < 0
        if (self._child[internal] < 0).any():
            raise ValueError("the context tree is not proper: an internal node lacks a child")
        self._cum = np.cumsum(self._probs, axis=1)
        self._cum[:, -1] = 1.0

    @classmethod
    def random(cls, n_symbols, depth, rng, n_split=2, concentration=0.5):
        """A random proper context tree of the given depth, with random leaves.

        The root splits into all |Σ| children; at each further level
        ``n_split`` of the newest nodes, chosen at random, split again, until
        ``depth``. The tree has 1 + (|Σ| - 1)(1 + n_split (depth - 1)) leaves,
        so its memory is long in a few places and short elsewhere, which is what
        a VLMM is for. Leaf distributions are Dirichlet(``concentration``).
        """
        n_symbols = check_int(n_symbols, "n_symbols", minimum=2)
        depth = check_int(depth, "depth", minimum=1)
        n_split = check_int(n_split, "n_split", minimum=1)
        concentration = check_float(concentration, "concentration", minimum=1e-6)
        rng = check_rng(rng)
        leaves, newest = [], [(a,) for a in range(n_symbols)]
        for _ in range(1, depth):
            chosen = set(rng.choice(len(newest), size=min(n_split, len(newest)), replace=False).tolist())
            leaves += [m for i, m in enumerate(newest) if i not in chosen]
            newest = [(a,) + newest[i] for i in sorted(chosen) for a in range(n_symbols)]
        leaves += newest
        probs = rng.dirichlet(np.full(n_symbols, concentration), size=len(leaves))
        return cls(dict(zip(leaves, probs)))

    def leaf_of(self, x, pos):
        """Index of the leaf context predicting ``x[pos + 1]`` from ``x[:pos + 1]``."""
        node = np.zeros(pos.size, dtype=np.int64)
        active = np.flatnonzero(self._leaf[node] < 0)
        for j in range(self.depth):
            if active.size == 0:
                break
            node[active] = self._child[node[active], x[pos[active] - j]]
            active = active[self._leaf[node[active]] < 0]
        return self._leaf[node]

    def generate(self, n, rng=None, n_sequences=None):
        """Sample ``n`` symbols (or ``n_sequences`` independent sequences of ``n``).

        Each sequence starts from a history of ``depth`` symbols drawn uniformly
        and discarded, so every token has a full-length context. Sequences are
        generated in lockstep, so many short ones are faster than one long one.
        """
        n = check_int(n, "n", minimum=0)
        rng = check_rng(rng)
        m = 1 if n_sequences is None else check_int(n_sequences, "n_sequences", minimum=1)
        D = self.depth
        x = np.empty((m, D + n), dtype=np.int64)
        x[:, :D] = rng.integers(self.n_symbols, size=(m, D))
        for t in range(D, D + n):
            node = np.zeros(m, dtype=np.int64)
            for j in range(1, D + 1):
                internal = self._leaf[node] < 0
                if not internal.any():
                    break
                node[internal] = self._child[node[internal], x[internal, t - j]]
            leaf = self._leaf[node]
            u = rng.random(m)
            x[:, t] = (self._cum[leaf] <= u[:, None]).sum(axis=1)
        out = x[:, D:]
        return out[0] if n_sequences is None else list(out)

    def log_loss(self, sequence):
        """Mean -log2 P(x_t | context) under the source, for tokens with a full context.

        On a long sample this estimates the entropy rate; on a model's held-out
        data it is the floor the model's log-loss is compared with.
        """
        seqs = [sequence] if np.ndim(sequence[0]) == 0 else sequence
        total, count = 0.0, 0
        for s in seqs:
            s = check_symbols(s, "sequence", self.n_symbols)
            pos = np.arange(self.depth - 1, s.size - 1)
            leaf = self.leaf_of(s, pos)
            total += -np.log2(self._probs[leaf, s[pos + 1]]).sum()
            count += pos.size
        return total / count


def toy_routine(repeats, slip=0.05, rng=None):
    """The primer's toy behaviour: ``A B C A B D`` (symbols 0-3) repeated, with slips.

    After ``A B`` the next symbol is ``C`` or ``D`` and only the symbol three
    steps back tells which; elsewhere one step of memory suffices. Each symbol
    is replaced by a uniformly random one with probability ``slip``.

    Returns
    -------
    ndarray of int, shape (6 * repeats,)
    """
    repeats = check_int(repeats, "repeats", minimum=1)
    slip = check_float(slip, "slip", minimum=0.0)
    if slip > 1:
        raise ValueError(f"slip is a probability, got {slip}")
    rng = check_rng(rng)
    x = np.tile([0, 1, 2, 0, 1, 3], repeats)
    noisy = rng.random(x.size) < slip
    x[noisy] = rng.integers(4, size=int(noisy.sum()))
    return x

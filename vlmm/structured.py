"""Structured behaviour models: key prototypes, atomic behaviours and a VLMM over them (Section 4).

1. **Key prototypes** (Section 4.1, equation 10): prototypes at which the speed
   |Ċ| is a local minimum and below a threshold. The paper chose its threshold
   by inspection; ours is a rule, ``key_speed`` times the median prototype
   speed, and a prototype counts as a local minimum when it is one in at least
   half of its occurrences in the training sequences. With many prototypes
   the same pause can fall on two or three neighbouring prototypes, so key
   prototypes closer than ``key_merge`` times the median nearest-neighbour
   distance between prototypes (configurations only) are one *key*: the
   high-level alphabet is the set of keys.
2. **Atomic behaviours** α_ij (equation 11): every training subsequence from
   key i to the next, different, key j; the instances of each (i, j) are
   clustered by dynamic time warping on the prototype vectors (average
   linkage, cut at ``cluster_threshold`` times the median nearest-neighbour
   distance between prototypes, as a mean cost per DTW step: at the default
   0.1, instances share a template while they pass through essentially the
   same prototypes), and each
   cluster becomes one *template*: its members resampled to their median
   length, averaged and re-quantised to prototypes. P(α_ij^l) is the relative
   frequency with which the training instances match template l.
3. **High-level model** M_k (Section 4.2): a VLMM over the key sequences;
   equation 12, P(α_ij^l | s k_i) = P(α_ij^l) P_Mk(k_j | s k_i).
4. **Generation** (Section 4.3) traverses M_k and replaces each pair of keys by
   a template; **prediction** (Section 4.4) aligns the templates leaving the
   last observed key with what was observed since (open-end DTW, equation 14),
   weighs them by equation 13, and continues from the chosen one.
"""
from dataclasses import dataclass

import numpy as np
from scipy.cluster.hierarchy import fcluster, linkage
from scipy.spatial.distance import cdist, squareform

from ._checks import check_float, check_int, check_rng
from .dtw import OpenEndDTW, pairwise
from .interpolation import hermite
from .prediction import MAX_TOKENS, _as_arrays, interval_tables, knot_times, online_tokens
from .prototypes import collapse_repeats
from .vlmm import VLMM


@dataclass
class AtomicBehaviour:
    """α_ij: the templates from key i to key j and their probabilities P(α_ij^l)."""
    i: int
    j: int
    templates: list
    probs: np.ndarray
    n_instances: int
    labels: list


def key_prototypes(speed, token_sequences, key_speed=0.45):
    """Equation 10: prototypes that are slow local minima of speed.

    Parameters
    ----------
    speed : ndarray, shape (n_prototypes,)
        |Ċ| of every prototype.
    token_sequences : list of ndarray of int
        Training prototype sequences (repeats removed).
    key_speed : float
        Threshold as a multiple of the median prototype speed.

    Returns
    -------
    ndarray of int
        The key prototypes, slowest first: each is a local minimum of speed in
        at least half of its occurrences, and slower than the threshold.
    """
    K = speed.size
    occurrences = np.zeros(K)
    minima = np.zeros(K)
    for t in token_sequences:
        s = speed[t]
        is_min = np.zeros(t.size, dtype=bool)
        if t.size >= 3:
            is_min[1:-1] = (s[1:-1] <= s[:-2]) & (s[1:-1] <= s[2:])
        np.add.at(occurrences, t, 1)
        np.add.at(minima, t[is_min], 1)
    ok = (speed < key_speed * np.median(speed)) & (minima >= 0.5 * occurrences) & (occurrences > 0)
    keys = np.flatnonzero(ok)
    return keys[np.argsort(speed[keys], kind="stable")]


def group_keys(configuration, keys, key_merge=4.0):
    """Group key prototypes whose configurations nearly coincide (single linkage).

    Returns an array, one key index per key prototype, numbered by the order
    of each group's slowest member.
    """
    if keys.size == 1:
        return np.zeros(1, dtype=np.int64)
    all_d = cdist(configuration, configuration)
    np.fill_diagonal(all_d, np.inf)
    scale = np.median(all_d.min(axis=1))
    labels = fcluster(linkage(configuration[keys], "single"), key_merge * scale, "distance")
    first = {}
    for lab in labels:
        first.setdefault(lab, len(first))
    return np.array([first[lab] for lab in labels], dtype=np.int64)


def _resample(vectors, length):
    """A sequence of vectors resampled linearly to ``length`` points."""
    src = np.linspace(0.0, 1.0, len(vectors))
    dst = np.linspace(0.0, 1.0, length)
    return np.column_stack([np.interp(dst, src, vectors[:, k]) for k in range(vectors.shape[1])])


class StructuredModel:
    """A structured behaviour model over prototypes (Section 4 of the paper).

    Parameters
    ----------
    max_memory : int
        N of the high-level VLMM M_k.
    epsilon : float
        ε of M_k.
    key_speed : float
        Key prototypes are slower than ``key_speed`` x the median prototype speed.
    key_merge : float
        Key prototypes closer than this many median nearest-neighbour distances
        (configurations) form one key.
    cluster_threshold : float
        Template clusters are cut at this mean DTW cost per step, in median
        nearest-neighbour distances between prototypes.
    theta : float
        θ of Section 4.4: when the largest unnormalised posterior (equation 13)
        is below θ, the history of M_k is dropped and the likelihood alone decides.
    likelihood : {"paper", "softmin"}
        P(O_t | α) for equation 13: ``"paper"`` is equation 14,
        1 - c / Σ c, which barely separates the candidates when there are
        many; ``"softmin"`` (beyond the paper) is exp(-(c - min c) / τ), τ =
        ``temperature`` prototype spacings: an alignment one spacing worse is
        e times less likely.
    temperature : float
        τ of the softmin likelihood, in median nearest-neighbour distances
        between prototypes.

    Attributes (after :meth:`fit`)
    ------------------------------
    prototypes : Prototypes
    key_prototypes : ndarray of int
        Prototype indices of the key prototypes.
    key_of : ndarray of int, shape (n_prototypes,)
        The key each prototype belongs to, -1 for non-keys.
    n_keys : int
    atomic_behaviours : dict of (i, j) to AtomicBehaviour
    high_level : VLMM
        M_k over key sequences.
    """

    def __init__(self, max_memory=4, epsilon=1e-4, key_speed=0.45, key_merge=4.0,
                 cluster_threshold=0.1, theta=0.05, likelihood="paper", temperature=1.0):
        self.max_memory = check_int(max_memory, "max_memory", minimum=0)
        self.epsilon = check_float(epsilon, "epsilon", minimum=0.0)
        self.key_speed = check_float(key_speed, "key_speed", minimum=0.0)
        self.key_merge = check_float(key_merge, "key_merge", minimum=0.0)
        self.cluster_threshold = check_float(cluster_threshold, "cluster_threshold", minimum=0.0)
        self.theta = check_float(theta, "theta", minimum=0.0)
        if likelihood not in ("paper", "softmin"):
            raise ValueError(f"likelihood must be 'paper' or 'softmin', got {likelihood!r}")
        self.likelihood = likelihood
        self.temperature = check_float(temperature, "temperature", minimum=1e-12)
        self.high_level = None

    def __repr__(self):
        fitted = (f", n_keys={self.n_keys}, n_atomic={len(self.atomic_behaviours)}, "
                  f"n_templates={self.n_templates}") if self.high_level is not None else ""
        return f"StructuredModel(max_memory={self.max_memory}{fitted})"

    # ---------------------------------------------------------------- fitting
    def fit(self, prototypes, sequences):
        """Learn keys, templates and M_k from training sequences.

        Parameters
        ----------
        prototypes : Prototypes
            Fitted prototypes with λ (and the derivative window) set.
        sequences : list of Sequence or ndarray, shape (n_frames, d)
            Training data; ``Sequence.labels`` (if present) name each
            template's movement, for analysis only.

        Returns
        -------
        self
        """
        self.prototypes = prototypes
        seqs = sequences if isinstance(sequences, (list, tuple)) else [sequences]
        Cs = _as_arrays(seqs)
        tokens, frame_labels = [], []
        for s, C in zip(seqs, Cs):
            t, starts = collapse_repeats(prototypes.assign(prototypes.augment(C)))
            tokens.append(t)
            labels = getattr(s, "labels", None)
            frame_labels.append(None if labels is None else (np.asarray(labels), starts))
        speed = np.linalg.norm(prototypes.velocity, axis=1)
        self.key_prototypes = key_prototypes(speed, tokens, self.key_speed)
        if self.key_prototypes.size < 2:
            raise ValueError(f"only {self.key_prototypes.size} key prototype found: raise key_speed")
        groups = group_keys(prototypes.configuration, self.key_prototypes, self.key_merge)
        self.key_of = np.full(prototypes.n_prototypes, -1, dtype=np.int64)
        self.key_of[self.key_prototypes] = groups
        self.n_keys = int(groups.max()) + 1

        # Key sequences and atomic-behaviour instances.
        key_sequences, instances = [], {}
        for s_idx, t in enumerate(tokens):
            pos = np.flatnonzero(self.key_of[t] >= 0)
            if pos.size == 0:
                continue
            k = self.key_of[t[pos]]
            run_start = np.concatenate([[True], k[1:] != k[:-1]])
            run_end = np.concatenate([k[1:] != k[:-1], [True]])
            key_sequences.append(k[run_start])
            for a, b in zip(np.flatnonzero(run_end)[:-1], np.flatnonzero(run_start)[1:]):
                instances.setdefault((int(k[a]), int(k[b])), []).append(
                    (t[pos[a]:pos[b] + 1], s_idx, pos[a], pos[b]))
        self.key_sequences = key_sequences
        self.high_level = VLMM(self.max_memory, self.epsilon).fit(key_sequences, n_symbols=self.n_keys)

        # Templates per atomic behaviour.
        P = prototypes.vectors
        table = cdist(P, P)
        np.fill_diagonal(table, np.inf)
        scale = np.median(table.min(axis=1))
        np.fill_diagonal(table, 0.0)
        self._table, self._scale = table, scale
        self.atomic_behaviours = {}
        for (i, j), inst in sorted(instances.items()):
            seqs_ij = [x[0] for x in inst]
            if len(seqs_ij) > 1:
                dist = pairwise(seqs_ij, table)
                cluster = fcluster(linkage(squareform(dist, checks=False), "average"),
                                   self.cluster_threshold * scale, "distance") - 1
            else:
                cluster = np.zeros(1, dtype=np.int64)
            templates, counts, labels = [], [], []
            for c in range(cluster.max() + 1):
                members = [seqs_ij[m] for m in np.flatnonzero(cluster == c)]
                templates.append(self._template(members))
                counts.append(len(members))
                labels.append(self._label(
                    [inst[m] for m in np.flatnonzero(cluster == c)], frame_labels))
            probs = np.array(counts, float) / len(seqs_ij)
            self.atomic_behaviours[(i, j)] = AtomicBehaviour(i, j, templates, probs, len(seqs_ij),
                                                             labels)
        self._flatten_templates()
        return self

    def _template(self, members):
        """One template from a cluster: resample to the median length, average, re-quantise."""
        P = self.prototypes.vectors
        length = int(np.median([len(m) for m in members]))
        mean = np.mean([_resample(P[m], length) for m in members], axis=0)
        tokens, _ = collapse_repeats(self.prototypes.assign(mean)) if length > 0 else (None, None)
        # The template starts and ends at the keys its members start and end at.
        first = np.bincount([m[0] for m in members]).argmax()
        last = np.bincount([m[-1] for m in members]).argmax()
        inner = tokens[(tokens != first) & (tokens != last)] if tokens.size > 2 else tokens[:0]
        inner = inner[self.key_of[inner] < 0]  # no other key inside an atomic behaviour
        return collapse_repeats(np.concatenate([[first], inner, [last]]))[0]

    def _belief(self, settled_walk, last_settled, edge_tokens):
        """(key, state, costs, ξ) after the settled tokens and a frame's edge tokens."""
        key, state, aligner = settled_walk
        prev = last_settled
        aligner = None if aligner is None else aligner.copy()
        for tok in edge_tokens:
            if tok == prev:
                continue
            prev = tok
            key, state, aligner = self._see(tok, key, state, aligner)
            if aligner is not None:
                aligner.push(tok)
        if key < 0 or self._from_key[key].size == 0:
            return key, state, None, None
        costs, xi = aligner.costs()
        return key, state, costs, xi

    @staticmethod
    def _label(members, frame_labels):
        """The movement most frames of a template's training instances perform."""
        votes = []
        for _, s_idx, a, b in members:
            if frame_labels[s_idx] is None:
                return None
            labels, starts = frame_labels[s_idx]
            lo, hi = starts[a], starts[b] if b < len(starts) else len(labels)
            votes.extend(labels[lo:max(hi, lo + 1)].tolist())
        values, counts = np.unique(votes, return_counts=True)
        return str(values[np.argmax(counts)])

    def _flatten_templates(self):
        """Templates as padded arrays, plus a direct jump for every pair of keys.

        M_k may predict a key from a context too short to know the last key,
        and so name a pair of keys no training instance joined; generation
        then jumps straight from one key prototype to the other (a "direct"
        template, never used in prediction).
        """
        rows = [(ab.i, ab.j, l, t, p) for ab in self.atomic_behaviours.values()
                for l, (t, p) in enumerate(zip(ab.templates, ab.probs))]
        self.n_templates = len(rows)
        rep = {g: self.key_prototypes[np.flatnonzero(self.key_of[self.key_prototypes] == g)[0]]
               for g in range(self.n_keys)}
        for i in range(self.n_keys):
            for j in range(self.n_keys):
                rows.append((i, j, -1, np.array([rep[i], rep[j]]), 0.0))
        self._tpl_from = np.array([r[0] for r in rows])
        self._tpl_to = np.array([r[1] for r in rows])
        self._tpl_prob = np.array([r[4] for r in rows])
        self._tpl_len = np.array([len(r[3]) for r in rows])
        self._tpl_tokens = np.zeros((len(rows), self._tpl_len.max()), dtype=np.int64)
        for k, r in enumerate(rows):
            self._tpl_tokens[k, :len(r[3])] = r[3]
        self._tpl_list = [r[3] for r in rows]
        real = np.arange(len(rows)) < self.n_templates
        self._from_key = [np.flatnonzero(real & (self._tpl_from == g)) for g in range(self.n_keys)]
        self._direct = self.n_templates + np.arange(self.n_keys ** 2).reshape(self.n_keys, self.n_keys)
        self._tpl_pair = {}
        for k in range(self.n_templates):
            self._tpl_pair.setdefault((rows[k][0], rows[k][1]), []).append(k)

    def key_sequence(self, sequence):
        """The key sequence of new data under this model's keys (repeats removed).

        Parameters
        ----------
        sequence : Sequence or ndarray, shape (n_frames, d)

        Returns
        -------
        ndarray of int
            Keys (0 .. n_keys - 1) in the order they are visited; what M_k
            would read (for held-out log-loss, say).
        """
        self._check_fitted()
        (C,) = _as_arrays(sequence)
        tokens, _ = collapse_repeats(self.prototypes.assign(self.prototypes.augment(C)))
        keys = self.key_of[tokens]
        keys = keys[keys >= 0]
        return collapse_repeats(keys)[0] if keys.size else keys

    def _check_fitted(self):
        if self.high_level is None:
            raise RuntimeError("this StructuredModel is not fitted yet: call fit(prototypes, sequences)")

    # ------------------------------------------------------------- generation
    def _choose_templates(self, pairs_from, pairs_to, rng, mode):
        """Template index for each (key i, key j) pair: most probable or sampled."""
        out = self._direct[pairs_from, pairs_to]
        u = rng.random(pairs_from.size) if mode == "stochastic" else None
        for (i, j), ks in self._tpl_pair.items():
            sel = np.flatnonzero((pairs_from == i) & (pairs_to == j))
            if sel.size == 0:
                continue
            ks = np.array(ks)
            if mode == "ml":
                out[sel] = ks[np.argmax(self._tpl_prob[ks])]
            else:
                cum = np.cumsum(self._tpl_prob[ks])
                out[sel] = ks[np.minimum(np.searchsorted(cum / cum[-1], u[sel], side="right"),
                                         ks.size - 1)]
        return out

    def _concatenate(self, chosen):
        """Prototype tokens of consecutive templates per row of ``chosen`` (n, m).

        Each template after the first drops its first token (the key the
        previous one ended at). Returns tokens (n, L) right-padded with the
        last token, and their lengths.
        """
        lens = self._tpl_len[chosen] - 1
        lens[:, 0] += 1
        total = lens.sum(axis=1)
        L = int(total.max())
        out = np.empty((chosen.shape[0], L), dtype=np.int64)
        offset = np.concatenate([np.zeros((chosen.shape[0], 1), int), np.cumsum(lens, axis=1)], axis=1)
        col = np.arange(L)
        for m in range(chosen.shape[1]):
            within = col[None, :] - offset[:, m:m + 1] + (0 if m == 0 else 1)
            mask = (col[None, :] >= offset[:, m:m + 1]) & (col[None, :] < offset[:, m + 1:m + 2])
            rows, cols = np.nonzero(mask)
            out[rows, cols] = self._tpl_tokens[chosen[rows, m], within[rows, cols]]
        pad = col[None, :] >= total[:, None]
        out[pad] = np.broadcast_to(out[np.arange(out.shape[0]), total - 1][:, None], out.shape)[pad]
        return out, total

    def generate_tokens(self, n_keys, rng=None, mode="stochastic", start=None, return_templates=False):
        """Prototype sequence of an entirely synthetic behaviour (Section 4.3).

        M_k is traversed from a start state (sampled from π_k, or the most
        probable, or ``start``) for ``n_keys`` keys; each pair of keys becomes
        a template (the one maximising equation 12, or sampled).

        Returns
        -------
        tokens : ndarray of int
        templates : ndarray of int
            The template index of each step (with ``return_templates=True``).
        """
        self._check_fitted()
        rng = check_rng(rng)
        hl = self.high_level
        s0 = hl._start_states(start, 1, rng, mode)
        keys, _ = hl._run(s0, n_keys, rng, mode)
        memory = hl.states[int(s0[0])]
        keys = np.concatenate([[memory[-1]], keys[0]]) if memory else keys[0]
        chosen = self._choose_templates(keys[:-1], keys[1:], rng, mode)
        tokens, total = self._concatenate(chosen[None, :])
        tokens = tokens[0, :total[0]]
        return (tokens, chosen) if return_templates else tokens

    def generate(self, n_frames, rng=None, mode="stochastic", start=None, return_templates=False):
        """Entirely synthetic behaviour, sampled at the data frame rate.

        Templates are timed by equation 8 and joined by cubic Hermite
        interpolation, as for the prototype model.

        Returns
        -------
        C : ndarray, shape (n_frames, d)
        templates, template_frames : ndarray of int
            The templates used and the frame each starts at (with
            ``return_templates=True``).
        """
        self._check_fitted()
        n_frames = check_int(n_frames, "n_frames", minimum=1)
        rng = check_rng(rng)
        Cp, Vp = self.prototypes.configuration, self.prototypes.velocity
        n_keys = 8
        while True:
            tokens, chosen = self.generate_tokens(n_keys, rng, mode, start, return_templates=True)
            C, knots = hermite(Cp[tokens], Vp[tokens], times=np.arange(n_frames))
            if knots[-1] >= n_frames - 1:
                break
            n_keys *= 2
        if not return_templates:
            return C
        starts = np.concatenate([[0], np.cumsum(self._tpl_len[chosen] - 1)[:-1]])
        return C, chosen, np.floor(knots[starts]).astype(int)

    # ------------------------------------------------------------- prediction
    def posterior(self, state, key, costs):
        """Equations 12-14 for the templates leaving ``key``.

        Parameters
        ----------
        state : int
            The state of M_k (memory s k_i).
        key : int
            k_i, the last observed key.
        costs : ndarray
            c_t(i, q, r) of every template leaving k_i (open-end DTW).

        Returns
        -------
        post : ndarray
            Normalised posterior over those templates (equation 13).
        fallback : bool
            True when the largest unnormalised posterior is below θ: the
            history of M_k was dropped and the likelihood alone decided.
        """
        cand = self._from_key[key]
        if cand.size == 1:
            like = np.ones(1)
        elif self.likelihood == "softmin":
            like = np.exp(-(costs - costs.min()) / (self.temperature * self._scale))
        else:
            total = costs.sum()
            like = 1.0 - costs / total if total > 0 else np.ones(cand.size)
        prior = self._tpl_prob[cand] * self.high_level.emission_probs(state)[self._tpl_to[cand]]
        post = like * prior
        if post.max() < self.theta:
            post = like.copy()
            if post.sum() == 0:
                post = np.ones(cand.size)
            return post / post.sum(), True
        return post / post.sum(), False

    def _see(self, tok, key, state, aligner):
        """Update (last key, state of M_k, aligner) for one observed prototype.

        A key prototype moves M_k on when it is a new key, and in any case
        restarts the alignment: as in training, time spent at or back at a key
        belongs to no atomic behaviour, which starts from the last visit.
        """
        g = int(self.key_of[tok])
        if g < 0:
            return key, state, aligner
        if g != key:
            state = int(self.high_level._step(np.array([state]), np.array([g]))[0])
        return g, state, OpenEndDTW([self._tpl_list[j] for j in self._from_key[g]], self._table)

    def _observe(self, tokens):
        """Walk an observed prototype sequence: per token, what the model knows.

        Returns, per token index, the last key (-1 before any), the state of
        M_k after it, and the open-end DTW aligner over the tokens since it.
        """
        state, key, aligner = 0, -1, None
        out = []
        for tok in tokens:
            key, state, aligner = self._see(tok, key, state, aligner)
            if aligner is not None:
                aligner.push(tok)
            out.append((key, state, aligner.copy() if aligner is not None else None))
        return out

    def continuations(self, C, horizon, n_samples, rng, mode="stochastic"):
        """Continuations from every frame of C (Section 4.4), for predictor_error.

        At each frame the observed prototypes since the last key (as known at
        that frame, without look-ahead) are aligned with every template leaving
        that key; a template is drawn from the posterior of equation 13 (or the
        best taken, ``mode="ml"``); the prediction runs through the rest of it
        from the position ξ reached, then through keys generated by M_k from the
        next state, each pair replaced by a template.

        Returns ``frame``, ``Cdot``, ``tokens``, ``knot_times``.
        """
        self._check_fitted()
        rng = check_rng(rng)
        protos = self.prototypes
        settled, starts, edge, Cdot, valid = online_tokens(protos, C)
        walk = self._observe(settled)
        n, h = edge.shape
        frames = np.flatnonzero(valid)
        chosen_tpl, position, next_state = [], [], []
        hl = self.high_level
        # Frames that know the same prototypes know the same thing: the
        # alignment and posterior are computed once per distinct observation.
        known = {}
        for t in frames:
            k = int(np.searchsorted(starts, max(t - h, 0), side="right") - 1)
            observed = (k, *edge[t].tolist())
            if observed not in known:
                known[observed] = self._belief(walk[k], settled[k], edge[t])
            key, state, costs, xi = known[observed]
            if key < 0 or self._from_key[key].size == 0:
                # No key seen yet (or a key no template leaves): predict from
                # the start distribution, as for an unseen event.
                chosen_tpl.append(np.full(n_samples, -1))
                position.append(np.zeros(n_samples, int))
                next_state.append(np.zeros(n_samples, int))
                continue
            post, fallback = self.posterior(state, key, costs)
            cand = self._from_key[key]
            if mode == "ml":
                pick = np.full(n_samples, int(np.argmax(post)))
            else:
                pick = np.minimum(np.searchsorted(np.cumsum(post), rng.random(n_samples) * post.sum(),
                                                  side="right"), post.size - 1)
            tpl = cand[pick]
            base = 0 if fallback else state
            nxt = hl._step(np.full(n_samples, base), self._tpl_to[tpl])
            chosen_tpl.append(tpl)
            position.append(xi[pick])
            next_state.append(nxt)
        tpl = np.concatenate(chosen_tpl)
        xi = np.concatenate(position)
        s1 = np.concatenate(next_state)
        frame = np.repeat(frames, n_samples)
        tokens, length, state, last_key = self._continue(tpl, xi, s1, rng, mode)
        between, from_frame = interval_tables(protos, C, Cdot)
        pad = np.arange(tokens.shape[1])[None, :] >= length[:, None]
        times = knot_times(from_frame[frame, tokens[:, 0]], tokens, between, pad)
        need = np.minimum(horizon, C.shape[0] - 1 - frame).astype(float)
        while tokens.shape[1] < MAX_TOKENS and not np.all(times[:, -1] >= need):
            tokens, times, state, last_key = self._extend(tokens, times, length, state, last_key,
                                                          between, rng, mode)
            length = np.full(tokens.shape[0], tokens.shape[1])
        return frame, Cdot, tokens, times

    def _continue(self, tpl, xi, state, rng, mode, n_keys=6):
        """Tokens: the rest of each chosen template after ξ, then generated keys.

        Returns the tokens (padded with each chain's last token) and, per
        chain, the state of M_k and the key it ends at.
        """
        hl = self.high_level
        unknown = tpl < 0
        # Chains with no key yet start from the start distribution of M_k.
        start = np.where(unknown, hl._start_states(None, tpl.size, rng, mode), state)
        keys, visited = hl._run(start, n_keys, rng, mode)
        last_key = np.where(unknown, -1, self._tpl_to[np.maximum(tpl, 0)])
        seq = np.column_stack([last_key, keys])
        # Chains without a key: begin at their first generated key.
        seq[unknown, 0] = seq[unknown, 1]
        chosen = np.empty((tpl.size, n_keys), dtype=np.int64)
        for m in range(n_keys):
            chosen[:, m] = self._choose_templates(seq[:, m], seq[:, m + 1], rng, mode)
        gen, total = self._concatenate(chosen)
        # The rest of the current template: positions ξ+1 .. end.
        L = self._tpl_tokens.shape[1]
        rest_len = np.where(unknown, 0, self._tpl_len[np.maximum(tpl, 0)] - xi - 1)
        col = np.arange(L)
        rest = self._tpl_tokens[np.maximum(tpl, 0)[:, None],
                                np.minimum(xi[:, None] + 1 + col[None, :], L - 1)]
        width = int(rest_len.max()) + gen.shape[1] - 1
        out = np.empty((tpl.size, max(width, 1)), dtype=np.int64)
        for c in range(out.shape[1]):
            from_rest = c < rest_len
            g_idx = np.clip(c - rest_len + np.where(unknown, 0, 1), 0, gen.shape[1] - 1)
            out[:, c] = np.where(from_rest, rest[:, min(c, L - 1)], gen[np.arange(tpl.size), g_idx])
        length = np.where(unknown, total, rest_len + total - 1)
        return out, length, visited[:, -1], keys[:, -1]

    def _extend(self, tokens, times, length, state, last_key, between, rng, mode, n_keys=6):
        """More keys and templates for every chain, from where it stopped.

        The new tokens follow each chain's last real token (``length`` per
        chain); padding in between takes no time.
        """
        hl = self.high_level
        keys, visited = hl._run(state, n_keys, rng, mode)
        seq = np.column_stack([last_key, keys])
        chosen = np.empty((tokens.shape[0], n_keys), dtype=np.int64)
        for m in range(n_keys):
            chosen[:, m] = self._choose_templates(seq[:, m], seq[:, m + 1], rng, mode)
        gen, total = self._concatenate(chosen)
        gen, total = gen[:, 1:], total - 1
        last_real = tokens[np.arange(tokens.shape[0]), length - 1]
        d = np.column_stack([between[last_real, gen[:, 0]], between[gen[:, :-1], gen[:, 1:]]])
        d[np.arange(gen.shape[1])[None, :] >= total[:, None]] = 0.0
        # The times of the padding already equal the last real knot's.
        times = np.hstack([times, times[:, -1:] + np.cumsum(d, axis=1)])
        return np.hstack([tokens, gen]), times, visited[:, -1], keys[:, -1]


def movement_blocks(model, C, templates, template_frames, reference):
    """The movements a synthetic sequence performs, as blocks with repetition counts.

    Each generated frame is labelled with the movement of its nearest
    training frame, each template with the label most of its frames have,
    and consecutive templates with the same label form a block. A block's
    repetitions are its number of templates divided by the number of
    templates one repetition of that movement takes in training.

    Parameters
    ----------
    model : StructuredModel
    C : ndarray, shape (n_frames, d)
        Generated configurations (:meth:`StructuredModel.generate`).
    templates, template_frames : ndarray of int
        The templates used and their first frames.
    reference : list of Sequence
        Training sequences (with labels and repetition numbers).

    Returns
    -------
    list of (str, float)
        (movement, repetitions) per block, in order.
    """
    from .datasets import nearest_labels
    frame_labels = nearest_labels(C, reference)
    ends = np.append(template_frames[1:], len(C))
    inside = template_frames < len(C)
    labels = []
    for a, b in zip(template_frames[inside], np.minimum(ends[inside], len(C))):
        values, counts = np.unique(frame_labels[a:max(b, a + 1)], return_counts=True)
        labels.append(str(values[np.argmax(counts)]))
    per_rep = templates_per_repetition(model, reference)
    blocks = []
    for lab in labels:
        if blocks and blocks[-1][0] == lab:
            blocks[-1][1] += 1
        else:
            blocks.append([lab, 1])
    return [(lab, n / per_rep.get(lab, 1.0)) for lab, n in blocks]


def templates_per_repetition(model, reference):
    """Training instances of atomic behaviours per repetition of each movement."""
    instances = {}
    for ab in model.atomic_behaviours.values():
        for lab, p in zip(ab.labels, ab.probs):
            instances[lab] = instances.get(lab, 0.0) + p * ab.n_instances
    reps = {}
    for s in reference:
        change = np.flatnonzero(s.labels[1:] != s.labels[:-1]) + 1
        for a, b in zip(np.concatenate([[0], change]), np.concatenate([change, [len(s.labels)]])):
            lab = str(s.labels[a])
            reps[lab] = reps.get(lab, 0) + np.unique(s.rep[a:b]).size
    return {lab: instances[lab] / reps[lab] for lab in instances if lab in reps}


def order_fractions(blocks, routine):
    """How well generated blocks follow a routine.

    Parameters
    ----------
    blocks : list of list of (str, float)
        Per generated sequence, its (movement, repetitions) blocks.
    routine : list of (str, int)
        The routine, e.g. [("A", 4), ("S", 4), ("B", 4), ("S", 4)].

    Returns
    -------
    transition_fraction : float
        Of all changes from one movement to the next, the fraction the routine
        has (A→S, S→B, B→S for the silhouettes).
    repetition_fraction : float
        Of the blocks that are complete (neither the first nor the last of a
        sequence, which the sample cuts off), the fraction whose repetitions
        round to the routine's count for that movement.
    n_transitions, n_complete : int
    """
    allowed = {(a, b) for (a, _), (b, _) in zip(routine[:-1], routine[1:])}
    counts = {m: c for m, c in routine}
    good = total = reps_ok = complete = 0
    for seq in blocks:
        for (a, _), (b, _) in zip(seq[:-1], seq[1:]):
            total += 1
            good += (a, b) in allowed
        for lab, n in seq[1:-1]:
            complete += 1
            reps_ok += int(round(n)) == counts.get(lab, -1)
    return (good / total if total else float("nan"), reps_ok / complete if complete else float("nan"),
            total, complete)

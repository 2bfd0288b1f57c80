"""Measuring behaviour models against labelled data: analysis that is not the model itself.

The models never see movement labels. These functions use the labels of
training or test sequences (:class:`vlmm.study.data.datasets.Sequence`) to say what
a model learned or generated: which movement each template belongs to, which
movement each generated frame looks like, and whether synthetic routines
follow the real routine's order (the claim of the paper's Figure 9).
"""
import numpy as np

from .. import _ties
from ..prototypes import nearest
from ..sequences import runs


def nearest_labels(C, sequences):
    """The movement label of the nearest training frame (Euclidean in C) of each frame.

    Labels generated behaviour with what it looks like, so the order of
    movements in synthetic sequences can be measured.

    Parameters
    ----------
    C : ndarray, shape (n_frames, d)
    sequences : list of Sequence
        Labelled reference sequences.

    Returns
    -------
    ndarray of str, shape (n_frames,)
    """
    ref = np.vstack([s.C for s in sequences])
    labels = np.concatenate([s.labels for s in sequences])
    return labels[nearest(np.asarray(C, float), ref)]


def template_labels(model, sequences):
    """The movement most frames of each template's training instances perform.

    Parameters
    ----------
    model : StructuredModel
        Fitted on ``sequences`` (in the same order).
    sequences : list of Sequence
        The labelled training sequences.

    Returns
    -------
    dict of (i, j) to list of str
        One label per template of each atomic behaviour.
    """
    starts = [model.prototype_sequence(s.C)[1] for s in sequences]
    out = {}
    for ij, ab in model.atomic_behaviours_.items():
        labels = []
        for members in ab.members:
            votes = []
            for m in members:
                s, a, b = ab.instances[m]
                lo = starts[s][a]
                hi = starts[s][b] if b < len(starts[s]) else len(sequences[s].labels)
                votes.extend(sequences[s].labels[lo:max(hi, lo + 1)].tolist())
            values, counts = np.unique(votes, return_counts=True)
            labels.append(str(values[np.argmax(counts)]))
        out[ij] = labels
    return out


def prototype_movements(model, sequences, prototypes=None):
    """Which movements the training frames nearest each prototype belong to.

    Parameters
    ----------
    model : PrototypeVLMM or StructuredModel
    sequences : list of Sequence
        Labelled sequences.
    prototypes : array_like of int, optional
        Which prototypes (default: a structured model's key prototypes).

    Returns
    -------
    pandas.DataFrame
        ``prototype``, ``frames`` (how many frames it is nearest to) and
        ``movements`` ("A 40, S 3": frames per movement label).
    """
    import pandas as pd
    P = model.prototypes_
    if prototypes is None:
        prototypes = model.key_prototypes_
    assigned = np.concatenate([P.assign(P.augment(s.C)) for s in sequences])
    labels = np.concatenate([s.labels for s in sequences])
    rows = []
    for p in np.asarray(prototypes):
        values, counts = np.unique(labels[assigned == p], return_counts=True)
        rows.append(dict(prototype=int(p), frames=int((assigned == p).sum()),
                         movements=", ".join(f"{v} {c}" for v, c in zip(values, counts))))
    return pd.DataFrame(rows)


def key_recall(model, sequences):
    """Which keys a structured model finds in which repetition of each movement.

    Every repetition of a movement (a run of one ``rep`` within a block of
    one label) is read as the model reads data: prototypes, then the keys
    among them. A key that a movement's repetitions usually pass (in at
    least half of them) is *typical* of it; its recall is the share of the
    repetitions in which it was found. A key found in fewer than half is an
    *intrusion*.

    Returns
    -------
    pandas.DataFrame
        One row per (movement, key) found at all: ``movement``, ``key``
        (k1, k2, ...), ``share`` of the movement's repetitions it was found
        in, ``repetitions``, and ``typical``.
    """
    import pandas as pd
    found = {}
    for s in sequences:
        tokens, starts = model.prototype_sequence(s.C)
        keys = model.key_of_[tokens]
        visit = keys >= 0
        frames, keys = starts[visit], keys[visit]
        for a, b in zip(*runs([f"{lab}/{r}" for lab, r in zip(s.labels, s.rep)])):
            inside = keys[(frames >= a) & (frames < b)]
            found.setdefault(str(s.labels[a]), []).append(set(inside.tolist()))
    rows = []
    for movement, reps in found.items():
        for g in sorted(set().union(*reps)):
            share = np.mean([g in r for r in reps])
            rows.append(dict(movement=movement, key=f"k{g + 1}", share=float(share), repetitions=len(reps),
                             typical=bool(share >= 0.5)))
    return pd.DataFrame(rows)


def recall_summary(recall):
    """One line per model of :func:`key_recall` tables: typical keys, their mean recall, misses, intrusions.

    Parameters
    ----------
    recall : pandas.DataFrame
        :func:`key_recall` rows, with extra columns naming the model (every
        column other than key_recall's is a grouping key).

    Returns
    -------
    pandas.DataFrame
        ``typical_keys``, ``mean_recall`` (over typical keys), ``missed_somewhere``
        (typical keys missing from at least one repetition), ``intrusions``.
    """
    import pandas as pd
    by = [c for c in recall.columns if c not in ("movement", "key", "share", "repetitions", "typical")]
    rows = []
    for name, g in recall.groupby(by, sort=False):
        typical = g[g.typical]
        rows.append(dict(zip(by, name if isinstance(name, tuple) else (name,)), typical_keys=int(g.typical.sum()),
                         mean_recall=float(typical.share.mean()), missed_somewhere=int((typical.share < 1).sum()),
                         intrusions=int((~g.typical).sum())))
    return pd.DataFrame(rows)


def block_keys(model, sequence):
    """The keys a structured model finds in each movement block of one labelled sequence, in order.

    Returns
    -------
    pandas.DataFrame
        One row per block (a run of one label): ``start`` frame, ``movement``,
        ``after`` (the previous block's movement) and ``keys`` (k1 k2 ... in
        the order visited).
    """
    import pandas as pd
    tokens, starts = model.prototype_sequence(sequence.C)
    keys = model.key_of_[tokens]
    visit = keys >= 0
    frames, keys = starts[visit], keys[visit]
    rows = []
    for a, b in zip(*runs(sequence.labels)):
        inside = keys[(frames >= a) & (frames < b)]
        rows.append(dict(start=int(a), movement=str(sequence.labels[a]),
                         after=rows[-1]["movement"] if rows else "",
                         keys=" ".join(f"k{k + 1}" for k in inside)))
    return pd.DataFrame(rows)


def context_evidence(key_sequences, max_context=6):
    """How often M_k's training data show each key after each context: the evidence for a memory of n keys.

    For every context length n = 1 .. ``max_context``, every position of the
    key sequences with n keys before it is an *event* (n keys, then the
    next). An event seen only once in training cannot be predicted by a
    model fitted without it, so when most events of length n are unique a
    held-out fold cannot reward a memory of n.

    Returns
    -------
    pandas.DataFrame
        ``context`` (n), ``events``, ``seen_once`` (events whose n + 1 keys
        occur nowhere else) and ``share_seen_once``.
    """
    import pandas as pd
    rows = []
    for n in range(1, max_context + 1):
        events = [k[i - n:i + 1] for k in key_sequences for i in range(n, len(k))]
        if not events:
            break
        _, inverse, counts = np.unique(np.array(events), axis=0, return_inverse=True, return_counts=True)
        once = int(np.sum(counts[inverse.ravel()] == 1))
        rows.append(dict(context=n, events=len(events), seen_once=once, share_seen_once=once / len(events)))
    return pd.DataFrame(rows)


def templates_per_repetition(model, sequences, labels=None):
    """Training instances of atomic behaviours per repetition of each movement.

    Returns
    -------
    dict of str to float
        For each movement, how many atomic behaviours one repetition spans in training.
    """
    labels = template_labels(model, sequences) if labels is None else labels
    instances = {}
    for ij, ab in model.atomic_behaviours_.items():
        for lab, members in zip(labels[ij], ab.members):
            instances[lab] = instances.get(lab, 0) + members.size
    reps = {}
    for s in sequences:
        for a, b in zip(*runs(s.labels)):
            lab = str(s.labels[a])
            reps[lab] = reps.get(lab, 0) + np.unique(s.rep[a:b]).size
    return {lab: instances[lab] / reps[lab] for lab in instances if lab in reps}


def movement_blocks(knots, labels, per_repetition):
    """The movements a synthetic sequence performs, as blocks with repetition counts.

    Every template a structured model generates is one of its training
    templates, so it performs the movement its training instances performed
    (:func:`template_labels`); consecutive templates of one movement form a
    block. A direct jump between keys (M_k naming a pair training never
    joined, so no template) performs nothing: it is a block of its own,
    labelled :data:`JUMP` with no repetitions, which :func:`order_fractions`
    counts as a change off the routine. A block's repetitions are its number
    of templates divided by the number one repetition of that movement takes
    in training.

    Parameters
    ----------
    knots : Knots
        What ``StructuredModel.generate(..., return_knots=True)`` returned.
    labels : dict of (i, j) to list of str
        :func:`template_labels` of the model.
    per_repetition : dict of str to float
        :func:`templates_per_repetition` of the model.

    Returns
    -------
    list of (str, float)
        (movement, repetitions) per block, in order.
    """
    blocks = []
    for i, j, which in knots.templates:
        if which < 0:
            blocks.append([JUMP, 0])
            continue
        lab = labels[(int(i), int(j))][int(which)]
        if blocks and blocks[-1][0] == lab:
            blocks[-1][1] += 1
        else:
            blocks.append([lab, 1])
    return [(lab, n / per_repetition.get(lab, 1.0)) for lab, n in blocks]


#: The label :func:`movement_blocks` gives a direct jump between keys.
JUMP = "(jump)"


def order_fractions(blocks, routine):
    """How well generated movement blocks follow a routine (the claim of Figure 9).

    Parameters
    ----------
    blocks : list of list of (str, float)
        Per generated sequence, its (movement, repetitions) blocks.
    routine : list of (str, int)
        The training routine, e.g. [("A", 4), ("S", 4), ("B", 4), ("S", 4)].

    Returns
    -------
    dict
        ``grammar``: of all changes from one movement to the next, the share
        the routine makes (A→S, S→B, B→S for the silhouettes); a direct jump
        (:data:`JUMP`) is one change, never the routine's.
        ``restarts``: of the changes off the routine, the share that go from
        its last movement to its first (S→A): the routine starting again,
        which one training routine never shows (a diagnosis, not part of
        the claim's rule). ``grammar_with_restarts``: ``grammar`` if those
        counted as the routine's.
        ``grammar_in_routine``: ``grammar`` without the changes out of the
        routine's final block (a block that follows the routine's last two
        movements in that order): the training sequences end there, so what
        follows is not the routine's to say (``n_after_end`` of them). The
        claim's rule reads this share (:mod:`vlmm.study.claims`).
        ``order``: of every three consecutive blocks whose first two the
        routine continues (all but its final pair), the share that are three
        consecutive blocks of the routine: the progression the paper means
        (after A and S comes B, after S and B comes S), which needs a memory
        longer than one block. ``repetitions``: of the complete blocks (not
        the first or last of a sequence, which the sample cuts off), the share
        whose repetitions round to the routine's count for that movement.
        ``n_changes``, ``n_triples``, ``n_complete``, ``n_jumps``: what each share is of.
    """
    names = [m for m, _ in routine]
    pairs = set(zip(names[:-1], names[1:]))
    restart = (names[-1], names[0])
    triples = set(zip(names[:-2], names[1:-1], names[2:]))
    continued = {t[:2] for t in triples}
    final = tuple(names[-2:])
    counts = {m: c for m, c in routine}
    changes = good = restarts = judged = ordered = complete = reps_ok = jumps = after_end = good_after_end = 0
    for seq in blocks:
        labels = [lab for lab, _ in seq]
        jumps += labels.count(JUMP)
        # A jump is one change: into it is not counted, out of it is (and is never the routine's).
        for i, pair in enumerate(zip(labels[:-1], labels[1:])):
            if pair[1] == JUMP and pair[0] != JUMP:
                continue
            changes += 1
            good += pair in pairs
            restarts += pair == restart and pair not in pairs
            if i >= 1 and (labels[i - 1], labels[i]) == final:
                after_end += 1
                good_after_end += pair in pairs
        if labels and labels[-1] == JUMP:
            changes += 1
            if len(labels) >= 3 and tuple(labels[-3:-1]) == final:
                after_end += 1
        for triple in zip(labels[:-2], labels[1:-1], labels[2:]):
            if triple[:2] in continued:
                judged += 1
                ordered += triple in triples
        for lab, n in seq[1:-1]:
            if lab != JUMP:
                complete += 1
                reps_ok += int(round(n)) == counts.get(lab, -1)
    share = lambda a, b: a / b if b else float("nan")  # noqa: E731
    return dict(grammar=share(good, changes), order=share(ordered, judged), repetitions=share(reps_ok, complete),
                restarts=share(restarts, changes - good), grammar_with_restarts=share(good + restarts, changes),
                grammar_in_routine=share(good - good_after_end, changes - after_end), n_after_end=after_end,
                n_changes=changes, n_triples=judged, n_complete=complete, n_jumps=jumps)


def synthesis_order(model, sequences, routine, n_samples=100, n_frames=700, seed=1000, start="pi"):
    """:func:`order_fractions` over ``n_samples`` entirely synthetic sequences of a structured model.

    Sample k is ``model.generate(n_frames, rng=seed + k)`` (its knots only:
    :meth:`~vlmm.behaviour.BehaviourModel.generate_knots`); its templates
    are labelled by their training instances (:func:`movement_blocks`).
    ``start``: ``"pi"`` draws the start state from M_k's π (the relative
    frequency of each state predicting a training key, :mod:`vlmm.vlmm`);
    ``"training starts"`` is Section 4.3 read literally, "the relative
    frequency of starting at a particular state ... in the training data":
    the state of the first key of a training key sequence drawn uniformly
    (from ``numpy.random.default_rng([seed, k])``).

    Returns
    -------
    dict
        :func:`order_fractions`, plus ``samples``.
    """
    labels = template_labels(model, sequences)
    per_rep = templates_per_repetition(model, sequences, labels)
    if start not in ("pi", "training starts"):
        raise ValueError(f"start must be 'pi' or 'training starts', got {start!r}")
    # The state after each training key sequence's first key: τ(∅, k) from the empty memory ∅.
    km = model.key_model_
    firsts = [int(km.step(km.state_index(()), int(k[0]))) for k in model.key_sequences_ if len(k)]

    def begin(k):
        if start == "pi":
            return None
        return firsts[int(np.random.default_rng([seed, k]).integers(len(firsts)))]
    blocks = [movement_blocks(model.generate_knots(n_frames, rng=seed + k, start=begin(k)), labels, per_rep)
              for k in range(n_samples)]
    return dict(order_fractions(blocks, routine), samples=n_samples)


def true_next_keys(model, C):
    """For every frame of C, the key that really comes next after the last key reached by then.

    Read from the whole sequence (offline): the prototype sequence of C, the
    key visits among it, and for frame t the first visit after t of a key
    other than the last one visited at or before t (-1 where none follows).
    """
    tokens, starts = model.prototype_sequence(C)
    keys = model.key_of_[tokens]
    visit = keys >= 0
    frames, keys = starts[visit], keys[visit]
    n = C.shape[0]
    out = np.full(n, -1)
    if keys.size == 0:
        return out
    # The next visit of a different key after each visit, by scanning back from the end.
    nxt = np.full(keys.size, -1)
    for i in range(keys.size - 2, -1, -1):
        nxt[i] = keys[i + 1] if keys[i + 1] != keys[i] else nxt[i + 1]
    last = np.searchsorted(frames, np.arange(n), side="right") - 1
    has = last >= 0
    out[has] = nxt[last[has]]
    # Before the first visit the next key is the first one.
    out[~has] = keys[0]
    return out


def _next_key_after_belief(model, C, frames, believed):
    """The key that really follows the key the model believes it last reached, at each of ``frames``.

    :func:`true_next_keys` reads the last key reached from the whole sequence; the model knows a key only
    once its frames are settled (a derivative window later), so around the frame a key is reached the two
    differ, and judging the model's next key against the offline one would count those frames as wrong.
    Here the truth at frame t is the key of the first visit, after the latest visit at or before t of the
    key the model believes in, that differs from it (-1 where there is none, or where the model believes in
    a key not visited by then).
    """
    tokens, starts = model.prototype_sequence(C)
    keys = model.key_of_[tokens]
    visit = keys >= 0
    at, keys = starts[visit], keys[visit]
    out = np.full(len(frames), -1)
    if keys.size == 0:
        return out
    nxt = np.full(keys.size, -1)
    for i in range(keys.size - 2, -1, -1):
        nxt[i] = keys[i + 1] if keys[i + 1] != keys[i] else nxt[i + 1]
    n_keys = len(model.keys_)
    latest = np.full((keys.size, n_keys), -1)                  # latest[i, c]: the last visit <= i of key c
    for i, c in enumerate(keys):
        if i:
            latest[i] = latest[i - 1]
        latest[i, c] = i
    last = np.searchsorted(at, np.asarray(frames), side="right") - 1
    ok = (last >= 0) & (np.asarray(believed) >= 0)
    v = np.full(len(frames), -1)
    v[ok] = latest[last[ok], np.asarray(believed)[ok]]
    out[v >= 0] = nxt[v[v >= 0]]
    return out


def structured_diagnosis(model, sequences):
    """Why a structured model predicts as it does on test data (the diagnosis of Figure 10).

    At every frame with a key behind it: the probability M_k gives the key
    that really comes next (equation 12's second factor, as the model uses it:
    ``key_probs``), and whether the
    template maximising equation 13 leads to it; over the test key
    sequences: the key transitions never seen in training; and how often
    θ's fallback fires.

    Returns
    -------
    dict
        ``frames`` judged, ``share_true_next_key_zero`` (P_Mk = 0),
        ``share_argmax_right`` (the maximising template leads to the true next
        key), ``fallback`` (frames), ``test_transitions`` (key changes in the
        test key sequences), ``unseen_transitions`` (how many of them training
        never had) and ``distinct_unseen`` (which).
    """
    seen = {(int(a), int(b)) for k in model.key_sequences_ for a, b in zip(k[:-1], k[1:])}
    zero = right = judged = fallback = 0
    test_pairs, n_transitions, n_unseen = set(), 0, 0
    for s in sequences:
        C = getattr(s, "C", s)
        b = model.beliefs(C)
        truth = _next_key_after_belief(model, C, b.frame, b.key)
        ok = (b.key >= 0) & (truth >= 0) & (b.posterior.sum(axis=1) > 0)
        zero += int(np.sum(model.key_probs(b.state[ok])[np.arange(ok.sum()), truth[ok]] == 0))
        best = b.to_key[ok, _ties.argmax(b.posterior[ok], axis=1)]
        right += int(np.sum(best == truth[ok]))
        judged += int(ok.sum())
        fallback += int(b.fallback[ok].sum())
        keys = model.key_sequence(C)
        pairs = [(int(a), int(b)) for a, b in zip(keys[:-1], keys[1:])]
        test_pairs |= set(pairs)
        n_transitions += len(pairs)
        n_unseen += sum(pair not in seen for pair in pairs)
    unseen = sorted(test_pairs - seen)
    return dict(frames=judged, share_true_next_key_zero=zero / judged, share_argmax_right=right / judged,
                fallback=fallback, test_transitions=n_transitions, unseen_transitions=n_unseen,
                distinct_unseen=[f"k{a + 1}→k{b + 1}" for a, b in unseen])


def oracle_prediction_error(model, sequences, horizon, n_samples=50, rng=None, every=1):
    """E_T when the candidate templates are restricted to those leading to the true next key.

    An oracle, for diagnosis only: it is told the future key. It separates
    errors in choosing the next atomic behaviour from everything else.

    Returns
    -------
    PredictionError
    """
    from .._checks import check_rng
    from ..prediction import PredictionError, chain_errors
    rng = check_rng(rng)
    P = model.prototypes_
    errors = []
    for s in sequences:
        C = getattr(s, "C", s)
        frames = model.predictable_frames(C.shape[0])[::every]
        cont = model.continuations(C, horizon, n_samples, rng, frames=frames, next_keys=true_next_keys(model, C))
        errors.append(chain_errors(C, cont, P.configuration, P.velocity, horizon))
    errors = np.concatenate(errors)
    valid = np.isfinite(errors)
    count = valid.sum(axis=0)
    mean = np.where(valid, errors, 0).sum(axis=0, dtype=np.float64) / count
    mad = np.where(valid, np.abs(errors - mean.astype(np.float32)), 0).sum(axis=0, dtype=np.float64) / count
    return PredictionError(T=np.arange(1, horizon + 1), mean=mean, mad=mad, count=count)

"""Recognising behaviour: which movement is being performed (beyond the paper, measured).

The paper closes by saying that both of its models "can be utilised for
behaviour recognition"; it never measures it. Here the labelled test data
judge it, in two ways.

**Offline**, a whole segment at once. One model per movement (A, S, B; E1,
E2, E3, S) is fitted on the training *blocks* of that movement (the runs of
its label, :func:`segments`), all on the same prototypes. A held-out segment
(a block, or one repetition of a movement) goes to the movement whose model
gives it the highest likelihood (:class:`MovementModels`):

* **prototype VLMM**: the mean smoothed log-likelihood per token,
  (1/n) Σ_i log2 P(x_i | x_<i), of the segment's prototype sequence (equation
  3) under each movement's VLMM, the segment predicted from its own start:
  minus :meth:`vlmm.VLMM.log_loss` (Witten-Bell smoothing, so never -inf);
* **HMM baseline**: hmmlearn's Gaussian HMM (diagonal covariances) on the
  augmented vectors F (equation 2) projected onto their leading principal
  axes over the training frames (:class:`Features`), the mean log-likelihood
  per frame; its number of states is chosen per movement by held-out
  likelihood within the training data (:func:`choose_hmm_states`).

**Online**, at every frame from the frames up to it only:

* **structured model**: the movement of the template that maximises
  equation 13 (with the likelihood of equation 14) among the templates
  leaving the last key seen (:meth:`vlmm.StructuredModel.beliefs`), each
  template labelled by the movement most frames of its training instances
  perform (:func:`vlmm.study.evaluation.template_labels`); undecided before the
  first key (:func:`structured_online`);
* **prototype VLMM**: the movement whose VLMM gives the last W settled tokens
  the highest likelihood, Σ log2 P(x_i | everything observed before x_i), as
  recognition mode reads a stream (:meth:`MovementModels.online`); W is chosen
  by online accuracy on held-out training data (:func:`choose_window`).

:func:`recognition_delays` measures how long after a movement change the
recogniser names the new movement *for good*: the first time from which its
label stays correct to the end of the block (stable recognition; naming the
new movement once, by chance or by anticipation, does not count).
:func:`anticipations` measures the opposite: how long before a change a
recogniser already names the movement that comes next.
The replication's rules for these results, written down before the numbers
were seen, are the study's (:func:`vlmm.study.comparison.recognition_verdicts`).

**Ceilings.** When every classifier compared names every held-out segment,
the data cannot rank them. The comparison with the baselines is therefore
judged on the hardest offline task, declared before it was run: the first
:data:`PREFIX_S` seconds of every held-out repetition (``by="prefix"``),
what a recogniser knows half a second into a movement; paired over the same
segments with an exact sign test, and
called "inconclusive (ceiling)" if all of them are at 1 there too.
"""
from dataclasses import dataclass

import numpy as np

from . import _ties
from ._checks import check_array, check_float, check_int, check_symbols, not_fitted
from .behaviour import PrototypeVLMM
from .prediction import online_tokens
from .sequences import Sequence, runs

BY = ("block", "repetition", "window", "prefix")
#: Seconds of the start of each repetition classified in the ``"prefix"`` mode.
PREFIX_S = 0.5
#: Method names as they appear in ``figures/fig12_recognition.csv`` and ``fig12_recognition_tasks.csv``.
METHODS = {"first": "prototype VLMM N=1 (first order)", "vlmm": "prototype VLMM N=5",
           "hmm": "Gaussian HMM", "bag": "prototype VLMM N=0 (bag of prototypes)", "majority": "majority class",
           "structured": "structured model, template posterior",
           "window_first": "prototype VLMM N=1, recent tokens", "window": "prototype VLMM N=5, recent tokens",
           "nn_euclidean": "1-NN Euclidean", "nn_dtw_full": "1-NN DTW, full window",
           "nn_dtw": "1-NN DTW, window by leave-one-out"}
MODES = {"block": "offline, block", "repetition": "offline, repetition", "window": "offline, 1 s",
         "prefix": f"offline, first {PREFIX_S:g} s", "online": "online"}


@dataclass(frozen=True)
class Segment:
    """Frames ``start .. stop - 1`` of sequence ``sequence``, all performing movement ``label``."""
    label: str
    sequence: int
    start: int
    stop: int


def _check_labelled(sequences, name="sequences"):
    if isinstance(sequences, Sequence):
        sequences = [sequences]
    if not isinstance(sequences, (list, tuple)) or not sequences:
        raise TypeError(f"{name} must be a non-empty list of labelled Sequence objects")
    for i, s in enumerate(sequences):
        if not isinstance(s, Sequence):
            raise TypeError(f"{name}[{i}] must be a Sequence (with .C, .labels, .rep), got {type(s).__name__}")
    return list(sequences)


def segments(sequences, by="block", seconds=1.0):
    """The movement segments of labelled sequences.

    Parameters
    ----------
    sequences : list of Sequence
    by : {"block", "repetition", "window", "prefix"}
        A block is a run of one label; a repetition a run of one (label,
        rep); a window ``seconds`` of one block (consecutive, not
        overlapping, from the block's start; a shorter remainder is left
        out); a prefix the first ``seconds`` of a repetition (a repetition
        shorter than that is left out).
    seconds : float
        The windows' and prefixes' length.

    Returns
    -------
    list of Segment
    """
    sequences = _check_labelled(sequences)
    if by not in BY:
        raise ValueError(f"by must be one of {BY}, got {by!r}")
    out = []
    for i, s in enumerate(sequences):
        per_rep = by in ("repetition", "prefix")
        key = np.char.add(s.labels.astype(str), np.char.mod("/%d", s.rep)) if per_rep else s.labels
        n = max(round(check_float(seconds, "seconds", minimum=1e-9) * s.fps), 1)
        for a, b in zip(*runs(key)):
            if by == "window":
                out.extend(Segment(str(s.labels[a]), i, int(w), int(w + n)) for w in range(a, b - n + 1, n))
            elif by == "prefix":
                if b - a >= n:
                    out.append(Segment(str(s.labels[a]), i, int(a), int(a + n)))
            else:
                out.append(Segment(str(s.labels[a]), i, int(a), int(b)))
    return out


def training_folds(sequences, n_folds=2):
    """Folds of labelled training data, for choices made on training data only.

    With at least ``n_folds`` sequences, sequence i is held out in fold
    i mod ``n_folds``; with fewer (the silhouettes' single routine), every
    block is cut into ``n_folds`` contiguous parts of equal length and part k
    is held out in fold k, so every movement is in every fold.

    Returns
    -------
    list of (fit, held) pairs
        ``fit`` and ``held`` are lists of Sequence: the contiguous runs of frames
        out of and in fold k.
    """
    sequences = _check_labelled(sequences)
    n_folds = check_int(n_folds, "n_folds", minimum=2)
    if len(sequences) >= n_folds:
        fold = [np.full(len(s), i % n_folds) for i, s in enumerate(sequences)]
    else:
        fold = []
        for s in sequences:
            f = np.empty(len(s), dtype=np.int64)
            for a, b in zip(*runs(s.labels)):
                for k, part in enumerate(np.array_split(np.arange(a, b), n_folds)):
                    f[part] = k
            fold.append(f)

    def pieces(s, mask):
        return [Sequence(s.C[a:b], s.labels[a:b], s.rep[a:b], s.fps) for a, b in zip(*runs(mask)) if mask[a]]

    return [([r for s, f in zip(sequences, fold) for r in pieces(s, f != k)],
             [r for s, f in zip(sequences, fold) for r in pieces(s, f == k)]) for k in range(n_folds)]


# ----------------------------------------------------------------- models
def token_log_probs(vlmm, tokens):
    """log2 P(x_i | x_<i) of every token, smoothed (the terms of :meth:`vlmm.VLMM.log_loss`).

    Parameters
    ----------
    vlmm : VLMM
        Fitted.
    tokens : array_like of int, shape (n,)

    Returns
    -------
    ndarray, shape (n,)
        Their mean is ``-vlmm.log_loss(tokens)``.
    """
    return vlmm.log_probs(check_symbols(tokens, "tokens", vlmm.n_symbols_))


class Features:
    """The HMM baseline's observations: augmented vectors F (equation 2) on their leading principal axes.

    Diagonal Gaussians in the 78-128 dimensions of F, with a few hundred
    training frames per movement, leave states empty and EM unstable; the
    leading principal axes of F over all training frames (no labels used)
    keep most of its variance.

    Parameters
    ----------
    prototypes : Prototypes
        Fitted; only their λ and derivative window are used (F as the prototypes see it).
    n_components : int
    """

    def __init__(self, prototypes, n_components=10):
        self.prototypes = prototypes
        self.n_components = check_int(n_components, "n_components", minimum=1)

    def fit(self, sequences):
        """Principal axes of F over the frames of ``sequences`` (list of Sequence or (n, d) arrays)."""
        from sklearn.decomposition import PCA
        F = np.vstack([self.prototypes.augment(getattr(s, "C", s)) for s in sequences])
        self.pca_ = PCA(self.n_components, svd_solver="full").fit(F)
        return self

    def transform(self, C):
        """C, shape (n_frames, d), as observations, shape (n_frames, n_components)."""
        return self.pca_.transform(self.prototypes.augment(check_array(C, "C", ndim=2)))


class GaussianHMMModel:
    """A Gaussian HMM of one movement (hmmlearn ``GaussianHMM``, diagonal covariances) on :class:`Features`.

    Small Dirichlet priors on the start and transition probabilities and a
    weak prior on the means keep EM defined when a state goes unused.

    Parameters
    ----------
    n_states : int
    features : Features
        Fitted.
    n_iter : int
        EM iterations at most.
    rng : int
        hmmlearn's ``random_state`` (its k-means initialisation).
    """

    def __init__(self, n_states, features, n_iter=25, rng=0):
        self.n_states = check_int(n_states, "n_states", minimum=1)
        self.features = features
        self.n_iter = check_int(n_iter, "n_iter", minimum=1)
        self.rng = check_int(rng, "rng", minimum=0)

    def fit(self, sequences):
        """Fit by EM on a list of (n_frames, d) arrays (one movement's segments)."""
        from hmmlearn.hmm import GaussianHMM
        X = [self.features.transform(C) for C in sequences]
        # EM by scaled forward-backward (about twice as fast as in log space, the same fit to ~1e-14), in log
        # space where scaling underflows; scores are always computed in log space, where a frame far from
        # every state cannot underflow.
        for implementation in ("scaling", "log"):
            self.hmm_ = GaussianHMM(self.n_states, covariance_type="diag", n_iter=self.n_iter,
                                    random_state=self.rng, startprob_prior=1.01, transmat_prior=1.01,
                                    means_weight=1e-2, implementation=implementation)
            try:
                self.hmm_.fit(np.vstack(X), [len(x) for x in X])
                break
            except ValueError as exc:
                if implementation == "log" or "underflow" not in str(exc):
                    raise
        self.hmm_.implementation = "log"
        return self

    def log_likelihood(self, C):
        """Mean log-likelihood per frame of C, shape (n_frames, d), in nats."""
        return self._score(self.features.transform(C))

    def _score(self, X):
        return float(self.hmm_.score(X)) / len(X)


def log_likelihood(model, C):
    """The offline score of a segment C, shape (n_frames, d), under one movement's model.

    A :class:`~vlmm.PrototypeVLMM` gives the mean smoothed log2-likelihood per
    token of C's prototype sequence; anything with a ``log_likelihood(C)``
    method (:class:`GaussianHMMModel`) gives its own.
    """
    return _log_likelihood(model, C, {})


def _log_likelihood(model, C, seen):
    """:func:`log_likelihood`, with ``seen`` holding what models that see C alike share: C's prototype
    sequence for VLMMs on the same prototypes, its features for HMMs on the same :class:`Features`."""
    if isinstance(model, PrototypeVLMM):
        key = ("tokens", id(model.prototypes_))
        if key not in seen:
            seen[key] = model.prototype_sequence(C)[0]
        return float(token_log_probs(model.vlmm_, seen[key]).mean())
    if isinstance(model, GaussianHMMModel):
        key = ("features", id(model.features))
        if key not in seen:
            seen[key] = model.features.transform(C)
        return model._score(seen[key])
    if hasattr(model, "log_likelihood"):
        return model.log_likelihood(C)
    raise TypeError(f"cannot score with a {type(model).__name__}: give a PrototypeVLMM or a model with "
                    "log_likelihood(C)")


class MovementModels:
    """One model per movement, each fitted on that movement's training blocks.

    Parameters
    ----------
    make : callable
        ``make(label)`` returns an unfitted model for movement ``label``: a
        :class:`~vlmm.PrototypeVLMM` on fixed prototypes (the same for every
        movement) or a :class:`GaussianHMMModel`.

    Attributes (after fit)
    ----------------------
    movements_ : list of str
        The movements, sorted.
    models_ : dict of str to model

    Examples
    --------
    >>> from vlmm import PrototypeVLMM                              # doctest: +SKIP
    >>> from vlmm.study import datasets, experiments                # doctest: +SKIP
    >>> ds = datasets.load("silhouette"); protos = experiments.prototypes_for(ds)   # doctest: +SKIP
    >>> make = lambda label: PrototypeVLMM(prototypes=protos, max_memory=5)   # doctest: +SKIP
    >>> mm = MovementModels(make).fit(ds.train)                     # doctest: +SKIP
    >>> mm.classify([ds.test[0].C[:150]])                           # doctest: +SKIP
    array(['A'], dtype='<U1')
    """

    def __init__(self, make):
        if not callable(make):
            raise TypeError(f"make must be a callable make(label) -> model, got {type(make).__name__}")
        self.make = make

    def fit(self, sequences):
        """Fit every movement's model on its blocks in ``sequences`` (list of labelled Sequence)."""
        sequences = _check_labelled(sequences)
        blocks = {}
        for seg in segments(sequences, "block"):
            blocks.setdefault(seg.label, []).append(sequences[seg.sequence].C[seg.start:seg.stop])
        self.movements_ = sorted(blocks)
        self.models_ = {label: self.make(label).fit(blocks[label]) for label in self.movements_}
        return self

    def _check_fitted(self):
        if not hasattr(self, "models_"):
            raise not_fitted("these MovementModels are not fitted yet: call fit(sequences) first")

    def log_likelihoods(self, C):
        """:func:`log_likelihood` of C under every movement's model, shape (n_movements,).

        Models that see C alike (VLMMs on the same prototypes, HMMs on the same
        :class:`Features`: as :meth:`fit` makes them from one ``make``) share
        one prototype sequence or one feature transform of C, computed once:
        the same numbers as :func:`log_likelihood` model by model.
        """
        self._check_fitted()
        seen = {}
        return np.array([_log_likelihood(self.models_[label], C, seen) for label in self.movements_])

    def classify(self, segments_C):
        """The most likely movement of each segment (a list of (n_frames, d) arrays), as an array of str."""
        self._check_fitted()
        if isinstance(segments_C, np.ndarray):
            raise TypeError("give a list of segments (each an (n_frames, d) array), not one array")
        scores = np.array([self.log_likelihoods(C) for C in segments_C])
        return np.array(self.movements_)[np.argmax(scores, axis=1)]

    def classify_segments(self, sequences, by="block", seconds=1.0):
        """Classify every segment of labelled sequences (:func:`segments`).

        Returns
        -------
        pandas.DataFrame
            One row per :class:`Segment`: ``sequence, start, stop, label,
            predicted`` and ``margin``, the performed movement's score minus
            the best other movement's (positive when it is recognised; in the
            models' unit: bits per token for VLMMs, nats per frame for HMMs).
        """
        import pandas as pd
        sequences = _check_labelled(sequences)
        self._check_fitted()
        segs = segments(sequences, by, seconds)
        scores = np.array([self.log_likelihoods(sequences[s.sequence].C[s.start:s.stop]) for s in segs])
        labels = np.array([s.label for s in segs])
        own = np.array(self.movements_)[None, :] == labels[:, None]
        if not own.any(axis=1).all():
            unknown = sorted(set(labels) - set(self.movements_))
            raise ValueError(f"the test data hold movements without a model: {unknown}")
        margin = scores[own] - np.where(own, -np.inf, scores).max(axis=1)
        return pd.DataFrame(dict(sequence=[s.sequence for s in segs], start=[s.start for s in segs],
                                 stop=[s.stop for s in segs], label=labels,
                                 predicted=np.array(self.movements_)[np.argmax(scores, axis=1)], margin=margin))

    def online_scores(self, C, window):
        """Σ log2 P of the last ``window`` settled tokens under each movement's VLMM, at every frame of C.

        At frame t the settled tokens are those an online system knows then
        (:func:`vlmm.prediction.online_tokens`); each token is scored given
        everything observed before it.

        Parameters
        ----------
        C : ndarray, shape (n_frames, d)
        window : int
            W, in tokens.

        Returns
        -------
        ndarray, shape (n_frames, n_movements)
            NaN before the first settled token and before a full derivative window.
        """
        self._check_fitted()
        window = check_int(window, "window", minimum=1)
        models = [self.models_[label] for label in self.movements_]
        if not all(isinstance(m, PrototypeVLMM) for m in models):
            raise TypeError("online scores need a PrototypeVLMM per movement")
        protos = models[0].prototypes_
        if any(not np.array_equal(m.prototypes_.vectors_, protos.vectors_) for m in models):
            raise ValueError("online scores need every movement's VLMM on the same prototypes")
        C = models[0].check_sequence(C)
        online = online_tokens(protos, C)
        logp = np.stack([token_log_probs(m.vlmm_, online.tokens) for m in models])
        total = np.concatenate([np.zeros((len(models), 1)), np.cumsum(logp, axis=1)], axis=1)
        known = online.settled_index() + 1          # settled tokens at each frame
        scores = (total[:, known] - total[:, np.maximum(known - window, 0)]).T
        scores[(known == 0) | ~online.valid] = np.nan
        return scores

    def online(self, C, window):
        """The movement named at every frame of C by the last ``window`` tokens ('' where undecided)."""
        scores = self.online_scores(C, window)
        decided = np.isfinite(scores[:, 0])
        out = np.full(len(scores), "", dtype=object)
        out[decided] = np.array(self.movements_)[np.argmax(scores[decided], axis=1)]
        return out.astype(str)


class MajorityClass:
    """The majority-class baseline: every segment, or every frame, is named the movement most common in training.

    What a recogniser scores by knowing only how often each movement occurs:
    offline, the movement with the most training segments of the kind
    classified (repetitions for ``by="prefix"``); online, the movement with
    the most training frames. Ties go to the first movement in sorted order.

    Attributes (after fit)
    ----------------------
    movements_ : list of str
        The movements, sorted.
    frame_counts_ : dict of str to int
        Training frames of each movement.

    Examples
    --------
    >>> from vlmm.sequences import Sequence
    >>> s = Sequence(np.zeros((6, 1)), np.array(list("AABBBB")), np.array([0, 1, 0, 0, 1, 1]), fps=1)
    >>> m = MajorityClass().fit([s])
    >>> m.online(np.zeros((3, 1))).tolist(), m.majority("repetition")
    (['B', 'B', 'B'], 'A')
    """

    def fit(self, sequences):
        """Count the movements of labelled training sequences (list of Sequence)."""
        self.train_ = _check_labelled(sequences)
        labels = np.concatenate([s.labels for s in self.train_]).astype(str)
        self.movements_ = sorted(set(labels.tolist()))
        self.frame_counts_ = {m: int(np.sum(labels == m)) for m in self.movements_}
        return self

    def _check_fitted(self):
        if not hasattr(self, "movements_"):
            raise not_fitted("this MajorityClass is not fitted yet: call fit(sequences) first")

    def majority(self, by="frames", seconds=1.0):
        """The movement most common in training: by frames, or by training segments of a kind (:func:`segments`)."""
        self._check_fitted()
        if by == "frames":
            counts = self.frame_counts_
        else:
            segs = segments(self.train_, by, seconds)
            counts = {m: sum(s.label == m for s in segs) for m in self.movements_}
        return max(self.movements_, key=lambda m: (counts[m], -self.movements_.index(m)))

    def classify_segments(self, sequences, by="block", seconds=1.0):
        """Name every segment of labelled sequences the majority movement: the columns of
        :meth:`MovementModels.classify_segments` (``margin`` NaN: the baseline has no scores)."""
        import pandas as pd
        sequences = _check_labelled(sequences)
        segs = segments(sequences, by, seconds)
        label = self.majority(by, seconds)
        return pd.DataFrame(dict(sequence=[s.sequence for s in segs], start=[s.start for s in segs],
                                 stop=[s.stop for s in segs], label=np.array([s.label for s in segs]),
                                 predicted=np.full(len(segs), label), margin=np.full(len(segs), np.nan)))

    def online(self, C, window=None):
        """The majority movement (by training frames) at every frame of C (``window`` is ignored)."""
        n = check_array(C, "C", ndim=2).shape[0]
        return np.full(n, self.majority("frames"))


class NearestNeighbour:
    """1-NN classification of series of one length by DTW or Euclidean distance: the time-series baselines.

    What the UCR archive reports for every data set: each test series takes
    the class of its nearest training series (the first among equals).

    Parameters
    ----------
    window : int or None
        The DTW band in samples (:func:`vlmm.dtw.series_distances`): 0 is the
        Euclidean distance, None no band (full window).

    Examples
    --------
    >>> nn = NearestNeighbour(window=None).fit([[0., 0., 1., 2.], [2., 1., 0., 0.]], ["up", "down"])
    >>> nn.predict([[0., 1., 2., 2.]]).tolist()
    ['up']
    """

    def __init__(self, window=0):
        self.window = window

    def fit(self, X, y):
        """Keep the training series X, shape (n, length), and their classes y, shape (n,)."""
        self.X_ = np.asarray(X, dtype=float)
        self.y_ = np.asarray(y).astype(str)
        if self.X_.ndim != 2 or self.y_.shape != self.X_.shape[:1]:
            raise ValueError(f"X must be (n_series, length) with one class in y per series, got shapes "
                             f"{self.X_.shape} and {self.y_.shape}")
        return self

    def predict(self, X):
        """The class of every series of X, shape (n, length): its nearest training series'."""
        from .dtw import series_distances
        if not hasattr(self, "X_"):
            raise not_fitted("this NearestNeighbour is not fitted yet: call fit(X, y) first")
        return self.y_[np.argmin(series_distances(X, self.X_, self.window), axis=1)]


def choose_dtw_window(X, y, percents=tuple(range(21))):
    """The DTW band by leave-one-out 1-NN accuracy on the training series (the UCR archive's rule).

    Parameters
    ----------
    X : ndarray, shape (n, length)
    y : array_like of str, shape (n,)
    percents : sequence of int
        Candidate half-widths in percent of the length (rounded to samples).

    Returns
    -------
    table : pandas.DataFrame
        ``percent, window, accuracy`` (leave-one-out, each series against the others).
    chosen : int
        The window in samples: the narrowest among the most accurate.
    """
    import pandas as pd
    from .dtw import series_distances
    X, y = np.asarray(X, dtype=float), np.asarray(y).astype(str)
    if X.ndim != 2 or y.shape != X.shape[:1] or X.shape[0] < 2:
        raise ValueError(f"X must be (n_series >= 2, length) with one class in y per series, got shapes "
                         f"{X.shape} and {y.shape}")
    rows = []
    for pct in percents:
        pct = check_int(pct, "percents[i]", minimum=0)
        window = int(round(pct * X.shape[1] / 100))
        D = series_distances(X, window=window)
        np.fill_diagonal(D, np.inf)
        rows.append(dict(percent=pct, window=window, accuracy=float(np.mean(y[np.argmin(D, axis=1)] == y))))
    table = pd.DataFrame(rows)
    return table, int(table.window.iloc[int(np.argmax(table.accuracy.to_numpy()))])


def heldout_accuracy(build, sequences, n_folds=5):
    """Accuracy of a classifier on whole held-out training sequences (:func:`training_folds`).

    For choices made on training data only: ``build(fit)`` returns a model
    fitted on the fold's other sequences (anything with
    :meth:`MovementModels.classify_segments`), which then names every held-out block.

    Returns
    -------
    float
        Pooled over the folds.
    """
    if not callable(build):
        raise TypeError(f"build must be a callable build(sequences) -> fitted model, got {type(build).__name__}")
    hits = count = 0
    for fit, held in training_folds(sequences, n_folds):
        r = build(fit).classify_segments(held, "block")
        hits, count = hits + int(np.sum(r.label == r.predicted)), count + len(r)
    return hits / count


# ---------------------------------------------------------- choices on training data
def choose_window(make, sequences, windows=(4, 8, 16, 32), n_folds=2):
    """W for online VLMM recognition: the best online frame accuracy on held-out training data.

    Parameters
    ----------
    make : callable
        As for :class:`MovementModels` (PrototypeVLMMs on fixed prototypes).
    sequences : list of Sequence
        Labelled training sequences, split by :func:`training_folds`.
    windows : sequence of int
    n_folds : int

    Returns
    -------
    table : pandas.DataFrame
        ``window, accuracy`` (pooled over the folds' held-out frames that are decided or not).
    chosen : int
        The most accurate window; the shortest among equals (it reacts soonest).
    """
    import pandas as pd
    windows = [check_int(w, "windows[i]", minimum=1) for w in windows]
    hits, count = np.zeros(len(windows)), 0
    for fit, held in training_folds(sequences, n_folds):
        mm = MovementModels(make).fit(fit)
        for s in held:
            valid = online_tokens(mm.models_[mm.movements_[0]].prototypes_, s.C).valid
            count += int(valid.sum())
            for i, w in enumerate(windows):
                hits[i] += int(np.sum(mm.online(s.C, w)[valid] == s.labels[valid]))
    table = pd.DataFrame(dict(window=windows, accuracy=hits / count))
    return table, int(table["window"].iloc[int(np.argmax(table["accuracy"].to_numpy()))])


def choose_hmm_states(features, sequences, candidates=(1, 2, 4, 8), n_folds=2, n_iter=25, rng=0):
    """The number of HMM states of each movement, by held-out log-likelihood within the training data.

    Parameters
    ----------
    features : Features
        Fitted on the training sequences.
    sequences : list of Sequence
        Labelled training sequences, split by :func:`training_folds`.
    candidates : sequence of int
    n_folds, n_iter, rng
        Folds; EM iterations and seed of :class:`GaussianHMMModel`.

    Returns
    -------
    table : pandas.DataFrame
        ``movement, n_states, heldout`` (mean held-out log-likelihood per frame, nats).
    chosen : dict of str to int
    """
    import pandas as pd
    candidates = [check_int(k, "candidates[i]", minimum=1) for k in candidates]
    total = {}
    for fit, held in training_folds(sequences, n_folds):
        for k in candidates:
            mm = MovementModels(lambda label, k=k: GaussianHMMModel(k, features, n_iter, rng)).fit(fit)
            for seg in segments(held, "block"):
                X = features.transform(held[seg.sequence].C[seg.start:seg.stop])
                ll, n = total.get((seg.label, k), (0.0, 0))
                total[(seg.label, k)] = (ll + float(mm.models_[seg.label].hmm_.score(X)), n + len(X))
    table = pd.DataFrame([dict(movement=m, n_states=k, heldout=ll / n) for (m, k), (ll, n) in sorted(total.items())])
    best = table.loc[table.groupby("movement")["heldout"].idxmax()]
    return table, {str(r.movement): int(r.n_states) for r in best.itertuples()}


# ------------------------------------------------------------------ online, structured
def structured_online(model, template_labels, C):
    """The movement of the most probable template (equations 13-14) at every frame of C.

    Parameters
    ----------
    model : StructuredModel
        Fitted.
    template_labels : dict of (i, j) to list of str
        :func:`vlmm.study.evaluation.template_labels` of the model on its training sequences.
    C : ndarray, shape (n_frames, d)

    Returns
    -------
    ndarray of str, shape (n_frames,)
        '' before the first key and before a full derivative window.
    """
    b = model.beliefs(C)
    width = b.posterior.shape[1]
    table = np.full((len(model.keys_), width), "", dtype=object)
    for g in range(len(model.keys_)):
        for c, (ij, t, _) in enumerate(model.templates_from(g)):
            table[g, c] = template_labels[ij][t]
    out = np.full(model.check_sequence(C).shape[0], "", dtype=object)
    decided = (b.key >= 0) & (b.posterior.sum(axis=1) > 0)
    out[b.frame[decided]] = table[b.key[decided], _ties.argmax(b.posterior[decided], axis=1)]
    return out.astype(str)


# ------------------------------------------------------------------------- scoring
def _check_online(predicted, labels, fps):
    predicted, labels = np.asarray(predicted), np.asarray(labels)
    if predicted.shape != labels.shape or predicted.ndim != 1:
        raise ValueError(f"predicted and labels must be 1-D of one length, got shapes {predicted.shape} "
                         f"and {labels.shape}")
    if not fps > 0:
        raise ValueError(f"fps must be positive, got {fps}")
    return predicted, labels


def _anticipation_start(predicted, labels, a, b):
    """Where block a..b-1 begins to end in a run naming the movement performed next (b if it does not)."""
    if b >= labels.size:
        return b
    run = predicted[a:b][::-1] == labels[b]
    return b - (b - a if run.all() else int(np.argmin(run)))


def recognition_delays(predicted, labels, fps, stable=True):
    """Seconds from each movement change until the recogniser names the new movement for good.

    Stable recognition: the delay of a block starting at frame a is (t - a) /
    fps for the first frame t of the block from which the label stays correct
    to the block's end. A recogniser that names the new movement early (even
    at the change itself) and then changes its mind is not credited until it
    settles; one that already names the movement after next before the block
    ends (anticipating the next change: :func:`anticipations` measures it)
    has not held the label to the end, and is not credited at all.

    Parameters
    ----------
    predicted, labels : array_like of str, shape (n_frames,)
        What was recognised and what was performed, per frame.
    fps : float
    stable : bool
        False: the first frame that names the new movement at all, whatever
        follows (to show how much of a short delay is a guess).

    Returns
    -------
    ndarray, shape (n_changes,)
        One value per change of label (the start of every block but the
        first); NaN where the label is wrong at the block's last frame (or,
        with ``stable=False``, the new movement is never named in the block).

    Examples
    --------
    >>> labels = list("AAABBBBCC")
    >>> recognition_delays(list("AAABABBCA"), labels, fps=1)        # B for good from frame 5; C never for good
    array([ 2., nan])
    >>> recognition_delays(list("AAABABBCA"), labels, fps=1, stable=False)
    array([0., 0.])
    """
    predicted, labels = _check_online(predicted, labels, fps)
    out = []
    for a, b in zip(*[e[1:] for e in runs(labels)]):
        right = predicted[a:b] == labels[a]
        if stable:
            wrong = np.flatnonzero(~right)
            k = 0 if wrong.size == 0 else wrong[-1] + 1     # the first frame after the last mistake
            out.append(k / fps if k < right.size else np.nan)
        else:
            hit = np.flatnonzero(right)
            out.append(hit[0] / fps if hit.size else np.nan)
    return np.array(out, dtype=float)


def anticipations(predicted, labels, fps):
    """Seconds before each movement change from which the recogniser already names the new movement.

    The length of the run at the end of the block before each change that
    names the movement performed after it (0 if the block's last frame names
    something else).

    Parameters
    ----------
    predicted, labels : array_like of str, shape (n_frames,)
    fps : float

    Returns
    -------
    ndarray, shape (n_changes,)

    Examples
    --------
    >>> anticipations(list("AABBBBBCC"), list("AAABBBBCC"), fps=1)
    array([1., 0.])
    """
    predicted, labels = _check_online(predicted, labels, fps)
    starts, ends = runs(labels)
    return np.array([(b - _anticipation_start(predicted, labels, a, b)) / fps
                     for a, b in zip(starts[:-1], ends[:-1])], dtype=float)


def score_online(predicted, sequences, first_frame=0, stable=True):
    """Online accuracy and delays over test sequences.

    Parameters
    ----------
    predicted : list of array of str
        The movement named at every frame of each sequence ('' undecided, which counts as wrong).
    sequences : list of Sequence
        The labelled test sequences.
    first_frame : int
        Frames before it are not scored (before a full derivative window no recogniser can decide).
    stable : bool
        Delays to stable recognition (default) or to the first naming (:func:`recognition_delays`).

    Returns
    -------
    accuracy : float
        Share of scored frames whose movement is named correctly.
    n : int
        Scored frames.
    delays : ndarray
        :func:`recognition_delays` of every movement change, all sequences.
    """
    sequences = _check_labelled(sequences)
    if len(predicted) != len(sequences):
        raise ValueError(f"give one prediction per sequence: {len(predicted)} for {len(sequences)}")
    first_frame = check_int(first_frame, "first_frame", minimum=0)
    hits = sum(int(np.sum(np.asarray(p)[first_frame:] == s.labels[first_frame:])) for p, s in zip(predicted, sequences))
    n = sum(max(len(s) - first_frame, 0) for s in sequences)
    delays = np.concatenate([recognition_delays(p, s.labels, s.fps, stable) for p, s in zip(predicted, sequences)])
    return hits / n, n, delays


def confusion(frame):
    """Counts of (true label, predicted label) from a table with ``label`` and ``predicted`` columns."""
    import pandas as pd
    return pd.crosstab(frame["label"], frame["predicted"]).rename_axis(index="performed", columns="recognised")


# --------------------------------------------------------------------------- rules
def paired_counts(a, b):
    """Segments only ``a`` names correctly, and only ``b`` does (the discordant pairs of a paired comparison).

    Parameters
    ----------
    a, b : pandas.DataFrame
        :meth:`MovementModels.classify_segments` tables of the same segments.

    Returns
    -------
    (int, int)
    """
    keys = ["sequence", "start", "stop", "label"]
    if not a[keys].reset_index(drop=True).equals(b[keys].reset_index(drop=True)):
        raise ValueError("a and b must classify the same segments, in the same order")
    right_a = (a.label == a.predicted).to_numpy()
    right_b = (b.label == b.predicted).to_numpy()
    return int(np.sum(right_a & ~right_b)), int(np.sum(right_b & ~right_a))

"""Prototypes: vector quantisation of the augmented configuration space (Section 2).

Each F_t is replaced by its nearest prototype, and repeats are collapsed
(equation 3), so behaviour becomes a sequence of prototype indices.

The paper derives prototypes "using robust vector quantisation" (Johnson and
Hogg 1996, a competitive-learning network). We use scikit-learn's k-means
(greedy k-means++ seeding, Lloyd iterations, empty clusters relocated, the
best of ``n_init`` restarts): the standard, well-understood form of the same
objective, deterministic given the seed, and run on one thread so that it is
the same whatever the machine's thread settings. On our data it reached a lower
distortion than the hand-written k-means it replaced, in half the time.
"""
import functools

import numpy as np

from ._base import Estimator
from ._checks import check_array, check_float, check_int, check_rng, check_window
from ._ties import TIE
from .configuration import augment, split
from .sequences import runs

FORMAT = "vlmm-prototypes"
VERSION = 1


class Prototypes(Estimator):
    """A set of prototype augmented configurations P = {p_0, ..., p_n}.

    Parameters
    ----------
    n_prototypes : int
        71 for the paper's silhouettes, 87 for its markers (the replication's
        settings, :data:`vlmm.study.paper.SETTINGS`).
    lam : float or None
        λ of equation 2. :meth:`fit` and :meth:`tokens` need it (they augment
        C themselves); :meth:`fit_features` does not, but then the prototypes
        cannot be split into C and Ċ (:attr:`configuration`, :attr:`velocity`).
    window : int or None
        The Savitzky-Golay window of the derivatives
        (:func:`vlmm.configuration.derivative`); None is the central difference.
    rng : numpy.random.Generator, int or None
        Seed of k-means. An int gives the same prototypes at every ``fit``; a
        Generator is drawn from (as scikit-learn's ``random_state``).
    n_init : int
        k-means restarts (k-means++ seeds); the one with the lowest distortion is kept.
    max_iter : int
        Lloyd iterations at most per restart.

    Settings are stored as given and checked by :meth:`fit`.

    Attributes
    ----------
    vectors_ : ndarray, shape (n_prototypes, 2 d)
    distortion_ : float
        Sum of squared distances from frames to their prototypes.
    """

    _fitted_names = ("vectors_",)

    def __init__(self, n_prototypes=71, lam=None, window=None, rng=None, n_init=5, max_iter=300):
        self.n_prototypes = n_prototypes
        self.lam = lam
        self.window = window
        self.rng = rng
        self.n_init = n_init
        self.max_iter = max_iter

    def _check_settings(self, need_lam):
        check_int(self.n_prototypes, "n_prototypes", minimum=1)
        if self.lam is not None:
            check_float(self.lam, "lam", minimum=1e-12)
        elif need_lam:
            raise ValueError("these Prototypes do not know λ: pass lam= to Prototypes")
        check_window(self.window)
        check_int(self.n_init, "n_init", minimum=1)
        check_int(self.max_iter, "max_iter", minimum=1)
        return check_rng(self.rng)

    def fit(self, sequences):
        """Learn the prototypes from configuration sequences (augmented here, with λ and the window).

        Parameters
        ----------
        sequences : ndarray of shape (n_frames, d), Sequence, or a list of them
            Configuration vectors C (equation 4).

        Returns
        -------
        self
        """
        self._check_settings(need_lam=True)
        return self.fit_features([self.augment(C) for C in _configurations(sequences)])

    def fit_features(self, F):
        """Learn the prototypes from augmented sequences F (equation 2) made elsewhere.

        Parameters
        ----------
        F : ndarray, shape (n_frames, 2 d), or list of them

        Returns
        -------
        self
        """
        rng = self._check_settings(need_lam=False)
        seqs = [F] if isinstance(F, np.ndarray) else list(F)
        if not seqs:
            raise ValueError("F is empty: give at least one sequence")
        X = np.vstack([check_array(f, f"F[{i}]", ndim=2) for i, f in enumerate(seqs)])
        if len({f.shape[1] for f in seqs}) != 1:
            raise ValueError("every sequence in F must have the same dimension")
        if X.shape[0] < self.n_prototypes:
            raise ValueError(f"{X.shape[0]} frames cannot make {self.n_prototypes} prototypes")
        from sklearn.cluster import KMeans

        # tol=0: iterate until no frame changes prototype (a Lloyd fixed point). One thread: k-means sums
        # its centres per OpenMP thread, so with more the last bits depend on the thread count (make runs
        # with OMP_NUM_THREADS=1, a plain Jupyter kernel with every core); one costs about 10% on the markers.
        with _thread_pools().limit(limits=1):
            km = KMeans(self.n_prototypes, init="k-means++", n_init=self.n_init, max_iter=self.max_iter, tol=0.0,
                        random_state=int(rng.integers(2**31))).fit(X)
        self.vectors_, self.distortion_ = km.cluster_centers_.astype(float), float(km.inertia_)
        self._index()
        return self

    def _index(self):
        self._half_norms = 0.5 * np.einsum("ij,ij->i", self.vectors_, self.vectors_)

    @property
    def vectors(self):
        """Deprecated name of :attr:`vectors_` (kept for one release)."""
        _deprecated("Prototypes.vectors", "Prototypes.vectors_")
        self._check_fitted("fit(sequences)")
        return self.vectors_

    @property
    def distortion(self):
        """Deprecated name of :attr:`distortion_` (kept for one release)."""
        _deprecated("Prototypes.distortion", "Prototypes.distortion_")
        self._check_fitted("fit(sequences)")
        return self.distortion_

    @classmethod
    def from_vectors(cls, vectors, lam, window=None):
        """Prototypes given directly, shape (n_prototypes, 2 d), e.g. made by hand or loaded."""
        vectors = check_array(vectors, "vectors", ndim=2)
        if vectors.shape[0] < 1 or vectors.shape[1] % 2:
            raise ValueError(f"vectors must have shape (n_prototypes, 2 d), got {vectors.shape}")
        out = cls(vectors.shape[0], lam=None if lam is None else check_float(lam, "lam", minimum=1e-12),
                  window=check_window(window))
        out.vectors_, out.distortion_ = vectors.copy(), float("nan")
        out._index()
        return out

    def to_dict(self):
        """JSON-ready data: the vectors (exact, as JSON floats), λ and the window."""
        self._check_fitted("fit(sequences)")
        return {"format": FORMAT, "version": VERSION, "lam": self.lam, "window": self.window,
                "vectors": self.vectors_.tolist(),
                "distortion": None if np.isnan(self.distortion_) else self.distortion_}

    @classmethod
    def from_dict(cls, data, source="prototype data"):
        """Rebuild from :meth:`to_dict` output; malformed data raise ValueError."""
        if not isinstance(data, dict) or data.get("format") != FORMAT or data.get("version") != VERSION:
            raise ValueError(f"{source} is not {FORMAT!r} version {VERSION}")
        try:
            out = cls.from_vectors(data["vectors"], data["lam"], data["window"])
            if data.get("distortion") is not None:
                out.distortion_ = check_float(data["distortion"], "distortion", minimum=0.0)
            return out
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"{source} is not valid prototype data: {exc}") from None

    def assign(self, F):
        """Index of the nearest prototype (Euclidean) of every frame.

        Parameters
        ----------
        F : ndarray, shape (n_frames, 2 d)

        Returns
        -------
        ndarray of int, shape (n_frames,)
        """
        self._check_fitted("fit(sequences)")
        F = check_array(F, "F", ndim=2, shape=(None, self.vectors_.shape[1]))
        return nearest(F, self.vectors_, self._half_norms)

    def tokens(self, C, return_frames=False):
        """Equation 3 for configuration vectors C: the prototype sequence, repeats collapsed.

        Parameters
        ----------
        C : ndarray of shape (n_frames, d), or Sequence
        return_frames : bool
            Also return the frame at which each token's run starts.

        Returns
        -------
        tokens : ndarray of int, shape (mu,)
        frames : ndarray of int, shape (mu,)
            Only with ``return_frames``.
        """
        (C,) = _configurations(C, "C")
        tokens, frames = collapse_repeats(self.assign(self.augment(C)))
        return (tokens, frames) if return_frames else tokens

    def _split(self):
        self._check_fitted("fit(sequences)")
        if self.lam is None:
            raise ValueError("these Prototypes do not know λ: pass lam= to Prototypes")
        return split(self.vectors_, self.lam)

    @property
    def configuration(self):
        """C part of each prototype, shape (n_prototypes, d)."""
        return self._split()[0]

    @property
    def velocity(self):
        """Ċ of each prototype (per frame), shape (n_prototypes, d)."""
        return self._split()[1]

    def augment(self, C):
        """F for configuration vectors C, with these prototypes' λ and window."""
        if self.lam is None:
            raise ValueError("these Prototypes do not know λ: pass lam= to Prototypes")
        return augment(C, self.lam, self.window)

    @property
    def dim(self):
        """d, the configuration dimension."""
        self._check_fitted("fit(sequences)")
        return self.vectors_.shape[1] // 2


def _configurations(sequences, name="sequences"):
    """One (n, d) array, a Sequence, or a list of either, as a list of arrays (not checked further here)."""
    from .sequences import Sequence
    if isinstance(sequences, (np.ndarray, Sequence)):
        sequences = [sequences]
    out = [s.C if isinstance(s, Sequence) else s for s in sequences]
    if not out:
        raise ValueError(f"{name} is empty: give at least one sequence")
    return out


def _deprecated(old, new):
    import warnings
    warnings.warn(f"{old} is deprecated and will be removed in vlmm 0.4; use {new}", FutureWarning, stacklevel=3)


def flicker(tokens):
    """Fraction of tokens that return at once to the token before last (a→b→a).

    Parameters
    ----------
    tokens : list of ndarray of int

    Examples
    --------
    >>> flicker([np.array([0, 1, 0, 2, 3])])     # of the 3 tokens with a token before last, one returns
    0.3333333333333333
    """
    hits = sum(int(np.sum(t[2:] == t[:-2])) for t in tokens)
    total = sum(max(len(t) - 2, 0) for t in tokens)
    if total == 0:
        raise ValueError("tokens must hold at least one sequence of 3 or more tokens")
    return hits / total


def smallest_window(sequences, windows, n_prototypes, lam, rng=0, limit=0.03, stop=True):
    """The derivative window by the flicker rule: the smallest with under ``limit`` flicker.

    Flicker (:func:`flicker`) is the share of training tokens that return at
    once to the token before last (a→b→a): noise in Ċ that the prototype
    sequence would otherwise carry. Windows are tried smallest first and the
    search stops at the first that passes, each with one k-means restart (the
    rule compares windows, so each gets the same cheap treatment). The rule
    and its 3% limit are the replication's (notebook 02), chosen on its
    synthetic data.

    Parameters
    ----------
    sequences : ndarray, Sequence, or a list of them
        Training data.
    windows : sequence of int or None
        Odd Savitzky-Golay windows to try (None: central differences, tried first).
    n_prototypes : int
    lam : float
        λ of equation 2 for the trial prototypes.
    rng : int
        Seed of every trial's k-means.
    limit : float
    stop : bool
        Stop at the first window that passes (False: try them all, for a table).

    Returns
    -------
    table : pandas.DataFrame
        ``window, tokens, flicker`` for each window tried.
    window : int or None
        The chosen window (None if none passes).
    """
    import pandas as pd

    Cs = _configurations(sequences)
    rows, chosen = [], None
    for w in sorted(windows, key=lambda w: -1 if w is None else w):
        protos = Prototypes(n_prototypes, lam=lam, window=w, rng=np.random.default_rng(rng), n_init=1).fit(Cs)
        tokens = [protos.tokens(C) for C in Cs]
        rows.append(dict(window=w, tokens=sum(map(len, tokens)), flicker=flicker(tokens)))
        if w is not None and rows[-1]["flicker"] < limit and chosen is None:
            chosen = w
            if stop:
                break
    return pd.DataFrame(rows), chosen


@functools.cache
def _thread_pools():
    """One threadpoolctl controller for the process, made once sklearn's k-means (and with it its OpenMP
    runtime and scipy's and numpy's BLAS) is loaded. ``threadpool_limits`` makes a new one every time, listing
    every library the process has loaded: 8 ms per fit in a notebook that has loaded VTK and OpenCV, a second
    of notebook 09's grid of 120 fits. (scikit-learn keeps one controller for the same reason.)"""
    from sklearn.cluster import KMeans  # noqa: F401
    from threadpoolctl import ThreadpoolController
    return ThreadpoolController()


def nearest(X, Y, half_norms=None):
    """Index of the nearest row of Y (Euclidean) for every row of X, ties to the lowest index.

    In 60-130 dimensions a brute-force search beats a KD-tree: |x - y|² =
    |x|² - 2 x·y + |y|², one matrix product per chunk (|x|² is the same for
    every y). The last bits of that product depend on the BLAS kernel the CPU
    gets, so a choice between two rows at (nearly) the same distance, such as
    the mean of two prototypes re-quantised, would hang on them. Rows whose
    best two candidates are within :data:`vlmm._ties.TIE` (relative to the
    squared norms) are therefore decided again from the distances computed
    directly (elementwise, the same bits on every machine), and candidates
    that close to the nearest count as a tie, which goes to the lowest
    index, as :func:`numpy.argmin`'s do.

    Parameters
    ----------
    X : ndarray, shape (n, D)
    Y : ndarray, shape (m, D)
    half_norms : ndarray, shape (m,), optional
        ½|y|² of each row of Y, if already known.

    Returns
    -------
    ndarray of int, shape (n,)

    Examples
    --------
    >>> Y = np.array([[0.0, 0.0], [1.0, 0.0], [3.0, 0.0]])
    >>> nearest(np.array([[0.4, 0.0], [0.5, 0.0], [2.0, 0.0]]), Y).tolist()   # 0.5 and 2.0 are ties
    [0, 0, 1]
    """
    X, Y = np.asarray(X, float), np.asarray(Y, float)
    if half_norms is None:
        half_norms = 0.5 * np.einsum("ij,ij->i", Y, Y)
    out = np.empty(X.shape[0], dtype=np.int64)
    for lo in range(0, X.shape[0], 4096):
        part = X[lo:lo + 4096]
        score = half_norms - part @ Y.T                                   # ½|x - y|² - ½|x|²
        best = np.argmin(score, axis=1)
        out[lo:lo + 4096] = best
        if Y.shape[0] < 2:
            continue
        tol = TIE * (1.0 + 0.5 * np.einsum("ij,ij->i", part, part) + half_norms.max())
        second = np.partition(score, 1, axis=1)[:, 1]
        close = np.flatnonzero(second - score[np.arange(best.size), best] < 4 * tol)
        for i in close:
            direct = 0.5 * np.sum((Y - part[i]) ** 2, axis=1)
            out[lo + i] = np.flatnonzero(direct <= direct.min() + tol[i])[0]
    return out


def collapse_repeats(idx):
    """Equation 3: replace runs of the same prototype by one occurrence.

    Parameters
    ----------
    idx : ndarray of int, shape (n_frames,)

    Returns
    -------
    tokens : ndarray of int, shape (mu,)
        The prototype sequence p_{i_0}, ..., p_{i_mu}.
    frames : ndarray of int, shape (mu,)
        The frame at which each token's run starts.

    Examples
    --------
    >>> collapse_repeats([3, 3, 1, 1, 1, 3, 2])
    (array([3, 1, 3, 2]), array([0, 2, 5, 6]))
    """
    idx = np.asarray(idx)
    frames, _ = runs(idx, "idx")
    return idx[frames].astype(np.int64), frames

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
import numpy as np

from ._checks import NotFittedError, check_array, check_float, check_int, check_rng, check_window
from ._ties import TIE
from .configuration import augment, split

FORMAT = "vlmm-prototypes"
VERSION = 1


class Prototypes:
    """A set of prototype augmented configurations P = {p_0, ..., p_n}.

    Parameters
    ----------
    n_prototypes : int
        71 for the paper's silhouettes, 87 for its markers.
    lam : float, optional
        λ of equation 2, needed to split prototypes into C and Ċ for
        generation (:attr:`configuration`, :attr:`velocity`); may also be
        given to :meth:`fit`.
    window : int or None
        The Savitzky-Golay window the derivatives were taken with
        (:func:`vlmm.configuration.derivative`); prediction uses it to build
        the same features from test data.
    rng : numpy.random.Generator, int or None
    n_init : int
        k-means restarts (k-means++ seeds); the one with the lowest distortion is kept.
    max_iter : int
        Lloyd iterations at most per restart.

    Attributes
    ----------
    vectors : ndarray, shape (n_prototypes, 2 d)
    distortion : float
        Sum of squared distances from frames to their prototypes.
    """

    def __init__(self, n_prototypes, lam=None, window=None, rng=None, n_init=5, max_iter=300):
        self.n_prototypes = check_int(n_prototypes, "n_prototypes", minimum=1)
        self.lam = None if lam is None else check_float(lam, "lam", minimum=1e-12)
        self.window = check_window(window)
        self.rng = check_rng(rng)
        self.n_init = check_int(n_init, "n_init", minimum=1)
        self.max_iter = check_int(max_iter, "max_iter", minimum=1)
        self.vectors = None

    def fit(self, F, lam=None):
        """Learn the prototypes from augmented sequences.

        Parameters
        ----------
        F : ndarray, shape (n_frames, 2 d), or list of them
        lam : float, optional
            λ used to make F (overrides the constructor's).

        Returns
        -------
        self
        """
        if lam is not None:
            self.lam = check_float(lam, "lam", minimum=1e-12)
        seqs = [F] if isinstance(F, np.ndarray) else list(F)
        if not seqs:
            raise ValueError("F is empty: give at least one sequence")
        X = np.vstack([check_array(f, f"F[{i}]", ndim=2) for i, f in enumerate(seqs)])
        if len({f.shape[1] for f in seqs}) != 1:
            raise ValueError("every sequence in F must have the same dimension")
        if X.shape[0] < self.n_prototypes:
            raise ValueError(f"{X.shape[0]} frames cannot make {self.n_prototypes} prototypes")
        from sklearn.cluster import KMeans
        from threadpoolctl import threadpool_limits

        # tol=0: iterate until no frame changes prototype (a Lloyd fixed point). One thread: k-means sums
        # its centres per OpenMP thread, so with more the last bits depend on the thread count (make runs
        # with OMP_NUM_THREADS=1, a plain Jupyter kernel with every core); one costs about 10% on the markers.
        with threadpool_limits(limits=1):
            km = KMeans(self.n_prototypes, init="k-means++", n_init=self.n_init, max_iter=self.max_iter, tol=0.0,
                        random_state=int(self.rng.integers(2**31))).fit(X)
        self.vectors, self.distortion = km.cluster_centers_.astype(float), float(km.inertia_)
        self._index()
        return self

    def _index(self):
        self._half_norms = 0.5 * np.einsum("ij,ij->i", self.vectors, self.vectors)

    @classmethod
    def from_vectors(cls, vectors, lam, window=None):
        """Prototypes given directly, shape (n_prototypes, 2 d), e.g. made by hand or loaded."""
        vectors = check_array(vectors, "vectors", ndim=2)
        if vectors.shape[0] < 1 or vectors.shape[1] % 2:
            raise ValueError(f"vectors must have shape (n_prototypes, 2 d), got {vectors.shape}")
        out = cls(vectors.shape[0], lam=lam, window=window)
        out.vectors, out.distortion = vectors.copy(), float("nan")
        out._index()
        return out

    def to_dict(self):
        """JSON-ready data: the vectors (exact, as JSON floats), λ and the window."""
        self._check_fitted()
        return {"format": FORMAT, "version": VERSION, "lam": self.lam, "window": self.window,
                "vectors": self.vectors.tolist(),
                "distortion": None if np.isnan(self.distortion) else self.distortion}

    @classmethod
    def from_dict(cls, data, source="prototype data"):
        """Rebuild from :meth:`to_dict` output; malformed data raise ValueError."""
        if not isinstance(data, dict) or data.get("format") != FORMAT or data.get("version") != VERSION:
            raise ValueError(f"{source} is not {FORMAT!r} version {VERSION}")
        try:
            out = cls.from_vectors(data["vectors"], data["lam"], data["window"])
            if data.get("distortion") is not None:
                out.distortion = check_float(data["distortion"], "distortion", minimum=0.0)
            return out
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"{source} is not valid prototype data: {exc}") from None

    def _check_fitted(self):
        if self.vectors is None:
            raise NotFittedError("these Prototypes are not fitted yet: call fit(F) first")

    def assign(self, F):
        """Index of the nearest prototype (Euclidean) of every frame.

        Parameters
        ----------
        F : ndarray, shape (n_frames, 2 d)

        Returns
        -------
        ndarray of int, shape (n_frames,)
        """
        self._check_fitted()
        F = check_array(F, "F", ndim=2, shape=(None, self.vectors.shape[1]))
        return nearest(F, self.vectors, self._half_norms)

    def _split(self):
        self._check_fitted()
        if self.lam is None:
            raise ValueError("these Prototypes do not know λ: pass lam= to Prototypes or fit")
        return split(self.vectors, self.lam)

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
            raise ValueError("these Prototypes do not know λ: pass lam= to Prototypes or fit")
        return augment(C, self.lam, self.window)

    @property
    def dim(self):
        """d, the configuration dimension."""
        self._check_fitted()
        return self.vectors.shape[1] // 2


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
    if idx.ndim != 1 or idx.size == 0:
        raise ValueError(f"idx must be a non-empty 1-D array, got shape {idx.shape}")
    start = np.concatenate([[True], idx[1:] != idx[:-1]])
    frames = np.flatnonzero(start)
    return idx[frames].astype(np.int64), frames

"""Prototypes: vector quantisation of the augmented configuration space (Section 2).

Each F_t is replaced by its nearest prototype, and repeats are collapsed
(equation 3), so behaviour becomes a sequence of prototype indices.

The paper derives prototypes "using robust vector quantisation" (Johnson and
Hogg 1996, a competitive-learning network). We use k-means with k-means++
seeding, several restarts keeping the lowest distortion, and no empty
prototypes (an emptied prototype is moved to the frame worst represented):
the standard, well-understood form of the same objective, deterministic given
the Generator. Each restart gets 10 Lloyd iterations; the one with the lowest
distortion is then iterated until no frame changes prototype.
"""
import numpy as np
from scipy import sparse
from scipy.spatial import cKDTree
from scipy.spatial.distance import cdist

from ._checks import check_array, check_float, check_int, check_rng
from .configuration import _check_window, augment, split


RESTART_ITER = 10  # Lloyd iterations per restart before the best one is refined


def _kmeans_pp(X, k, rng):
    """k-means++ seeding (Arthur and Vassilvitskii 2007)."""
    centres = np.empty((k, X.shape[1]))
    centres[0] = X[rng.integers(X.shape[0])]
    d2 = np.sum((X - centres[0]) ** 2, axis=1)
    for j in range(1, k):
        total = d2.sum()
        i = int(rng.choice(X.shape[0], p=d2 / total)) if total > 0 else int(rng.integers(X.shape[0]))
        centres[j] = X[i]
        d2 = np.minimum(d2, np.sum((X - centres[j]) ** 2, axis=1))
    return centres


def _nearest(X, centres):
    """Distance to, and index of, the nearest centre (brute force: in 60-130
    dimensions a KD-tree is slower than one matrix product)."""
    d2 = cdist(X, centres, "sqeuclidean")
    idx = np.argmin(d2, axis=1)
    return np.sqrt(d2[np.arange(X.shape[0]), idx]), idx


def _lloyd(X, centres, max_iter):
    """Lloyd iterations until no frame changes prototype."""
    k, n = centres.shape[0], X.shape[0]
    idx = None
    for _ in range(max_iter):
        dist, new_idx = _nearest(X, centres)
        counts = np.bincount(new_idx, minlength=k)
        for j in np.flatnonzero(counts == 0):
            # An empty prototype moves to the frame worst represented now.
            far = int(np.argmax(dist))
            centres[j], dist[far], new_idx[far] = X[far], 0.0, j
            counts = np.bincount(new_idx, minlength=k)
        if idx is not None and np.array_equal(new_idx, idx):
            break
        idx = new_idx
        members = sparse.csr_matrix((np.ones(n), (idx, np.arange(n))), shape=(k, n))
        centres = (members @ X) / counts[:, None]
    dist, idx = _nearest(X, centres)
    return centres, idx, float(np.sum(dist ** 2))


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
        Restarts (k-means++ seeds, 10 Lloyd iterations each); the one with the
        lowest distortion is refined to convergence.
    max_iter : int
        Lloyd iterations at most for that refinement (it stops when no frame
        changes prototype).

    Attributes
    ----------
    vectors : ndarray, shape (n_prototypes, 2 d)
    distortion : float
        Sum of squared distances from frames to their prototypes.
    """

    def __init__(self, n_prototypes, lam=None, window=None, rng=None, n_init=5, max_iter=300):
        self.n_prototypes = check_int(n_prototypes, "n_prototypes", minimum=1)
        self.lam = None if lam is None else check_float(lam, "lam", minimum=1e-12)
        self.window = _check_window(window)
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
        # Every restart is refined briefly; the best of them is refined to convergence.
        best = None
        for _ in range(self.n_init):
            centres, _, distortion = _lloyd(X, _kmeans_pp(X, self.n_prototypes, self.rng),
                                            min(RESTART_ITER, self.max_iter))
            if best is None or distortion < best[1]:
                best = (centres, distortion)
        centres, _, distortion = _lloyd(X, best[0], self.max_iter)
        self.vectors, self.distortion = centres, distortion
        self._tree = cKDTree(self.vectors)
        return self

    def _check_fitted(self):
        if self.vectors is None:
            raise RuntimeError("these Prototypes are not fitted yet: call fit(F) first")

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
        return self._tree.query(F)[1].astype(np.int64)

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

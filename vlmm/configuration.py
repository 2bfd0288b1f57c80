"""The augmented configuration space (Section 2, equation 2).

F_t = (C_t, λ Ċ_t): the configuration and its first derivative, the
derivative weighted by λ so that Euclidean distances balance shape and motion.

The paper does not say how Ċ is estimated. A plain central difference makes
it noise-dominated on our data (with 3 mm marker noise and λ = 30 the noise
in λĊ is as large as the motion, and a third of the prototype sequence
becomes flicker a→b→a), so Ċ is a Savitzky-Golay derivative: a quadratic
fitted over ``window`` frames. ``window=None`` gives the central difference.

The filter's coefficients are computed exactly (rational arithmetic, then
rounded once to the nearest float) and applied as a sum over the window in a
fixed order, one multiply and one add at a time. scipy's ``savgol_filter``
computes them by least squares (LAPACK) and fits the ends with ``polyfit``,
whose last bits depend on the BLAS kernel the CPU gets; every feature, and so
every prototype and every result downstream, inherited those bits. Ours are
the same on every machine.
"""
import functools
from fractions import Fraction

import numpy as np

from ._checks import check_array, check_float, check_window

POLYORDER = 2


@functools.lru_cache(maxsize=None)
def savgol_matrix(window):
    """Coefficients of the Savitzky-Golay first derivative at every position of a window, exactly.

    Row ``p`` holds the weights that give the derivative, at frame ``p`` of a
    window of ``window`` frames, of the polynomial of degree
    :data:`POLYORDER` fitted to the window by least squares: row 1 of
    (AᵀA)⁻¹Aᵀ with A the Vandermonde matrix of the offsets from ``p``. The
    centre row is the usual centred filter; the other rows serve the ends of
    a sequence and the online estimates.

    Returns
    -------
    ndarray, shape (window, window)
        ``M[p] @ y`` is the derivative at position ``p`` (``scipy.signal.savgol_coeffs(window, 2,
        deriv=1, pos=p, use="dot")``, to rounding).

    Examples
    --------
    >>> savgol_matrix(5)[2].tolist()                     # the centred filter: k / 10
    [-0.2, -0.1, 0.0, 0.1, 0.2]
    """
    window = check_window(window)
    rows = []
    for p in range(window):
        x = [Fraction(k - p) for k in range(window)]
        # Normal equations G β = Aᵀy with G[i][j] = Σ x^(i+j); the derivative at x = 0 is β_1.
        G = [[sum(v ** (i + j) for v in x) for j in range(POLYORDER + 1)] for i in range(POLYORDER + 1)]
        inverse = _inverse(G)
        rows.append([float(sum(inverse[1][i] * v ** i for i in range(POLYORDER + 1))) for v in x])
    out = np.array(rows)
    out.flags.writeable = False
    return out


def _inverse(G):
    """Exact inverse of a small matrix of Fractions (Gauss-Jordan)."""
    n = len(G)
    A = [list(row) + [Fraction(int(i == j)) for j in range(n)] for i, row in enumerate(G)]
    for c in range(n):
        pivot = next(r for r in range(c, n) if A[r][c] != 0)
        A[c], A[pivot] = A[pivot], A[c]
        A[c] = [v / A[c][c] for v in A[c]]
        for r in range(n):
            if r != c and A[r][c] != 0:
                A[r] = [a - A[r][c] * b for a, b in zip(A[r], A[c])]
    return [row[n:] for row in A]


def _weighted_sum(weights, terms):
    """Σ_k weights[..., k] · terms[k], accumulated in order k = 0, 1, ..., one multiply and one add at a time.

    Elementwise IEEE products and sums, in an order that never changes, give
    the same bits on every CPU (no BLAS, no SIMD reduction, no fused
    multiply-add). Each product goes into one scratch array and is added in
    place (the same operations as ``out = out + w * t``, without two fresh
    arrays per term).
    """
    out = weights[..., 0] * terms[0]
    product = np.empty_like(out)
    for k in range(1, len(terms)):
        np.multiply(weights[..., k], terms[k], out=product)
        out += product
    return out


def derivative(C, window=None):
    """Ċ_t per frame.

    Parameters
    ----------
    C : ndarray, shape (n_frames, d)
    window : int or None
        Odd length of the Savitzky-Golay window (quadratic fit), or None
        for central differences (C_{t+1} - C_{t-1}) / 2. At the ends of the
        sequence the polynomial fitted to the first or last window is used.

    Returns
    -------
    ndarray, shape (n_frames, d)
        In configuration units per frame.
    """
    C = check_array(C, "C", ndim=2)
    window = check_window(window)
    if C.shape[0] < 2:
        raise ValueError(f"C needs at least 2 frames to take a derivative, got {C.shape[0]}")
    if window is None:
        return np.gradient(C, axis=0)
    n = C.shape[0]
    if n < window:
        raise ValueError(f"C has {n} frames, fewer than the window of {window}")
    M, h = savgol_matrix(window), (window - 1) // 2
    out = np.empty_like(C)
    # Inside: the centred filter. At the ends: the polynomial fitted to the first (last) window,
    # evaluated at each end frame (scipy's mode="interp").
    out[h:n - h] = _weighted_sum(M[h], [C[k:n - window + 1 + k] for k in range(window)])
    out[:h] = _weighted_sum(M[:h, None, :], C[:window])
    out[n - h:] = _weighted_sum(M[window - h:, None, :], C[n - window:])
    return out


def online_derivative(C, window):
    """What an online system knows at each frame about the last frames' Ċ.

    A centred estimate needs h = (window - 1)/2 frames of the future (h = 1
    for central differences). At frame t the derivatives of frames
    t - h + 1 .. t are therefore estimated from the data up to t only: the
    polynomial fitted to the window ending at t (the backward difference for
    central differences), as :func:`derivative` does at the end of a sequence.

    Returns
    -------
    ndarray, shape (n_frames, h + 1, d)
        ``out[t, j]`` is Ċ at frame t - h + j estimated from C[:t + 1];
        ``out[t, 0]`` is the final (centred) estimate. Frames too early for
        a full window are NaN.
    """
    C = check_array(C, "C", ndim=2)
    window = check_window(window)
    if window is None:
        coeffs, width = np.array([[-0.5, 0.0, 0.5], [0.0, -1.0, 1.0]]), 3
    else:
        h = (window - 1) // 2
        coeffs = savgol_matrix(window)[window - 1 - h:]
        width = window
    n = C.shape[0]
    out = np.full((n, coeffs.shape[0], C.shape[1]), np.nan)
    if n >= width:
        # out[t, j] = Σ_k coeffs[j, k] C[t - width + 1 + k], for every t at once.
        terms = [C[k:n - width + 1 + k, None, :] for k in range(width)]
        out[width - 1:] = _weighted_sum(coeffs[:, None, :], terms)
    return out


def augment(C, lam, window=None):
    """Equation 2: F_t = (C_t, λ Ċ_t).

    Parameters
    ----------
    C : ndarray, shape (n_frames, d)
        Configuration vectors.
    lam : float
        λ, the weight of the derivative (10 for the silhouettes, 30 for the
        markers in the paper). Ċ is per frame, so λ also absorbs the frame rate.
    window : int or None
        Savitzky-Golay window for Ċ (see :func:`derivative`).

    Returns
    -------
    ndarray, shape (n_frames, 2 d)
        The configuration part is C itself (in [0, 1]); the derivative part is
        signed, centred on zero (a constant offset would change no distance).
    """
    lam = check_float(lam, "lam", minimum=0.0)
    if lam == 0:
        raise ValueError("lam must be positive: with λ = 0 the derivative cannot be recovered")
    return np.hstack([np.asarray(C, float), lam * derivative(C, window)])


def split(F, lam):
    """(C, Ċ) from augmented vectors: the inverse of :func:`augment`'s layout."""
    F = check_array(F, "F", ndim=2)
    if F.shape[1] % 2:
        raise ValueError(f"F must have an even number of columns (C and λĊ), got {F.shape[1]}")
    d = F.shape[1] // 2
    return F[:, :d], F[:, d:] / lam

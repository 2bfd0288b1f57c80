"""The augmented configuration space (Section 2, equation 2).

F_t = (C_t, λ Ċ_t): the configuration and its first derivative, the
derivative weighted by λ so that Euclidean distances balance shape and motion.

The paper does not say how Ċ is estimated. A plain central difference makes
it noise-dominated on our data (with 3 mm marker noise and λ = 30 the noise
in λĊ is as large as the motion, and a third of the prototype sequence
becomes flicker a→b→a), so Ċ is a Savitzky-Golay derivative: a quadratic
fitted over ``window`` frames. ``window=None`` gives the central difference.
"""
import numpy as np
from scipy.signal import savgol_coeffs, savgol_filter

from ._checks import check_array, check_float, check_window

POLYORDER = 2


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
    if C.shape[0] < window:
        raise ValueError(f"C has {C.shape[0]} frames, fewer than the window of {window}")
    return savgol_filter(C, window, POLYORDER, deriv=1, axis=0, mode="interp")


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
        coeffs = np.stack([savgol_coeffs(window, POLYORDER, deriv=1, pos=window - 1 - h + j,
                                         use="dot") for j in range(h + 1)])
        width = window
    out = np.full((C.shape[0], coeffs.shape[0], C.shape[1]), np.nan)
    if C.shape[0] >= width:
        windows = np.lib.stride_tricks.sliding_window_view(C, width, axis=0)  # (n - w + 1, d, w)
        out[width - 1:] = np.einsum("jw,ndw->njd", coeffs, windows)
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

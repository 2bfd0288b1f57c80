"""From prototype sequences back to frames (Section 3.2.1, equation 8).

Repeats were removed from the prototype sequences, so generated prototypes
carry no timing. Assuming constant acceleration between two prototypes, the
time between them is (equation 8)

    δ_r = 2 |C_{r+1} - C_r| / (|Ċ_{r+1}| + |Ċ_r|),

in frames (Ċ is per frame), and a cubic Hermite curve with end points C_r,
C_{r+1} and tangents Ċ_r, Ċ_{r+1} (scaled by δ_r on the unit interval) joins
them. Sampling it at whole frames gives a trajectory at the data frame rate.
Behaviour models (:mod:`vlmm.behaviour`) generate and predict through these.
"""
import numpy as np
from scipy.interpolate import CubicHermiteSpline

from ._checks import check_array

# Bounds on δ (frames): two prototypes never take less than a tenth of a frame
# or more than MAX_INTERVAL frames apart, whatever their speeds (equation 8
# divides by the speeds, which may be zero at a rest pose; 0/0, identical
# knots at rest, takes the longest).
MIN_INTERVAL = 0.1
MAX_INTERVAL = 50.0


def intervals(C, Cdot):
    """Equation 8: δ_r between consecutive knots, in frames.

    Parameters
    ----------
    C, Cdot : ndarray, shape (..., n_knots, d)
        Configurations and their derivatives (per frame) at the knots.

    Returns
    -------
    ndarray, shape (..., n_knots - 1)
        Clipped to [MIN_INTERVAL, MAX_INTERVAL].

    Examples
    --------
    >>> intervals(np.array([[0.0], [3.0]]), np.array([[1.0], [2.0]]))
    array([2.])
    """
    C, Cdot = np.asarray(C, float), np.asarray(Cdot, float)
    step = np.linalg.norm(np.diff(C, axis=-2), axis=-1)
    speed = np.linalg.norm(Cdot, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        delta = 2.0 * step / (speed[..., 1:] + speed[..., :-1])
    # 0/0: two identical knots, neither moving: the longest interval.
    return np.clip(np.nan_to_num(delta, nan=MAX_INTERVAL, posinf=MAX_INTERVAL),
                   MIN_INTERVAL, MAX_INTERVAL)


def hermite(C, Cdot, times=None):
    """Cubic Hermite trajectory through knots, timed by equation 8 (scipy).

    Parameters
    ----------
    C, Cdot : ndarray, shape (n_knots, d)
    times : ndarray, optional
        Frames (from the first knot at 0) to sample; default every whole frame
        up to the last knot.

    Returns
    -------
    frames : ndarray, shape (len(times), d)
    knot_times : ndarray, shape (n_knots,)
    """
    C = check_array(C, "C", ndim=2)
    Cdot = check_array(Cdot, "Cdot", ndim=2, shape=C.shape)
    if C.shape[0] < 2:
        raise ValueError("hermite needs at least two knots")
    knot_times = np.concatenate([[0.0], np.cumsum(intervals(C, Cdot))])
    spline = CubicHermiteSpline(knot_times, C, Cdot, axis=0)
    if times is None:
        times = np.arange(0, int(np.floor(knot_times[-1])) + 1)
    return spline(times), knot_times

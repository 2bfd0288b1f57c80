"""Contour tracking: video frames to B-spline configuration vectors (Section 2.1.1).

The pipeline the paper's data went through, run on real image frames:

1. segment the figure from the background (background subtraction, then
   morphological opening and closing, the largest connected component, holes
   filled), with OpenCV;
2. take its outer boundary (``cv2.findContours``), oriented consistently;
3. find the reference point: start from the previous frame's reference point
   (the topmost boundary point in the first frame) and move it along the
   boundary to the locally highest point, the top of the head;
4. resample the boundary evenly by arc length starting at the reference point
   and fit a closed uniform cubic B-spline with 32 control points to it by
   least squares (the B-spline basis from scipy);
5. move the control points to object-centred coordinates and normalise them
   into [0, 1] (equation 4).
"""
import cv2
import numpy as np
from scipy.interpolate import BSpline

from ..._checks import check_int


def _foreground(frame, background, threshold=30.0, open_px=3, close_px=7):
    """The outer contour of the largest foreground blob (OpenCV's point array), or None."""
    diff = cv2.absdiff(frame, background) if frame.dtype == background.dtype == np.uint8 else \
        np.abs(frame.astype(np.float32) - background.astype(np.float32))
    mask = (diff > threshold).astype(np.uint8) * 255
    mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN,
                            cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (open_px, open_px)))
    mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE,
                            cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (close_px, close_px)))
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        return None, mask
    return max(contours, key=cv2.contourArea), mask


def segment(frame, background, threshold=30.0, open_px=3, close_px=7):
    """Foreground mask of the largest moving object, holes filled.

    Background subtraction, then morphological opening and closing; the
    largest blob's outer contour, filled.

    Parameters
    ----------
    frame, background : ndarray, shape (h, w)
        Grey-level image and background estimate.
    threshold : float
        Minimum absolute difference from the background for a foreground pixel.

    Returns
    -------
    ndarray of uint8, shape (h, w)
        255 inside the figure, 0 elsewhere.
    """
    contour, mask = _foreground(frame, background, threshold, open_px, close_px)
    if contour is None:
        raise ValueError("no foreground found: the frame equals the background")
    filled = np.zeros_like(mask)
    cv2.drawContours(filled, [contour], -1, 255, thickness=cv2.FILLED)
    return filled


def _oriented(pts):
    """Contour points (x, y) as floats, anticlockwise on screen."""
    pts = pts[:, 0, :].astype(float)
    x, y = pts[:, 0], pts[:, 1]
    signed_area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    # In image coordinates (y down) a positive shoelace sum is clockwise on screen.
    return pts[::-1] if signed_area > 0 else pts


def outer_boundary(mask):
    """The outer boundary of a mask as (x, y) points, anticlockwise on screen.

    Anticlockwise on screen (y pointing down) means that, from the top of the
    head, the boundary goes down the figure's right side (image left) first.
    """
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        raise ValueError("the mask is empty")
    return _oriented(max(contours, key=len))


def reference_point(boundary, previous=None, window=12.0):
    """Index of the reference point: the locally highest boundary point.

    Starting from the boundary point nearest ``previous`` (or the topmost
    point when there is none), the point moves along the boundary, within
    ``window`` pixels of arc length of where it is, to the highest point
    (smallest y), until it stops moving.
    """
    if previous is None:
        i = int(np.argmin(boundary[:, 1]))
    else:
        i = int(np.argmin(np.sum((boundary - previous) ** 2, axis=1)))
    seg = np.linalg.norm(np.diff(boundary, axis=0, append=boundary[:1]), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(seg)])[:-1]
    total = seg.sum()
    for _ in range(50):
        d = np.abs(arc - arc[i])
        near = np.flatnonzero(np.minimum(d, total - d) <= window)
        j = int(near[np.argmin(boundary[near, 1])])
        if boundary[j, 1] >= boundary[i, 1]:
            return i
        i = j
    return i


def resample_closed(boundary, start, n):
    """``n`` points evenly spaced by arc length around a closed curve, from ``start``."""
    pts = np.roll(boundary, -start, axis=0)
    closed = np.vstack([pts, pts[:1]])
    seg = np.linalg.norm(np.diff(closed, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    s = np.arange(n) * arc[-1] / n
    return np.column_stack([np.interp(s, arc, closed[:, 0]), np.interp(s, arc, closed[:, 1])])


# The centred cardinal cubic B-spline, support [-2, 2].
_CARDINAL_CUBIC = BSpline.basis_element(np.arange(-2.0, 3.0), extrapolate=False)


def closed_bspline_basis(u, n_control):
    """Design matrix of a closed uniform cubic B-spline at parameters ``u``.

    The curve is c(u) = Σ_j P_j B(n u - j), j taken modulo n, with B the
    cardinal cubic B-spline, so control point j is centred at u = j / n.

    Returns
    -------
    ndarray, shape (len(u), n_control)
        Row i holds the weight of each control point at u[i]; the curve is
        ``basis @ control``.
    """
    u = np.mod(np.asarray(u, float), 1.0)
    n = n_control
    s = np.mod(n * u[:, None] - np.arange(n)[None, :] + n / 2, n) - n / 2
    return np.nan_to_num(_CARDINAL_CUBIC(s))


def fit_closed_bspline(points, n_control=32):
    """Least-squares closed uniform cubic B-spline through points in order.

    Parameters
    ----------
    points : ndarray, shape (m, 2), or (m, k) for k / 2 curves sampled alike
        Evenly spaced samples of a closed curve, starting at its reference point.
    n_control : int
        Number of control points.

    Returns
    -------
    ndarray, shape (n_control, 2) (or (n_control, k))
        Control points; the first is the one centred on the reference point.
    """
    m = points.shape[0]
    basis = closed_bspline_basis(np.arange(m) / m, n_control)
    control, *_ = np.linalg.lstsq(basis, points, rcond=None)
    return control


def bspline_curve(control, n_samples=200):
    """Points on the closed uniform cubic B-spline with the given control points."""
    control = np.asarray(control, float)
    return closed_bspline_basis(np.arange(n_samples) / n_samples, control.shape[0]) @ control


def track(frames, background, n_control=32, samples_per_control=8, threshold=30.0):
    """Track a figure through a video to B-spline control points.

    Parameters
    ----------
    frames : ndarray, shape (n_frames, h, w)
    background : ndarray, shape (h, w)
    n_control : int
        Control points per contour (32 in the paper).

    Returns
    -------
    control : ndarray, shape (n_frames, n_control, 2)
        Control points in image coordinates (x, y), reference point first,
        anticlockwise on screen.
    reference : ndarray, shape (n_frames, 2)
        The reference point (top of the head) found in each frame.
    """
    frames = np.asarray(frames)
    if frames.ndim != 3 or frames.dtype.kind not in "uif":
        raise ValueError(f"frames must be a (n_frames, h, w) array of grey levels, got {frames.dtype} "
                         f"of shape {frames.shape}")
    n_control = check_int(n_control, "n_control", minimum=4)
    m = n_control * samples_per_control
    points = np.empty((frames.shape[0], m, 2))
    ref = np.empty((frames.shape[0], 2))
    previous = None
    for t, frame in enumerate(frames):
        contour, _ = _foreground(frame, background, threshold)
        if contour is None:
            raise ValueError(f"frame {t}: no foreground found (the frame equals the background)")
        boundary = _oriented(contour)
        i = reference_point(boundary, previous)
        previous = boundary[i]
        ref[t] = previous
        points[t] = resample_closed(boundary, i, m)
    # Every frame is sampled at the same curve parameters: one least-squares solve for all of them.
    control = fit_closed_bspline(points.transpose(1, 0, 2).reshape(m, -1), n_control)
    return control.reshape(n_control, frames.shape[0], 2).transpose(1, 0, 2), ref


def to_configuration(control, scale):
    """Object-centred, normalised configuration vectors (equation 4).

    The origin is the mean of each frame's control points; coordinates are
    divided by ``scale`` (one length for x and y, so shape is not distorted)
    and shifted by ½, so every component lies in [0, 1] while the figure is
    within ``scale / 2`` of its centre.

    Returns
    -------
    ndarray, shape (n_frames, 2 * n_control)
        C_t = (x₁, y₁, x₂, y₂, ...).
    """
    centred = control - control.mean(axis=1, keepdims=True)
    return (centred / scale + 0.5).reshape(control.shape[0], -1)


def from_configuration(C, scale):
    """Control points (object-centred, in the original units) from C."""
    C = np.asarray(C, float)
    return (C.reshape(*C.shape[:-1], -1, 2) - 0.5) * scale

"""Side-view stick figures of the gait markers (the humanoid needs a head and arms, which they lack).

The "gait" recording's 14 markers (:data:`vlmm.study.data.datasets.GAIT_MARKERS`)
are the trunk (C7 and the jugular notch), the pelvis (four iliac spines) and
each leg's lateral knee, lateral malleolus, heel and second metatarsal head.
Drawn from the performer's left, walking to the right: the trunk from the
mid-trunk to the mid-pelvis, each hip (the mean of its two iliac spines) to
knee to ankle, and the foot as the triangle ankle, heel, toe.
"""
import numpy as np

from ..data.datasets import GAIT_MARKERS

# Okabe-Ito vermillion and blue; the far (right) leg is also dashed, so the legs differ without colour.
LEFT, RIGHT, TRUNK = "#D55E00", "#0072B2", "0.3"
LINESTYLE = {"L": "-", "R": (0, (3, 1.5))}
# Bones as pairs of points; "hip" and "trunk", "pelvis" are derived points.
_LEG = (("hip", "LEK"), ("LEK", "LM"), ("LM", "HEE"), ("HEE", "MT2"), ("MT2", "LM"))


def _points(X, names):
    """The markers by name, plus the derived points, for frames X of shape (n, n_markers, 3)."""
    P = {n: X[:, i] for i, n in enumerate(names)}
    P["trunk"] = 0.5 * (P["C7"] + P["JN"])
    P["pelvis"] = 0.25 * (P["LASIS"] + P["RASIS"] + P["LPSIS"] + P["RPSIS"])
    for s in "LR":
        P[s + "hip"] = 0.5 * (P[s + "ASIS"] + P[s + "PSIS"])
    return P


def gait_strip(ax, X, names=GAIT_MARKERS, every=10, spacing=0.35, title=None):
    """Draw a sequence of gait poses side by side, seen from the left.

    Parameters
    ----------
    ax : matplotlib Axes
    X : ndarray, shape (n_frames, n_markers, 3)
        Object-centred marker positions in metres (facing +y, z up), e.g.
        :func:`vlmm.motion.from_configuration` of generated C.
    names : sequence of str
        Marker names in the order of X's points.
    every : int
        Draw every ``every``-th frame.
    spacing : float
        Metres between successive figures along the strip.
    title : str, optional

    Returns
    -------
    ndarray of int
        The frames drawn.
    """
    X = np.asarray(X, float)
    frames = np.arange(0, X.shape[0], every)
    P = _points(X[frames], list(names))
    shift = spacing * np.arange(frames.size)
    for s, colour in (("R", RIGHT), ("L", LEFT)):  # the far (right) leg first, the near one over it
        for a, b in _LEG:
            pa, pb = P[s + a], P[s + b]
            ax.plot(np.stack([pa[:, 1], pb[:, 1]]) + shift, np.stack([pa[:, 2], pb[:, 2]]), color=colour, lw=1.2,
                    ls=LINESTYLE[s])
    ax.plot(np.stack([P["trunk"][:, 1], P["pelvis"][:, 1]]) + shift,
            np.stack([P["trunk"][:, 2], P["pelvis"][:, 2]]), color=TRUNK, lw=1.6, ls="-")
    ax.set_aspect("equal")
    ax.axis("off")
    if title:
        ax.set_title(title)
    return frames

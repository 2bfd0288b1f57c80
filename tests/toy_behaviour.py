"""A hand-made 2-D routine whose structured model is known by construction.

Three poses P0, P1, P2 are visited in the fixed order P0 → P1 → P2 → P0,
pausing at each. The movement P0 → P1 has two variants (a straight line, and
an arc bowing down), used in a known order; the others have one. The
prototypes are made by hand: one at rest at each pose (indices 0, 1, 2) and
one every ``STEP`` along each path, carrying the path's velocity. The
trajectory moves at constant speed along the paths, so each frame lies near
exactly one prototype and the prototype sequence is known.
"""
import numpy as np

from vlmm import Prototypes

POSES = np.array([[0.15, 0.5], [0.85, 0.5], [0.5, 0.9]])
SPEED = 0.02   # configuration units per frame
STEP = 0.1     # prototype spacing along a path
DWELL = 12     # frames at rest at each pose
LAM = 10.0


def _path(kind):
    """Points along one movement, from its start pose to its end pose (both excluded)."""
    if kind in ("a", "b"):
        a, b = POSES[0], POSES[1]
        if kind == "a":
            n = int(round(np.linalg.norm(b - a) / STEP))
            return a + (b - a) * np.arange(1, n)[:, None] / n
        t = np.linspace(0, np.pi, 10)[1:-1]
        centre, r = (a + b) / 2, np.linalg.norm(b - a) / 2
        return np.column_stack([centre[0] - r * np.cos(t), centre[1] - 0.8 * r * np.sin(t)])
    a, b = {"12": (POSES[1], POSES[2]), "20": (POSES[2], POSES[0])}[kind]
    n = int(round(np.linalg.norm(b - a) / STEP))
    return a + (b - a) * np.arange(1, n)[:, None] / n


PATHS = {k: _path(k) for k in ("a", "b", "12", "20")}
ENDS = {"a": (0, 1), "b": (0, 1), "12": (1, 2), "20": (2, 0)}


def prototypes():
    """The hand-made prototypes: rest poses 0-2, then each path's points with its velocity."""
    rows = [np.concatenate([p, [0.0, 0.0]]) for p in POSES]
    index = {}
    for kind, pts in PATHS.items():
        i, j = ENDS[kind]
        knots = np.vstack([POSES[i], pts, POSES[j]])
        tangent = np.gradient(knots, axis=0)[1:-1]
        velocity = SPEED * tangent / np.linalg.norm(tangent, axis=1, keepdims=True)
        index[kind] = len(rows) + np.arange(len(pts))
        rows += [np.concatenate([p, LAM * v]) for p, v in zip(pts, velocity)]
    return Prototypes.from_vectors(np.array(rows), lam=LAM, window=None), index


def template_tokens(kind):
    """The prototype sequence of one movement, from key to key."""
    _, index = prototypes()
    i, j = ENDS[kind]
    return np.concatenate([[i], index[kind], [j]])


def movement(kind):
    """Frames of one movement at constant speed along its path, then a pause at its end."""
    i, j = ENDS[kind]
    knots = np.vstack([POSES[i], PATHS[kind], POSES[j]])
    seg = np.linalg.norm(np.diff(knots, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    n = int(np.ceil(s[-1] / SPEED))
    at = np.linspace(0.0, s[-1], n + 1)[1:]
    moving = np.column_stack([np.interp(at, s, knots[:, k]) for k in range(2)])
    return np.vstack([moving, np.tile(POSES[j], (DWELL, 1))])


def routine(variants):
    """C for repetitions of P0 → P1 → P2 → P0, ``variants`` naming each repetition's P0 → P1 ("a" or "b")."""
    parts = [np.tile(POSES[0], (DWELL, 1))]
    for v in variants:
        parts += [movement(v), movement("12"), movement("20")]
    return np.vstack(parts)


TRAIN = "aabaab"   # P(a) = 4/6, P(b) = 2/6 by construction


def figure_eight(n_frames=4000, seed=11):
    """A second toy, with no structure known by construction: a noisy figure of eight that pauses at both ends.

    Twenty laps over ``n_frames`` frames; tests train on the first 3000 and predict the rest.
    """
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 40 * np.pi, n_frames)
    phase = t - np.sin(2 * t) / 2
    return 0.5 + 0.3 * np.column_stack([np.cos(phase), np.sin(2 * phase)]) + 0.002 * rng.normal(size=(n_frames, 2))

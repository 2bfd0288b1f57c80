"""Exercise routines as timelines of movements, with human variation.

A routine is a list of :class:`Movement` repetitions. Each movement moves a
pose vector (joint angles and offsets) from the neutral pose through one or
more extreme poses and back, with zero velocity at the neutral pose and at
every extreme: :func:`bump` profiles, the "dips in velocity" Section 4.1 of
the paper uses for segmentation. Tempo and amplitude are drawn afresh for
every repetition; sway and pose noise are added over the whole routine.
"""
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import gaussian_filter1d


def bump(phase):
    """0 → 1 → 0 over ``phase`` in [0, 1], with zero velocity at 0, ½ and 1."""
    return 0.5 * (1.0 - np.cos(2.0 * np.pi * np.clip(phase, 0.0, 1.0)))


def ease(phase):
    """0 → 1 over ``phase`` in [0, 1], with zero velocity at both ends."""
    return 0.5 * (1.0 - np.cos(np.pi * np.clip(phase, 0.0, 1.0)))


@dataclass(frozen=True)
class Movement:
    """One repetition: a label, and extreme poses visited from a base pose.

    ``extremes`` is a tuple of pose offsets (added to ``base``); the movement
    goes base → extreme₁ → base → extreme₂ → ... → base, each excursion a
    :func:`bump`. ``to`` (optional) ends the movement at ``base + to``
    instead (an :func:`ease`), for movements that change posture, such as
    going down into a squat; then ``extremes`` must be empty.
    """
    label: str
    seconds: float
    extremes: tuple = ()
    base: np.ndarray = None
    to: np.ndarray = None


@dataclass(frozen=True)
class Variation:
    """How much a person varies: relative sd of tempo and amplitude per
    repetition, sway amplitude and period, pose noise (per pose unit), the
    mean hold at the end of each repetition and its relative sd."""
    tempo: float = 0.10
    amplitude: float = 0.10
    sway: np.ndarray = None
    sway_seconds: float = 6.0
    noise: np.ndarray = None
    hold_seconds: float = 0.12
    hold_jitter: float = 0.3

    def scaled(self, variability):
        """The same performer ``variability`` times as variable (0: identical repetitions).

        Every random draw stays where it was (only its size changes), so
        ``scaled(1.0)`` reproduces the original data exactly.
        """
        v = float(variability)
        if not v >= 0:
            raise ValueError(f"variability must be >= 0, got {variability}")
        return Variation(tempo=self.tempo * v, amplitude=self.amplitude * v,
                         sway=None if self.sway is None else np.asarray(self.sway) * v,
                         sway_seconds=self.sway_seconds,
                         noise=None if self.noise is None else np.asarray(self.noise) * v,
                         hold_seconds=self.hold_seconds, hold_jitter=self.hold_jitter * v)


def timeline(movements, fps, n_dims, variation, rng, total_frames=None):
    """Pose trajectory, labels and repetition numbers of a routine.

    Parameters
    ----------
    movements : list of (Movement, int)
        Each repetition with its repetition number within its block.
    fps : float
    n_dims : int
        Length of the pose vector.
    variation : Variation
    rng : numpy.random.Generator
    total_frames : int, optional
        Rescale the drawn durations so the routine has exactly this many frames.

    Returns
    -------
    pose : ndarray, shape (n_frames, n_dims)
        Offsets from the neutral pose.
    labels : ndarray of str, shape (n_frames,)
    rep : ndarray of int, shape (n_frames,)
    """
    seconds = np.array([m.seconds for m, _ in movements])
    seconds = seconds * np.exp(variation.tempo * rng.standard_normal(seconds.size))
    hold = variation.hold_seconds * np.exp(variation.hold_jitter * rng.standard_normal(seconds.size))
    frames = (seconds + hold) * fps
    if total_frames is not None:
        frames = frames * total_frames / frames.sum()
    bounds = np.round(np.concatenate([[0], np.cumsum(frames)])).astype(int)
    n = int(bounds[-1])
    pose = np.zeros((n, n_dims))
    labels = np.empty(n, dtype=object)
    rep = np.zeros(n, dtype=np.int64)
    for (m, r), lo, hi, h in zip(movements, bounds[:-1], bounds[1:], hold):
        # Each repetition moves over its first part and holds still for the rest.
        move = max(int(round((hi - lo) * m.seconds / (m.seconds + h))), 2)
        phase = np.minimum(np.arange(hi - lo) / move, 1.0)
        base = np.zeros(n_dims) if m.base is None else np.asarray(m.base, float)
        scale = np.exp(variation.amplitude * rng.standard_normal())
        seg = np.tile(base, (hi - lo, 1))
        if m.to is not None:
            seg += ease(phase)[:, None] * (np.asarray(m.to, float) * scale)
        k = len(m.extremes)
        for j, extreme in enumerate(m.extremes):
            local = np.clip(phase * k - j, 0.0, 1.0)
            seg += bump(local)[:, None] * (np.asarray(extreme, float) * scale)
        pose[lo:hi] = seg
        labels[lo:hi] = m.label
        rep[lo:hi] = r
    t = np.arange(n) / fps
    if variation.sway is not None:
        phase0 = rng.uniform(0, 2 * np.pi, size=n_dims)
        pose += np.asarray(variation.sway) * np.sin(2 * np.pi * t[:, None] / variation.sway_seconds
                                                    + phase0)
    if variation.noise is not None:
        jitter = gaussian_filter1d(rng.standard_normal((n, n_dims)), sigma=0.08 * fps, axis=0)
        jitter /= jitter.std(axis=0, keepdims=True) + 1e-12
        pose += jitter * np.asarray(variation.noise)
    return pose, labels.astype(str), rep


def blocks(spec):
    """Expand ``[(movement, repeats), ...]`` into ``[(movement, rep), ...]``."""
    return [(m, r) for m, count in spec for r in range(count)]

"""Labelled configuration sequences, and the runs of equal values in one.

A :class:`Sequence` is what every model here reads: configuration vectors
C (equation 4) with, where known, the movement performed at each frame.
:func:`runs` is the one place that finds runs of equal values (a movement's
block, a prototype's repeats for equation 3, a fold's frames).
"""
from dataclasses import dataclass, field

import numpy as np


@dataclass
class Sequence:
    """One recorded routine.

    Attributes
    ----------
    C : ndarray, shape (n_frames, d)
        Configuration vectors (equation 4); the replication's data sets
        store them as float32, every value in [0, 1].
    labels : ndarray of str, shape (n_frames,)
        The movement performed at each frame.
    rep : ndarray of int, shape (n_frames,)
        Which repetition of that movement (0-based, within its block).
    fps : int
        Frames per second.
    extra : dict
        Data-set specific arrays (tracked control points in pixels, which
        marker values were occluded, ...).
    """
    C: np.ndarray
    labels: np.ndarray
    rep: np.ndarray
    fps: int
    extra: dict = field(default_factory=dict)

    def __len__(self):
        return self.C.shape[0]

    @property
    def seconds(self):
        """The sequence's duration."""
        return len(self) / self.fps


def runs(values, name="values"):
    """Where each run of equal values starts and ends (exclusive).

    Parameters
    ----------
    values : array-like, shape (n,)
        Labels, prototype indices or booleans; n >= 1.
    name : str
        The argument's name in the error message.

    Returns
    -------
    starts, ends : ndarray of int, shape (n_runs,)

    Examples
    --------
    >>> runs(["A", "A", "S", "S", "S", "A"])
    (array([0, 2, 5]), array([2, 5, 6]))
    """
    values = np.asarray(values)
    if values.ndim != 1 or values.size == 0:
        raise ValueError(f"{name} must be a non-empty 1-D array, got shape {values.shape}")
    change = np.flatnonzero(values[1:] != values[:-1]) + 1
    return np.concatenate([[0], change]), np.concatenate([change, [values.size]])

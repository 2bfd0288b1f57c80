"""Choices that do not hang on the last bit of a sum.

Two candidates whose values are equal in exact arithmetic (two alignments
with the same cost, two templates with the same posterior) are computed by
sums in different orders, so they differ by rounding, and which one
``argmin`` takes then depends on the CPU's kernels or a change of one ulp in
the data. Here values within :data:`TIE` (relative) of the best are a tie,
and a tie goes to the lowest index, as numpy's ``argmin`` does with exact
ties.
"""
import numpy as np

#: Relative difference below which two values are a tie: far above rounding (1e-16), far below any
#: difference that means something in our data.
TIE = 1e-9


def _tolerance(best):
    return np.where(np.isfinite(best), TIE * np.abs(best), 0.0)


def _first(hits, v, axis):
    """The first index where ``hits``, or, where the values hold a NaN, its first index (as numpy does)."""
    nan = np.isnan(v)
    return np.where(nan.any(axis=axis), np.argmax(nan, axis=axis), np.argmax(hits, axis=axis))


def argmin(values, axis=-1):
    """Index of the smallest value along ``axis``, ties (within :data:`TIE`) to the lowest index.

    Infinite and NaN values are treated as :func:`numpy.argmin` treats them.

    >>> int(argmin([3.0, 1.0 + 1e-15, 1.0, 2.0]))
    1
    """
    v = np.asarray(values, float)
    best = np.min(np.where(np.isnan(v), np.inf, v), axis=axis, keepdims=True)
    return _first(v <= best + _tolerance(best), v, axis)


def argmax(values, axis=-1):
    """Index of the largest value along ``axis``, ties (within :data:`TIE`) to the lowest index.

    Infinite and NaN values are treated as :func:`numpy.argmax` treats them.

    >>> int(argmax([0.2, 0.5, 0.5 * (1 + 1e-15)]))
    1
    """
    v = np.asarray(values, float)
    best = np.max(np.where(np.isnan(v), -np.inf, v), axis=axis, keepdims=True)
    return _first(v >= best - _tolerance(best), v, axis)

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


def argmin(values, axis=-1):
    """Index of the smallest value along ``axis``, ties (within :data:`TIE`) to the lowest index.

    >>> int(argmin([3.0, 1.0 + 1e-15, 1.0, 2.0]))
    1
    """
    v = np.asarray(values, float)
    best = np.min(v, axis=axis, keepdims=True)
    return np.argmax(v <= best + TIE * np.abs(best), axis=axis)


def argmax(values, axis=-1):
    """Index of the largest value along ``axis``, ties (within :data:`TIE`) to the lowest index.

    >>> int(argmax([0.2, 0.5, 0.5 * (1 + 1e-15)]))
    1
    """
    v = np.asarray(values, float)
    best = np.max(v, axis=axis, keepdims=True)
    return np.argmax(v >= best - TIE * np.abs(best), axis=axis)

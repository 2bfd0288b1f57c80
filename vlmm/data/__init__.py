"""Data: the synthetic stand-ins for the paper's two data sets, two real recordings, and the tools behind them.

* :mod:`~vlmm.data.datasets`: generation, fetching, checksums and loading (``datasets.load``);
* :mod:`~vlmm.data.motion`: your own motion capture in (C3D, BVH, positions to configuration vectors);
* :mod:`~vlmm.data.routine`, :mod:`~vlmm.data.silhouette`, :mod:`~vlmm.data.markers`:
  the performer, the rendered 2-D video and the 3-D marker capture;
* :mod:`~vlmm.data.tracking`: the contour tracker (pixels to B-spline control points);
* :mod:`~vlmm.data.sources`: known variable-order symbol sources (tests, benchmark, primer).
"""
from . import datasets

__all__ = ["datasets"]

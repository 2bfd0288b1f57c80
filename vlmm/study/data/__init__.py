"""Data: the synthetic stand-ins for the paper's two data sets, two real recordings, and the tools behind them.

* :mod:`~vlmm.study.data.datasets`: generation, fetching, checksums and loading (``datasets.load``);
* :mod:`~vlmm.motion`: your own motion capture in (C3D, BVH, positions to configuration vectors);
* :mod:`~vlmm.study.data.routine`, :mod:`~vlmm.study.data.silhouette`, :mod:`~vlmm.study.data.markers`:
  the performer, the rendered 2-D video and the 3-D marker capture;
* :mod:`~vlmm.study.data.tracking`: the contour tracker (pixels to B-spline control points);
* :mod:`~vlmm.study.data.sources`: known variable-order symbol sources (tests, benchmark, primer).
"""
from . import datasets

__all__ = ["datasets"]

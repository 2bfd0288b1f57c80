"""The replication study: Galata, Johnson and Hogg (2001) rebuilt on synthetic and real data.

Everything here is about the paper, not the library: the paper's numbers
and our settings (:mod:`~vlmm.study.paper`), the steps the notebooks share
(:mod:`~vlmm.study.experiments`), the synthetic performer and the
recordings (:mod:`vlmm.study.data`), the replicate study and its verdicts
(:mod:`~vlmm.study.claims`, :mod:`~vlmm.study.calibration`), the table of
every verdict (:mod:`~vlmm.study.comparison`), the evaluation against
labels (:mod:`~vlmm.study.evaluation`), intervals and tests
(:mod:`~vlmm.study.uncertainty`) and the figures
(:mod:`vlmm.study.plotting`). It imports the library (:mod:`vlmm`); the
library never imports it.

``from vlmm.study import datasets`` is :mod:`vlmm.study.data.datasets`.
"""
import importlib


def __getattr__(name):
    if name == "datasets":
        value = importlib.import_module("vlmm.study.data.datasets")
        globals()[name] = value
        return value
    raise AttributeError(f"module 'vlmm.study' has no attribute {name!r}")

"""vlmm: variable length Markov models of behaviour.

The library of Galata, Johnson and Hogg, "Learning Variable Length Markov
Models of Behaviour", Computer Vision and Image Understanding 81 (2001), for
your own sequences. Two parts, as the folders show them:

* the library (this package): the VLMM and what it is built from
  (:mod:`~vlmm.vlmm`, :mod:`~vlmm.counting`, :mod:`~vlmm.selection`,
  :mod:`~vlmm.configuration`, :mod:`~vlmm.prototypes`,
  :mod:`~vlmm.interpolation`, :mod:`~vlmm.dtw`); the behaviour models on top
  (:mod:`~vlmm.behaviour`, :mod:`~vlmm.structured`, :mod:`~vlmm.prediction`);
  sequences and motion capture (:mod:`~vlmm.sequences`, :mod:`~vlmm.motion`);
  what goes beyond the paper (:mod:`~vlmm.recognition`,
  :mod:`~vlmm.occlusion`, :mod:`~vlmm.events`, :mod:`~vlmm.tuning`); and the
  course's graded checks (:mod:`vlmm.course`);
* the replication study (:mod:`vlmm.study`): the paper's numbers and our
  settings, the synthetic data and the recordings, the claims, the table and
  the figures. It may import anything; nothing in the library imports it.

``import vlmm`` is light: the names below load their modules on first use, so
``from vlmm import VLMM`` loads numpy and the VLMM's own modules only.
"""
import importlib

#: Public name -> the module that defines it (loaded on first use, PEP 562).
_EXPORTS = {
    "VLMM": "vlmm.vlmm",
    "NotFittedError": "vlmm._checks",
    "PredictionError": "vlmm.prediction",
    "predictor_error": "vlmm.prediction",
    "PrototypeVLMM": "vlmm.behaviour",
    "Prototypes": "vlmm.prototypes",
    "collapse_repeats": "vlmm.prototypes",
    "StructuredModel": "vlmm.structured",
    "augment": "vlmm.configuration",
    "Sequence": "vlmm.sequences",
}

__all__ = sorted(_EXPORTS)
__version__ = "0.3.0"


def __getattr__(name):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'vlmm' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS))

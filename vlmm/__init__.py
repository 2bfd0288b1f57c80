"""vlmm: variable length Markov models of behaviour.

A replication of Galata, Johnson and Hogg, "Learning Variable Length Markov
Models of Behaviour", Computer Vision and Image Understanding 81 (2001).

The parts, as the folders show them: the VLMM itself and what it is built
from (:mod:`~vlmm.vlmm`, :mod:`~vlmm.counting`, :mod:`~vlmm.selection`,
:mod:`~vlmm.configuration`, :mod:`~vlmm.prototypes`, :mod:`~vlmm.interpolation`,
:mod:`~vlmm.dtw`); the behaviour models on top (:mod:`~vlmm.behaviour`,
:mod:`~vlmm.structured`, :mod:`~vlmm.prediction`, :mod:`~vlmm.evaluation`);
what goes beyond the paper (:mod:`~vlmm.recognition`, :mod:`~vlmm.occlusion`,
:mod:`~vlmm.events`, :mod:`~vlmm.tuning`, :mod:`~vlmm.uncertainty`); the
claims and the table (:mod:`~vlmm.claims`, :mod:`~vlmm.comparison`); the data (:mod:`vlmm.data`); the figures
(:mod:`vlmm.plotting`); and the paper's numbers and our settings
(:mod:`~vlmm.paper`, :mod:`~vlmm.experiments`).
"""
from ._checks import NotFittedError
from .behaviour import PrototypeVLMM
from .configuration import augment
from .data import datasets
from .prediction import PredictionError, predictor_error
from .prototypes import Prototypes, collapse_repeats
from .structured import StructuredModel
from .vlmm import VLMM

__all__ = ["VLMM", "NotFittedError", "PredictionError", "PrototypeVLMM", "Prototypes", "StructuredModel",
           "augment", "collapse_repeats", "datasets", "predictor_error"]
__version__ = "0.2.0"

"""vlmm: variable length Markov models of behaviour.

A replication of Galata, Johnson and Hogg, "Learning Variable Length Markov
Models of Behaviour", Computer Vision and Image Understanding 81 (2001).
"""
from .configuration import augment
from .interpolation import synthesise
from .prediction import extrapolate, predictor_error
from .prototypes import Prototypes, collapse_repeats
from .structured import StructuredModel
from .vlmm import VLMM

__all__ = ["VLMM", "Prototypes", "StructuredModel", "augment", "collapse_repeats", "extrapolate", "predictor_error",
           "synthesise"]
__version__ = "0.1.0"

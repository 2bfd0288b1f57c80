"""vlmm: variable length Markov models of behaviour.

A replication of Galata, Johnson and Hogg, "Learning Variable Length Markov
Models of Behaviour", Computer Vision and Image Understanding 81 (2001).
"""
from .vlmm import VLMM

__all__ = ["VLMM"]
__version__ = "0.1.0"

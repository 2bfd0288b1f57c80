"""Graded exercises of the course: checkers that test a student's implementation of the method.

Each chapter 00-06 ends with an exercise in which the student writes one piece
of the paper's method by hand; the matching checker here runs the student's
function on hidden random cases (drawn from a fixed seed, so every run is the
same) and compares it with what the library computes:

=====================================  ======================================  =======
checker                                what it checks (the paper)              chapter
=====================================  ======================================  =======
:func:`check_delta_h`                  ΔH(aw, w), equation 5                   00
:func:`check_augment`                  F_t = (C_t, λĊ_t), equation 2           01
:func:`check_prune`                    pruning to the PST (Section 3.1)        02
:func:`check_prediction_error`         E_T, equation 9                         03
:func:`check_key_prototypes`           key prototypes, equation 10             04
:func:`check_intervals`                δ_r, equation 8                         05
:func:`check_posterior`                the template posterior, equations 12-14 06
=====================================  ======================================  =======

A checker prints one line when every case passes and raises ``AssertionError``
naming the failing input, the expected and the returned value, and a hint,
when one does not. It is course material: the library (``vlmm`` and its other
subpackages) never imports it.
"""
from .checks import (
                     check_augment,
                     check_delta_h,
                     check_intervals,
                     check_key_prototypes,
                     check_posterior,
                     check_prediction_error,
                     check_prune,
)

__all__ = ["check_augment", "check_delta_h", "check_intervals", "check_key_prototypes", "check_posterior",
           "check_prediction_error", "check_prune"]

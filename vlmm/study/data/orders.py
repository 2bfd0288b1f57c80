"""Routines of the same marker movements in another order: the task that needs memory (notebook 13).

Three units, each leaving the neutral pose and coming back to it: E1; E2 with
the squat S inside (down, arms up twice, up); E3 with the twist S inside (in,
arms up twice, out). A routine is an order of the units, repeated: "E1 E2
E3" or "E1 E3 E2". Both orders hold the same movements as often, so which
poses occur, and how often, cannot tell them apart; only what follows what
at the neutral pose between units can.

Made as the markers data set is (:mod:`~vlmm.study.data.markers`): its
movements, performer variation, body proportions, capture noise and
occlusion gaps (:func:`~vlmm.study.data.markers.capture` with the routine
given), then :func:`~vlmm.study.data.markers.acquire`.
"""
import numpy as np

from ..._checks import check_int, check_rng
from ...sequences import Sequence
from . import markers as mk

UNITS = {"E1": (mk.E1,), "E2": (mk.E2_DOWN, mk.S_SQUAT, mk.S_SQUAT, mk.E2_UP),
         "E3": (mk.E3_IN, mk.S_TWIST, mk.S_TWIST, mk.E3_OUT)}


def movements(order, cycles):
    """The repetitions of ``order`` (unit names) repeated ``cycles`` times, as ``timeline`` takes them."""
    order = tuple(order)
    if not order or any(u not in UNITS for u in order):
        raise ValueError(f"order must be a non-empty sequence of units {tuple(UNITS)}, got {order!r}")
    cycles = check_int(cycles, "cycles", minimum=1)
    out = []
    for unit in order * cycles:
        rep = {}
        for m in UNITS[unit]:
            rep[m.label] = rep.get(m.label, -1) + 1 if m.label == "S" else 0
            out.append((m, rep[m.label]))
    return out


def capture(order, cycles, rng, variability, noise_mm=3.0, gap_rate=0.08, gap_frames=(3, 15)):
    """One performance of a routine, acquired: C (n, 78), the movement of every frame, and its repetition.

    :func:`vlmm.study.data.markers.capture` with the routine given, followed by ``acquire``.
    """
    recording = mk.capture(check_rng(rng), noise_mm, gap_rate, gap_frames, variability,
                           movements=movements(order, cycles))
    return mk.acquire(recording), recording["labels"], recording["rep"]


def routines(orders, seed, per_order, cycles, variability):
    """``per_order`` performances of every order, each by a fresh performer, labelled with its order's name.

    Parameters
    ----------
    orders : dict of str to sequence of str
        Name -> order of units (e.g. ``{"P": ("E1", "E2", "E3"), "Q": ("E1", "E3", "E2")}``).
    seed : int
        Every performance draws from its own child of ``SeedSequence(seed)``, the orders alternating.
    per_order, cycles : int
    variability : float
        The performer's (:meth:`vlmm.study.data.routine.Variation.scaled`).

    Returns
    -------
    list of Sequence
        Labels: the order's name at every frame; ``extra["movements"]``, ``extra["rep"]``: the movement
        performed at each frame and its repetition.
    """
    per_order = check_int(per_order, "per_order", minimum=1)
    names = list(orders)
    children = np.random.SeedSequence(check_int(seed, "seed", minimum=0)).spawn(per_order * len(names))
    out = []
    for k, child in enumerate(children):
        name = names[k % len(names)]
        C, labels, rep = capture(orders[name], cycles, np.random.default_rng(child), variability)
        out.append(Sequence(C=C, labels=np.full(len(C), name, dtype="U8"), rep=np.zeros(len(C), dtype=np.int64),
                            fps=mk.FPS, extra=dict(movements=labels, rep=rep)))
    return out

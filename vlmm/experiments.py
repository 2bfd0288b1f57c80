"""The settings of the paper's experiments on our data, and the steps they share.

One place for the per-data-set choices (λ, number of prototypes, derivative
window, horizon, seeds) so every notebook makes the same prototypes and token
sequences from the same data.
"""
from dataclasses import dataclass

import numpy as np

from . import paper
from .prototypes import Prototypes, collapse_repeats


@dataclass(frozen=True)
class Setting:
    name: str
    lam: float
    n_prototypes: int
    window: int
    horizon: int
    seed: int
    prototype_N: tuple
    structured_N: tuple


SETTINGS = {
    # The Savitzky-Golay window is the smallest odd window (about 0.25 s) for
    # which fewer than 3% of training tokens are immediate returns a→b→a
    # (notebook 02); the horizon is the paper's 70 frames at 25 fps and 150 (3 s) at 50 fps.
    "silhouette": Setting("silhouette", lam=paper.DATA["silhouette"]["lam"],
                          n_prototypes=paper.DATA["silhouette"]["n_prototypes"], window=7,
                          horizon=70, seed=71, prototype_N=(5, 20), structured_N=(4, 6, 8)),
    "markers": Setting("markers", lam=paper.DATA["markers"]["lam"],
                       n_prototypes=paper.DATA["markers"]["n_prototypes"], window=13,
                       horizon=150, seed=87, prototype_N=(5, 20), structured_N=(2, 4)),
}


def prototypes_for(dataset, setting=None, n_prototypes=None, lam=None, window=None):
    """Prototypes of a data set's training sequences, seeded by its setting."""
    s = SETTINGS[dataset.name] if setting is None else setting
    protos = Prototypes(s.n_prototypes if n_prototypes is None else n_prototypes,
                        lam=s.lam if lam is None else lam,
                        window=s.window if window is None else window,
                        rng=np.random.default_rng(s.seed))
    return protos.fit([protos.augment(seq.C) for seq in dataset.train])


def token_sequences(protos, sequences):
    """Prototype sequences with repeats removed (equation 3), one per sequence."""
    return [collapse_repeats(protos.assign(protos.augment(seq.C)))[0] for seq in sequences]


def flicker(tokens):
    """Fraction of tokens that return at once to the token before last (a→b→a)."""
    hits = sum(int(np.sum(t[2:] == t[:-2])) for t in tokens)
    return hits / sum(max(len(t) - 2, 0) for t in tokens)

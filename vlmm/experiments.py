"""The settings of the paper's experiments on our data, and the steps they share.

One place for the per-data-set choices (λ, number of prototypes, derivative
window, horizon, seeds) so every notebook makes the same prototypes and token
sequences from the same data.
"""
import os
from dataclasses import dataclass
from pathlib import Path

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
    # (notebook 02), chosen on the first release's data (variability 1) and kept for the calibrated data:
    # choosing it again there would change the prototypes that the calibration (vlmm.calibration) reads its
    # state counts from, a loop (on the calibrated silhouettes the rule would pick 5 frames; notebook 02
    # prints it). The horizon is the paper's 70 frames at 25 fps and 150 (3 s) at 50 fps.
    "silhouette": Setting("silhouette", lam=paper.DATA["silhouette"]["lam"],
                          n_prototypes=paper.DATA["silhouette"]["n_prototypes"], window=7,
                          horizon=70, seed=71, prototype_N=(5, 20), structured_N=(4, 6, 8)),
    "markers": Setting("markers", lam=paper.DATA["markers"]["lam"],
                       n_prototypes=paper.DATA["markers"]["n_prototypes"], window=13,
                       horizon=150, seed=87, prototype_N=(5, 20), structured_N=(2, 4)),
}


#: How many prototype sets ``prototypes_for`` keeps in its cache: the most recently used, well more
#: than one full build uses. Older entries (settings nobody uses any more, or keys of an earlier
#: version of the code, which can never match again) are removed.
CACHE_ENTRIES = 64


def prototypes_for(dataset, setting=None, n_prototypes=None, lam=None, window=None, seed=None, n_init=5,
                   cache=True):
    """Prototypes of a data set's training sequences, seeded by its setting (or ``seed``).

    Many notebooks make the same prototypes. With ``cache`` the result is
    kept in ``.cache/prototypes/`` (``paths.CACHE``) under a hash of
    everything it depends on: the training data, the settings, the seed and
    the source of the modules and the versions of the libraries that compute
    it; a changed input is a new key, so the cache can only ever return what
    a fresh computation would. The thread count is not in the key because it
    changes nothing: k-means runs on one thread (:meth:`Prototypes.fit`).
    The cache keeps the :data:`CACHE_ENTRIES` most recently used entries.
    """
    s = SETTINGS[dataset.name] if setting is None else setting
    protos = Prototypes(s.n_prototypes if n_prototypes is None else n_prototypes,
                        lam=s.lam if lam is None else lam,
                        window=s.window if window is None else window,
                        rng=np.random.default_rng(s.seed if seed is None else seed), n_init=n_init)
    if not cache:
        return protos.fit([protos.augment(seq.C) for seq in dataset.train])
    import hashlib
    import json
    import platform

    import numpy
    import scipy
    import sklearn

    from . import _io, configuration, paths, prototypes
    h = hashlib.sha256()
    for seq in dataset.train:
        h.update(np.ascontiguousarray(seq.C, dtype=float).tobytes())
    # The kernels' settings too (tools/portability.py imitates other machines with them): the result does
    # not depend on them (``make portability``), but the cache promises only what was computed.
    kernels = [os.environ.get(k, "") for k in ("OPENBLAS_CORETYPE", "NPY_DISABLE_CPU_FEATURES", "NUMBA_CPU_NAME",
                                                "OPENCV_CPU_DISABLE", "GLIBC_TUNABLES")]
    h.update(repr((protos.n_prototypes, protos.lam, protos.window, s.seed if seed is None else seed, n_init,
                   numpy.__version__, scipy.__version__, sklearn.__version__, platform.machine(), kernels)).encode())
    for module in (prototypes, configuration):
        h.update(Path(module.__file__).read_bytes())
    path = paths.CACHE / "prototypes" / f"{h.hexdigest()[:32]}.json"
    try:
        found = Prototypes.from_dict(json.loads(path.read_text()))
    except (OSError, ValueError, KeyError):
        pass  # missing (or pruned by another process meanwhile), or damaged: computed and written anew
    else:
        try:
            os.utime(path)  # recently used
        except FileNotFoundError:
            pass
        return found
    protos.fit([protos.augment(seq.C) for seq in dataset.train])
    _io.write_json(path, protos.to_dict())
    _prune_cache(path.parent, CACHE_ENTRIES)
    return protos


def _prune_cache(folder, keep):
    """Remove all but the ``keep`` most recently used entries (several processes may prune at once)."""
    entries = []
    for entry in folder.glob("*.json"):
        if entry.name.startswith("."):  # another process's entry, still being written (vlmm._io)
            continue
        try:
            entries.append((entry.stat().st_mtime, entry))
        except FileNotFoundError:
            continue
    for _, entry in sorted(entries, reverse=True)[keep:]:
        entry.unlink(missing_ok=True)


def token_sequences(protos, sequences):
    """Prototype sequences with repeats removed (equation 3), one per sequence."""
    return [collapse_repeats(protos.assign(protos.augment(seq.C)))[0] for seq in sequences]


def choose_window(dataset, windows, setting=None, limit=0.03):
    """The derivative window by our rule, on training data only: the smallest with under 3% flicker.

    Returns a table of (window, training tokens, flicker) for every window
    and the chosen one (:func:`vlmm.tuning.smallest_window`, one k-means
    restart per window: the rule compares windows, so each gets the same
    cheap treatment).
    """
    from .tuning import smallest_window
    s = SETTINGS[dataset.name] if setting is None else setting
    return smallest_window(dataset.train, windows, s.n_prototypes, s.lam, rng=s.seed, limit=limit, stop=False)


def derivative_share(protos, sequences):
    """The share of the augmented space's variance that is λĊ (equation 2), over training frames.

    Equal λ does not mean equal weight: how much the derivative counts in the
    Euclidean distance depends on the units of C and the frame rate.
    """
    F = np.vstack([protos.augment(seq.C) for seq in sequences])
    var = F.var(axis=0)
    d = F.shape[1] // 2
    return float(var[d:].sum() / var.sum())


def flicker(tokens):
    """Fraction of tokens that return at once to the token before last (a→b→a)."""
    hits = sum(int(np.sum(t[2:] == t[:-2])) for t in tokens)
    return hits / sum(max(len(t) - 2, 0) for t in tokens)

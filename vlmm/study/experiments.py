"""The steps the study's notebooks share, on the settings of :mod:`vlmm.study.paper`.

Every notebook makes the same prototypes and token sequences from the same
data with the same settings (:data:`vlmm.study.paper.SETTINGS`), through
:func:`prototypes_for` (cached) and :func:`token_sequences`.
"""
import os
from pathlib import Path

import numpy as np

from ..prototypes import Prototypes, smallest_window
from .paper import SETTINGS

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
        return protos.fit(dataset.train)
    import hashlib
    import json
    import platform

    import numpy
    import scipy
    import sklearn

    from .. import _io, configuration, prototypes
    from . import paths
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
    protos.fit(dataset.train)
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
    return [protos.tokens(seq) for seq in sequences]


def choose_window(dataset, windows, setting=None, limit=0.03):
    """The derivative window by our rule, on training data only: the smallest with under 3% flicker.

    Returns a table of (window, training tokens, flicker) for every window
    and the chosen one (:func:`vlmm.prototypes.smallest_window`, one k-means
    restart per window: the rule compares windows, so each gets the same
    cheap treatment).
    """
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



# ------------------------------------------- the markers before their occlusion gaps (notebook 14)
def marker_ground_truth(split="test"):
    """The synthetic marker sequences as captured before their occlusion gaps, as C.

    The capture is regenerated with the seeds :func:`vlmm.study.data.datasets.load`
    uses, with no gaps drawn (they are drawn last, so the motion and noise are
    the same), and normalised as acquisition does (:func:`vlmm.study.data.markers.acquire`).

    Parameters
    ----------
    split : {"test", "train"}

    Returns
    -------
    list of ndarray, shape (n_frames, 39)
    """
    from .data import datasets, markers
    if split not in ("train", "test"):
        raise ValueError(f"split must be 'train' or 'test', got {split!r}")
    return [markers.acquire(rec) for rec in _marker_captures(split, datasets.PARAMS["markers"], gaps=False)]


def _marker_captures(split, p, gaps=True):
    """The raw captures behind ``datasets.load("markers")`` (the seeds of its generator)."""
    from .data import markers
    seeds = np.random.SeedSequence(p["seed"]).spawn(p["n_train"] + p["n_test"])
    seeds = seeds[:p["n_train"]] if split == "train" else seeds[p["n_train"]:]
    return [markers.capture(np.random.default_rng(s), noise_mm=p["noise_mm"], gap_rate=p["gap_rate"] if gaps else 0.0,
                            gap_frames=tuple(p["gap_frames"]), variability=p["variability"]) for s in seeds]


def marker_columns(names):
    """The columns of C holding the named markers (:data:`vlmm.study.data.markers.MARKERS`), x, y, z each."""
    from .data.markers import MARKERS
    if isinstance(names, str):
        names = [names]
    unknown = [n for n in names if n not in MARKERS]
    if unknown:
        raise ValueError(f"unknown markers {unknown}; the markers are {MARKERS}")
    return np.array([3 * MARKERS.index(n) + k for n in names for k in range(3)])


# ------------------------------------------- the real recordings' settings (notebooks 09-11)
#: Where notebook 09 writes the settings it chose on each recording's training part, every bit (Python's
#: shortest round-trip repr of each float), for notebooks 10 and 11 to fit the same models from.
REAL_SETTINGS = "fig14_settings.csv"
#: The prediction horizon in frames: 1 s of gait (about one stride) and 3 s of acting (the paper's horizon for its
#: markers), for choosing the settings (notebook 09) and for the prediction error (notebook 10).
REAL_HORIZON = {"gait": 100, "acting": 90}
_REAL_COLUMNS = ("dataset", "window", "n_prototypes", "lam", "max_memory", "key_speed", "key_merge")


def save_real_settings(settings, folder=None):
    """Write notebook 09's chosen settings, one row per recording, so that they read back exactly.

    Parameters
    ----------
    settings : dict of str to dict
        Per recording: ``window`` (int or None), ``n_prototypes``, ``lam``, ``max_memory`` (N by E_T),
        ``key_speed`` and ``key_merge``.
    folder : path, optional
        Default :data:`vlmm.study.paths.FIGURES`.
    """
    import pandas as pd

    from .. import _io
    from .paths import FIGURES
    missing = {name: sorted(set(_REAL_COLUMNS[1:]) - set(s)) for name, s in settings.items()}
    missing = {name: m for name, m in missing.items() if m}
    if missing:
        raise ValueError(f"settings lack {missing}")
    frame = pd.DataFrame([dict(dataset=name, **{k: s[k] for k in _REAL_COLUMNS[1:]}) for name, s in settings.items()],
                         columns=list(_REAL_COLUMNS))
    frame["window"] = frame["window"].astype("Int64")           # an int, or empty for the central difference
    path = Path(FIGURES if folder is None else folder) / REAL_SETTINGS
    _io.write_csv(path, frame, float_format=None)               # repr: every bit, read back exactly
    return path


def real_settings(folder=None):
    """The settings notebook 09 chose, as :func:`save_real_settings` wrote them (default: the committed file).

    Returns
    -------
    dict of str to dict
        Per recording: ``window`` (int or None), ``n_prototypes`` and ``max_memory`` (int), ``lam``,
        ``key_speed`` and ``key_merge`` (float), bit for bit what was chosen.
    """
    import pandas as pd

    from .paths import COMMITTED_FIGURES
    path = Path(COMMITTED_FIGURES if folder is None else folder) / REAL_SETTINGS
    if not path.exists():
        raise ValueError(f"{path} does not exist: notebook 09 writes it (make figures)")
    # As text, then Python's float() (correctly rounded), so that every float is the one written.
    frame = pd.read_csv(path, dtype=str, keep_default_na=False)
    if tuple(frame.columns) != _REAL_COLUMNS:
        raise ValueError(f"{path} has columns {list(frame.columns)}, expected {list(_REAL_COLUMNS)}")
    out = {}
    for r in frame.itertuples(index=False):
        out[r.dataset] = dict(window=int(r.window) if r.window else None, n_prototypes=int(r.n_prototypes),
                              lam=float(r.lam), max_memory=int(r.max_memory), key_speed=float(r.key_speed),
                              key_merge=float(r.key_merge))
    return out


def real_models(train, setting, logloss_max_memory, logloss_epsilon):
    """The models notebook 09 fits on a recording's training part with its chosen settings.

    The prototype VLMM with N by E_T (k-means with two restarts), the first-order model and the prototype VLMM
    with N by its own held-out log-loss on its prototypes, and, when ``setting`` has ``key_speed`` and
    ``key_merge``, the structured model on the same prototypes with M_k's N by cross-validation.

    Returns
    -------
    dict of str to fitted model
        ``"first-order"``, ``"prototype VLMM N=<N>"``, ``"prototype VLMM N=<N> (log-loss)"`` and
        ``"structured"``, in that order.
    """
    from ..behaviour import PrototypeVLMM
    from ..structured import StructuredModel
    s = {k: setting[k] for k in ("window", "n_prototypes", "lam")}
    vlmm = PrototypeVLMM(max_memory=setting["max_memory"], rng=0, n_init=2, **s).fit(train)
    by_loss = PrototypeVLMM(prototypes=vlmm.prototypes_, max_memory=logloss_max_memory,
                            epsilon=logloss_epsilon).fit(train)
    models = {"first-order": PrototypeVLMM(prototypes=vlmm.prototypes_, max_memory=1, epsilon=0.0).fit(train),
              f"prototype VLMM N={setting['max_memory']}": vlmm,
              f"prototype VLMM N={by_loss.max_memory_} (log-loss)": by_loss}
    if "key_speed" in setting and "key_merge" in setting:
        models["structured"] = StructuredModel(prototypes=vlmm.prototypes_, max_memory="auto",
                                               key_speed=setting["key_speed"],
                                               key_merge=setting["key_merge"]).fit(train)
    return models

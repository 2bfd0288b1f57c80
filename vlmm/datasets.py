"""The two synthetic data sets, generated, checked and loaded (Section 2.1).

>>> from vlmm import datasets
>>> ds = datasets.load("silhouette")                  # doctest: +SKIP
>>> ds.train[0].C.shape, ds.train[0].fps              # doctest: +SKIP
((1000, 64), 25)

Files live in ``synthetic_data/`` (or ``$VLMM_DATA``) with a ``manifest.json``
recording each file's sha256 and the generator parameters that made it,
including a hash of the generator's source code. :func:`load` regenerates a
missing file, and a corrupted or stale one (checksum or parameters differ)
after saying so. ``python -m vlmm.datasets --regenerate`` (``make data``)
regenerates everything; doing it twice gives byte-identical files.
"""
import argparse
import hashlib
import json
import sys
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import _io, paths, tracking
from .synthetic import markers as mk
from .synthetic import silhouette as sil

NAMES = ("silhouette", "markers")
MANIFEST = "manifest.json"
FORMAT = "vlmm-synthetic-data"
VERSION = 1

# The routines as (movement, repetitions) blocks, and the silhouette's scale.
ROUTINES = {
    "silhouette": {"train": [("A", 4), ("S", 4), ("B", 4), ("S", 4)],
                   "test": [("A", 3), ("S", 3), ("B", 3), ("S", 3)]},
    "markers": {"train": [("E1", 2), ("E2", 1), ("S", 2), ("E2", 1), ("E3", 1), ("S", 2), ("E3", 1)],
                "test": [("E1", 2), ("E2", 1), ("S", 2), ("E2", 1), ("E3", 1), ("S", 2), ("E3", 1)]},
}
SILHOUETTE_SCALE = 256.0  # pixels mapped onto [0, 1]: the figure is within 128 px of its centre
PARAMS = {
    "silhouette": dict(seed=2001, train_repeats=4, test_repeats=3, train_frames=1000,
                       fps=sil.FPS, n_control=32, scale=SILHOUETTE_SCALE, example_frames=[40, 300, 570, 330]),
    "markers": dict(seed=1997, n_train=8, n_test=2, fps=mk.FPS, scale=mk.SCALE, noise_mm=3.0,
                    gap_rate=0.08, gap_frames=[3, 15]),
}
SOURCES = {
    "silhouette": ["synthetic/routine.py", "synthetic/silhouette.py", "tracking.py"],
    "markers": ["synthetic/routine.py", "synthetic/markers.py"],
}


class DataRegeneratedWarning(UserWarning):
    """A data file was missing, corrupted or stale and has been regenerated."""


@dataclass
class Sequence:
    """One recorded routine.

    Attributes
    ----------
    C : ndarray, shape (n_frames, d)
        Configuration vectors, every value in [0, 1] (equation 4); stored as
        float32 (7 significant digits, far below the tracking noise).
    labels : ndarray of str, shape (n_frames,)
        The movement performed at each frame.
    rep : ndarray of int, shape (n_frames,)
        Which repetition of that movement (0-based, within its block).
    fps : int
        Frames per second.
    extra : dict
        Data-set specific arrays (tracked control points in pixels, which
        marker values were occluded, ...).
    """
    C: np.ndarray
    labels: np.ndarray
    rep: np.ndarray
    fps: int
    extra: dict = field(default_factory=dict)

    def __len__(self):
        return self.C.shape[0]

    @property
    def seconds(self):
        return len(self) / self.fps


@dataclass
class Dataset:
    """A data set: training and test sequences plus what made them."""
    name: str
    train: list
    test: list
    fps: int
    scale: float
    routine: dict
    params: dict
    extra: dict = field(default_factory=dict)

    @property
    def dim(self):
        return self.train[0].C.shape[1]


# ------------------------------------------------------------------ generation
def _source_hash(name):
    h = hashlib.sha256()
    for rel in SOURCES[name]:
        h.update((Path(__file__).parent / rel).read_bytes())
    return h.hexdigest()[:16]


def _generator(name):
    return dict(PARAMS[name], code=_source_hash(name))


def _generate_silhouette(p):
    train_seed, test_seed = np.random.SeedSequence(p["seed"]).spawn(2)
    arrays, extra_files = {}, {}
    for split, seed, repeats, frames in (("train", train_seed, p["train_repeats"], p["train_frames"]),
                                         ("test", test_seed, p["test_repeats"], None)):
        video = sil.make_video(repeats, np.random.default_rng(seed), total_frames=frames)
        control, reference = tracking.track(video["frames"], video["background"], p["n_control"])
        key = f"{split}0"
        arrays[f"{key}_C"] = tracking.to_configuration(control, p["scale"]).astype(np.float32)
        arrays[f"{key}_labels"] = video["labels"].astype("U2")
        arrays[f"{key}_rep"] = video["rep"]
        arrays[f"{key}_control"] = control.astype(np.float32)
        arrays[f"{key}_reference"] = reference.astype(np.float32)
        if split == "train":
            idx = np.array(p["example_frames"])
            arrays["example_index"] = idx
            arrays["example_frames"] = video["frames"][idx]
            arrays["background"] = video["background"]
            extra_files["silhouette_preview.gif"] = _preview_gif(video["frames"])
    return arrays, extra_files


def _preview_gif(frames, every=2, seconds=12, size=96):
    """The first ``seconds`` of the rendered video, as a small GIF (what the tracker saw)."""
    import cv2
    from PIL import Image

    n = min(frames.shape[0], seconds * sil.FPS)
    small = [Image.fromarray(cv2.resize(f, (size, size), interpolation=cv2.INTER_AREA))
             for f in frames[:n:every]]
    buf = __import__("io").BytesIO()
    small[0].save(buf, format="GIF", save_all=True, append_images=small[1:],
                  duration=int(1000 * every / sil.FPS), loop=0, optimize=False)
    return buf.getvalue()


def _generate_markers(p):
    seeds = np.random.SeedSequence(p["seed"]).spawn(p["n_train"] + p["n_test"])
    arrays = {}
    for k, seed in enumerate(seeds):
        split, i = ("train", k) if k < p["n_train"] else ("test", k - p["n_train"])
        rec = mk.capture(np.random.default_rng(seed), noise_mm=p["noise_mm"], gap_rate=p["gap_rate"],
                         gap_frames=tuple(p["gap_frames"]))
        key = f"{split}{i}"
        arrays[f"{key}_C"] = mk.acquire(rec).astype(np.float32)
        arrays[f"{key}_labels"] = rec["labels"].astype("U2")
        arrays[f"{key}_rep"] = rec["rep"]
        arrays[f"{key}_occluded"] = rec["occluded"]
    return arrays, {}


_GENERATORS = {"silhouette": _generate_silhouette, "markers": _generate_markers}


def _read_manifest(folder):
    path = folder / MANIFEST
    if not path.exists():
        return {"format": FORMAT, "version": VERSION, "datasets": {}, "files": {}}
    try:
        manifest = json.loads(path.read_text())
        if manifest.get("format") != FORMAT:
            raise ValueError("not a manifest")
        return manifest
    except (json.JSONDecodeError, ValueError):
        return {"format": FORMAT, "version": VERSION, "datasets": {}, "files": {}}


def generate(name, folder=None):
    """Generate one data set into ``folder`` (default ``synthetic_data/``) and record it.

    Returns the path of the data file.
    """
    if name not in NAMES:
        raise ValueError(f"name must be one of {NAMES}, got {name!r}")
    folder = Path(paths.DATA if folder is None else folder)
    gen = _generator(name)
    arrays, extra_files = _GENERATORS[name](PARAMS[name])
    path = folder / f"{name}.npz"
    _io.write_npz(path, arrays)
    for fname, data in extra_files.items():
        _io.write_bytes(folder / fname, data)
    manifest = _read_manifest(folder)
    manifest["datasets"][name] = {"file": path.name, "sha256": _io.sha256(path), "generator": gen}
    for fname in extra_files:
        manifest["files"][fname] = {"sha256": _io.sha256(folder / fname), "dataset": name}
    _io.write_json(folder / MANIFEST, manifest)
    return path


def status(name, folder=None):
    """Why ``name`` needs regenerating ('missing', 'corrupted', 'stale'), or None."""
    folder = Path(paths.DATA if folder is None else folder)
    entry = _read_manifest(folder)["datasets"].get(name)
    path = folder / f"{name}.npz"
    if entry is None or not path.exists():
        return "missing"
    if _io.sha256(path) != entry["sha256"]:
        return "corrupted"
    if entry["generator"] != _generator(name):
        return "stale"
    return None


def load(name, folder=None, regenerate=True):
    """Load a synthetic data set, regenerating it first if needed.

    Parameters
    ----------
    name : {"silhouette", "markers"}
    folder : path, optional
        Where the files are (default ``synthetic_data/`` or ``$VLMM_DATA``).
    regenerate : bool
        Regenerate a missing, corrupted or stale file (with a
        :class:`DataRegeneratedWarning` saying why); if False, raise instead.

    Returns
    -------
    Dataset
    """
    if name not in NAMES:
        raise ValueError(f"name must be one of {NAMES}, got {name!r}")
    folder = Path(paths.DATA if folder is None else folder)
    why = status(name, folder)
    if why is not None:
        if not regenerate:
            raise ValueError(f"{folder / (name + '.npz')} is {why}; run `make data`")
        warnings.warn(f"{folder / (name + '.npz')} is {why}: regenerating it "
                      f"(seed {PARAMS[name]['seed']})", DataRegeneratedWarning, stacklevel=2)
        generate(name, folder)
    p = PARAMS[name]
    with np.load(folder / f"{name}.npz", allow_pickle=False) as z:
        data = {k: z[k] for k in z.files}
    splits = {"train": [], "test": []}
    for split in splits:
        i = 0
        while f"{split}{i}_C" in data:
            key = f"{split}{i}"
            extra = {k[len(key) + 1:]: v for k, v in data.items()
                     if k.startswith(key + "_") and k[len(key) + 1:] not in ("C", "labels", "rep")}
            splits[split].append(Sequence(C=data[f"{key}_C"].astype(float), labels=data[f"{key}_labels"],
                                          rep=data[f"{key}_rep"], fps=p["fps"], extra=extra))
            i += 1
    extra = {k: v for k, v in data.items() if not k.startswith(("train", "test"))}
    return Dataset(name=name, train=splits["train"], test=splits["test"], fps=p["fps"],
                   scale=p["scale"], routine=ROUTINES[name], params=p, extra=extra)


# ------------------------------------------------------------------- checks
def blocks_of(labels, rep):
    """The routine a sequence performs: [(movement, repetitions), ...] in order."""
    labels, rep = np.asarray(labels), np.asarray(rep)
    change = np.flatnonzero(labels[1:] != labels[:-1]) + 1
    starts = np.concatenate([[0], change])
    ends = np.concatenate([change, [labels.size]])
    return [(str(labels[s]), int(np.unique(rep[s:e]).size)) for s, e in zip(starts, ends)]


def nearest_labels(C, sequences):
    """The movement label of the nearest training frame (Euclidean in C) of each frame.

    Labels generated behaviour with what it looks like, so the order of
    movements in synthetic sequences can be measured.
    """
    from scipy.spatial import cKDTree
    ref = np.vstack([s.C for s in sequences])
    labels = np.concatenate([s.labels for s in sequences])
    return labels[cKDTree(ref).query(np.asarray(C, float))[1]]


def jump_ratio(C):
    """99th percentile over median of ||C_t - C_{t-1}||: large if the contour slips."""
    steps = np.linalg.norm(np.diff(np.asarray(C), axis=0), axis=1)
    return float(np.percentile(steps, 99) / np.median(steps))


def main(argv=None):
    parser = argparse.ArgumentParser(description="Generate the synthetic data sets.")
    parser.add_argument("--regenerate", action="store_true", help="regenerate even if up to date")
    parser.add_argument("names", nargs="*", default=list(NAMES))
    args = parser.parse_args(argv)
    for name in args.names:
        if not args.regenerate and status(name) is None:
            print(f"{name}: up to date")
            continue
        t0 = time.perf_counter()
        path = generate(name)
        print(f"{name}: wrote {path} ({path.stat().st_size / 1e6:.2f} MB) "
              f"in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())

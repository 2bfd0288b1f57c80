"""One interface for both behaviour models: every test here runs on each of them; and the layering."""
import ast
import json
from pathlib import Path

import numpy as np
import pytest

import toy_behaviour as toy
from vlmm import NotFittedError, PrototypeVLMM, StructuredModel, predictor_error

MODELS = {
    "prototype": lambda **kw: PrototypeVLMM(max_memory=3, epsilon=1e-4, **kw),
    "structured": lambda **kw: StructuredModel(max_memory=2, epsilon=1e-4, **kw),
}
TRAIN = [toy.routine(toy.TRAIN), toy.routine("ba")]
TEST = toy.routine("ab")


@pytest.fixture(scope="module", params=sorted(MODELS))
def kind(request):
    return request.param


@pytest.fixture(scope="module")
def fitted(kind):
    """Both models learn their own prototypes (k-means) from the toy routine."""
    return MODELS[kind](n_prototypes=25, lam=toy.LAM, rng=3).fit(TRAIN)


def test_fit_returns_self_and_sets_underscored_attributes(kind):
    model = MODELS[kind](n_prototypes=25, lam=toy.LAM, rng=3)
    assert not [k for k in vars(model) if k.endswith("_")]
    assert model.fit(TRAIN) is model
    learned = {k for k in vars(model) if k.endswith("_") and not k.startswith("_")}
    assert "prototypes_" in learned
    assert {"vlmm_"} <= learned if kind == "prototype" else {
        "keys_", "key_prototypes_", "key_of_", "atomic_behaviours_", "key_model_"} <= learned


def test_refitting_gives_the_same_model(kind, fitted):
    again = MODELS[kind](n_prototypes=25, lam=toy.LAM, rng=3).fit(TRAIN)
    assert again.to_dict() == fitted.to_dict()
    fitted_twice = MODELS[kind](n_prototypes=25, lam=toy.LAM, rng=np.random.default_rng(3))
    assert fitted_twice.fit(TRAIN).to_dict() == fitted_twice.fit(TRAIN).to_dict()


def test_shapes_and_seeds(fitted):
    d = 2
    C = fitted.generate(200, rng=0, mode="stochastic")
    assert C.shape == (200, d) and np.isfinite(C).all()
    np.testing.assert_array_equal(C, fitted.generate(200, rng=0))
    np.testing.assert_array_equal(fitted.generate(150, mode="ml", rng=1), fitted.generate(150, mode="ml", rng=2))
    fut = fitted.predict(TEST[:80], horizon=20, n_samples=8, rng=0)
    assert fut.shape == (8, 20, d) and np.isfinite(fut).all()
    np.testing.assert_array_equal(fut, fitted.predict(TEST[:80], horizon=20, n_samples=8, rng=0))
    ml = fitted.extrapolate(TEST[:80], horizon=20)
    assert ml.shape == (20, d)
    np.testing.assert_array_equal(ml, fitted.predict(TEST[:80], horizon=20, n_samples=3, mode="ml")[1])
    err = predictor_error(fitted, [TEST], horizon=20, n_samples=8, rng=0)
    assert err.mean.shape == (20,) and np.isfinite(err.mean).all() and (err.count > 0).all()
    # Predictions are good on the toy: within a few prototype spacings a second ahead.
    assert err.mean[-1] < 5 * toy.STEP


def test_save_load_round_trip(fitted, tmp_path):
    path = tmp_path / "model.json"
    fitted.save(path)
    loaded = type(fitted).load(path)
    assert loaded.to_dict() == fitted.to_dict()
    np.testing.assert_array_equal(loaded.generate(100, rng=4), fitted.generate(100, rng=4))
    np.testing.assert_array_equal(loaded.predict(TEST[:90], 15, 5, rng=2), fitted.predict(TEST[:90], 15, 5, rng=2))


def test_load_refuses_malformed_files(fitted, tmp_path):
    path = tmp_path / "model.json"
    fitted.save(path)
    text = path.read_text()
    path.write_text(text[: len(text) // 2])
    with pytest.raises(ValueError, match="truncated or not JSON"):
        type(fitted).load(path)
    other = StructuredModel if isinstance(fitted, PrototypeVLMM) else PrototypeVLMM
    path.write_text(text)
    with pytest.raises(ValueError, match="load it with that class"):
        other.load(path)
    for change, match in [(lambda d: d.update(version=9), "version"),
                          (lambda d: d.update(format="x"), "format"),
                          (lambda d: d["prototypes"].update(vectors=[[0.1, 0.2, 0.3]]), "2 d"),
                          (lambda d: d.pop("fitted"), "fitted")]:
        bad = json.loads(text)
        change(bad)
        path.write_text(json.dumps(bad))
        with pytest.raises(ValueError, match=match):
            type(fitted).load(path)


def test_use_before_fit(kind):
    model = MODELS[kind](n_prototypes=25, lam=toy.LAM)
    for call in (lambda: model.generate(10), lambda: model.predict(TEST, 5), lambda: model.extrapolate(TEST, 5),
                 lambda: model.save("never.json"), lambda: predictor_error(model, TEST, horizon=5),
                 lambda: model.continuations(TEST, 5)):
        with pytest.raises(NotFittedError, match="fit"):
            call()
    assert issubclass(NotFittedError, ValueError) and issubclass(NotFittedError, AttributeError)


def test_bad_input(fitted):
    history = TEST[:80]
    for call, exc, match in [
        (lambda: fitted.generate(50, mode="greedy"), ValueError, "mode"),
        (lambda: fitted.predict(history, 5, mode="greedy"), ValueError, "mode"),
        (lambda: predictor_error(fitted, TEST, horizon=5, mode="greedy"), ValueError, "mode"),
        (lambda: fitted.predict(np.hstack([history, history]), 5), ValueError, "dimensions"),
        (lambda: fitted.predict(np.where(np.arange(80)[:, None] == 3, np.nan, history), 5), ValueError, "NaN"),
        (lambda: fitted.predict(history, 0), ValueError, "horizon"),
        (lambda: fitted.extrapolate(history[:2], 5), ValueError, "derivative window"),
        (lambda: fitted.predict(history[:, 0], 5), ValueError, "2-D"),
        (lambda: fitted.generate(0), ValueError, "n_frames"),
        (lambda: fitted.generate(10, rng="seed"), TypeError, "rng"),
        (lambda: fitted.continuations(history, 5, frames=[0]), ValueError, "derivative window"),
        (lambda: predictor_error(fitted, "x", horizon=5), TypeError, "sequences"),
        (lambda: predictor_error(fitted, [], horizon=5), ValueError, "empty"),
        (lambda: type(fitted)(n_prototypes=25, lam=toy.LAM, rng="x").fit(TEST), TypeError, "rng"),
        (lambda: type(fitted)(n_prototypes=25, lam=-1).fit(TEST), ValueError, "lam"),
        (lambda: type(fitted)(n_prototypes=25, lam=toy.LAM, window=4).fit(TEST), ValueError, "odd"),
        (lambda: type(fitted)(n_prototypes=25, lam=toy.LAM).fit([TEST, TEST[:, :1]]), ValueError, "dimension"),
    ]:
        with pytest.raises(exc, match=match):
            call()


# ------------------------------------------------------------ issue 9's snippet
# The example the interface was designed from, as written in issue 9 (``path``
# is the one name it leaves to the reader).
SNIPPET = """
from vlmm import PrototypeVLMM, StructuredModel, predictor_error
from vlmm.study import datasets, paper

d = datasets.load("silhouette")
train = [s.C for s in d.train]                      # list of (n_frames, d) arrays; Sequence objects are accepted too
m1 = PrototypeVLMM(n_prototypes=71, lam=10, max_memory=5, epsilon=1e-4, rng=0).fit(train)
m2 = StructuredModel(n_prototypes=71, lam=10, max_memory=6, epsilon=1e-4, rng=0).fit(train)
protos = m1.prototypes_                             # fitted Prototypes; either model also accepts prototypes=protos instead of n_prototypes/lam
for m in (m1, m2):
    C = m.generate(200, rng=0, mode="stochastic")   # (200, d) configuration vectors at the data frame rate; mode="ml" too
    fut = m.predict(d.test[0].C[:300], horizon=20, n_samples=8, rng=0)   # (8, 20, d): futures after the last given frame
    ml = m.extrapolate(d.test[0].C[:300], horizon=20)                     # (20, d): the maximum-likelihood future
    err = predictor_error(m, d.test, horizon=20, n_samples=8, rng=0)      # PredictionError, same for both models
    m.save(path); type(m).load(path)                                      # versioned JSON (+ arrays), refuses malformed files
"""  # noqa: E501  (verbatim)


# As written it loads the silhouettes; on the markers (a second run took 9-11 s of k-means) it would check
# nothing more: the calls are the same, and test_default_window_* check the window rule on both data sets.
@pytest.mark.parametrize("name", ["silhouette"])
def test_issue_9_snippet_runs_as_written(name, tmp_path):
    from vlmm import PredictionError
    from vlmm.behaviour import FLICKER_LIMIT

    scope = {"path": tmp_path / "model.json"}
    exec(SNIPPET.replace('"silhouette"', repr(name)), scope)
    d, m1, m2 = scope["d"], scope["m1"], scope["m2"]
    assert type(m2).load(scope["path"]).to_dict() == m2.to_dict()   # the last model the loop saved
    assert scope["C"].shape == (200, d.dim) and scope["fut"].shape == (8, 20, d.dim)
    assert scope["ml"].shape == (20, d.dim) and isinstance(scope["err"], PredictionError)
    assert scope["protos"] is m1.prototypes_
    # The default derivative window is chosen by the replication's flicker rule, not the noisy central difference.
    tried = m1.window_selection_
    assert m1.window_ == tried["window"].iloc[-1] and tried["flicker"].iloc[-1] < FLICKER_LIMIT
    assert (tried["flicker"].iloc[:-1] >= FLICKER_LIMIT).all()
    assert m2.window_ == m1.window_                      # both models default to the same rule


def test_default_window_is_the_replications():
    """The replication's derivative windows are the rule's choice (``window="auto"``) on the first release's data.

    With the paper's settings and the data set's seed, ``window="auto"`` on the first release's performer
    (variability 1, regenerated in memory) makes exactly the prototypes the same settings make there. The
    windows are kept for the calibrated data (paper.SETTINGS says why). The markers' rule alone is checked
    below (their model fit costs 8 s: six trial windows, then five k-means restarts).
    """
    from vlmm.study import datasets, experiments, paper
    name = "silhouette"
    ds = datasets.synthesise(name, datasets.PARAMS[name]["seed"], datasets.STRESS_VARIABILITY)
    s = paper.SETTINGS[name]
    model = PrototypeVLMM(n_prototypes=s.n_prototypes, lam=s.lam, rng=s.seed, max_memory=1)
    assert model.window == "auto"
    model.fit(ds.train)
    assert model.window_ == s.window
    np.testing.assert_array_equal(model.prototypes_.vectors_, experiments.prototypes_for(ds).vectors_)
    # "auto" stays the setting, so a saved model reloads to the same settings.
    assert model.settings()["window"] == "auto" and PrototypeVLMM.from_dict(model.to_dict()).window_ == s.window


def test_default_window_rule_gives_the_markers_window():
    """The flicker rule as ``window="auto"`` applies it (the model's seed, every window that fits) picks the
    replication's window on the first release's markers."""
    from vlmm.behaviour import FLICKER_LIMIT, WINDOWS
    from vlmm.prototypes import smallest_window
    from vlmm.study import datasets, paper
    ds = datasets.synthesise("markers", datasets.PARAMS["markers"]["seed"], datasets.STRESS_VARIABILITY)
    s = paper.SETTINGS["markers"]
    table, window = smallest_window([q.C for q in ds.train], WINDOWS, s.n_prototypes, s.lam, rng=s.seed,
                                    limit=FLICKER_LIMIT)
    assert window == s.window and (table["flicker"].iloc[:-1] >= FLICKER_LIMIT).all()


def test_window_setting_is_checked():
    with pytest.raises(ValueError, match="window must be 'auto', None or an odd integer"):
        PrototypeVLMM(n_prototypes=5, lam=1, window="best").fit(TEST)
    with pytest.raises(ValueError, match="odd"):
        PrototypeVLMM(n_prototypes=5, lam=1, window=4).fit(TEST)
    assert PrototypeVLMM(n_prototypes=5, lam=1, window=None).window is None
    with pytest.raises(NotFittedError):
        PrototypeVLMM(n_prototypes=5, lam=1).window_


# ------------------------------------------------------------------- layering
def _module_names(tree, package):
    """The names a file binds to modules (``import a.b as m``, ``from . import m``)."""
    import importlib
    import inspect
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.asname or a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            source = importlib.util.resolve_name("." * node.level + (node.module or ""), package) \
                if node.level else node.module
            try:
                parent = importlib.import_module(source)
            except ImportError:
                continue
            names |= {a.asname or a.name for a in node.names
                      if inspect.ismodule(getattr(parent, a.name, None))}
    return names


def _private(name):
    return name.startswith("_") and not name.startswith("__")


@pytest.mark.parametrize("folder", ["vlmm", "tests", "tools", "bench"])
def test_no_module_reaches_into_another_modules_private_names(folder):
    """``from .x import _name`` and ``module._name`` are refused; private modules (``_io``, ``_checks``) are shared."""
    root = Path(__file__).resolve().parents[1]
    found = []
    for path in sorted((root / folder).rglob("*.py")):
        rel = path.relative_to(root)
        package = ".".join(rel.parent.parts) if folder == "vlmm" else ""
        tree = ast.parse(path.read_text(encoding="utf-8"))
        modules = _module_names(tree, package)
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                found += [f"{rel}:{node.lineno}: from {node.module} import {a.name}" for a in node.names
                          if _private(a.name) and a.asname not in modules and a.name not in modules]
            elif isinstance(node, ast.Attribute) and _private(node.attr) and isinstance(node.value, ast.Name) \
                    and node.value.id in modules:
                found.append(f"{rel}:{node.lineno}: {node.value.id}.{node.attr}")
    assert not found, "private names used from another module:\n" + "\n".join(found)

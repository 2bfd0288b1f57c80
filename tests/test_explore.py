"""The course's explorations (vlmm.study.plotting.explore) and the prototype cache they share with the notebooks."""
import os

import matplotlib
import matplotlib.pyplot as plt
import pytest

from vlmm.study import datasets, experiments, paper, paths
from vlmm.study.plotting import explore

matplotlib.use("Agg")


@pytest.fixture(autouse=True)
def no_figures_left():
    yield
    plt.close("all")


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setattr(paths, "CACHE", tmp_path)
    return tmp_path / "prototypes"


def entries(folder):
    return sorted(p.name for p in folder.glob("*.json")) if folder.exists() else []


def test_primer_takes_any_epsilon(capsys):
    explore.primer()
    on_grid = capsys.readouterr().out
    assert on_grid.startswith("N = 3, ε = 0.02, slip = 0.05:")
    # Off the slider's grid: fitted at that ε, and marked on the curve (one more point).
    explore.primer(epsilon=0.05)
    assert capsys.readouterr().out.startswith("N = 3, ε = 0.05, slip = 0.05:")
    curve = plt.gcf().axes[1].lines[0]
    assert len(curve.get_xdata()) == len(explore.EPSILONS) + 1


@pytest.mark.parametrize("kwargs,match", [(dict(epsilon=-1), "epsilon"), (dict(epsilon="auto"), "epsilon"),
                                          (dict(max_memory=-1), "max_memory"), (dict(slip=1.0), "slip")])
def test_primer_names_a_bad_argument(kwargs, match):
    with pytest.raises((TypeError, ValueError), match=match):
        explore.primer(**kwargs)


def test_a_slider_move_does_not_fill_the_cache(cache, capsys):
    ds = datasets.load("silhouette")
    explore.prototypes(ds, n_prototypes=30)
    explore.prototypes(ds, lam=3.0)
    assert entries(cache) == []
    assert capsys.readouterr().out.startswith("30 prototypes, λ = 10: ")
    explore.prototypes(ds)  # the data set's own setting, as the notebook stores it
    assert len(entries(cache)) == 1


def test_the_cache_keeps_the_most_recently_used(cache, monkeypatch):
    monkeypatch.setattr(experiments, "CACHE_ENTRIES", 2)
    ds = datasets.load("silhouette")
    first = experiments.prototypes_for(ds, n_prototypes=10, n_init=1)
    (only,) = entries(cache)
    experiments.prototypes_for(ds, n_prototypes=11, n_init=1)
    os.utime(cache / only, (0, 0))  # the first is now the least recently used ...
    again = experiments.prototypes_for(ds, n_prototypes=10, n_init=1)  # ... until this hit
    assert (cache / only).stat().st_mtime > 0 and (again.vectors_ == first.vectors_).all()
    experiments.prototypes_for(ds, n_prototypes=12, n_init=1)
    kept = entries(cache)
    assert len(kept) == 2 and only in kept  # 11 prototypes, used longest ago, is gone
    # A damaged entry is recomputed and replaced.
    (cache / only).write_text("{")
    assert (experiments.prototypes_for(ds, n_prototypes=10, n_init=1).vectors_ == first.vectors_).all()


def test_primer_draws_memory_lengths_when_the_automaton_is_too_big(capsys):
    explore.primer(epsilon=0.0, max_memory=5, slip=0.3)
    n_states = int(capsys.readouterr().out.split(": ")[1].split(" states")[0])
    left = plt.gcf().axes[0]
    assert n_states > 20 and left.get_xlabel() == "memory length"
    assert sum(p.get_height() for p in left.patches) == n_states          # one bar per memory length


def test_live_front_end_asks_the_kernel(monkeypatch):
    import builtins
    from types import SimpleNamespace
    assert explore.live_front_end() is False                               # plain Python: no get_ipython

    def shell(content):
        kernel = SimpleNamespace(get_parent=lambda: {"content": content})
        return lambda: SimpleNamespace(kernel=kernel)
    monkeypatch.setattr(builtins, "get_ipython", shell({"allow_stdin": True}), raising=False)
    assert explore.live_front_end() is True                                # JupyterLab, Notebook, VS Code
    monkeypatch.setattr(builtins, "get_ipython", shell({"allow_stdin": False}))
    assert explore.live_front_end() is False                               # nbconvert, nbval
    monkeypatch.setattr(builtins, "get_ipython", lambda: SimpleNamespace())
    assert explore.live_front_end() is False                               # a terminal IPython: no kernel


def test_sliders_print_one_line_where_no_one_looks(capsys):
    assert explore.primer_sliders() is None
    assert capsys.readouterr().out == ("Sliders for ε, N and the slip rate appear here when this notebook runs in "
                                       "Jupyter.\n")
    assert explore.prototypes_sliders(datasets.load("markers")) is None
    assert capsys.readouterr().out.startswith("Sliders for the number of prototypes and λ appear here")


def test_sliders_drive_the_exploration_in_a_live_notebook(monkeypatch, capsys):
    calls = []
    monkeypatch.setattr(explore, "live_front_end", lambda: True)
    monkeypatch.setattr(explore, "primer", lambda **kw: calls.append(kw))
    monkeypatch.setattr(explore, "prototypes", lambda dataset, n_prototypes, lam: calls.append(
        (dataset.name, n_prototypes, lam)))
    box = explore.primer_sliders()
    sliders = {w.description: w for w in box.children if hasattr(w, "description")}
    assert {k: w.value for k, w in sliders.items()} == {"ε": 0.02, "N": 3, "slip": 0.05}
    assert tuple(sliders["ε"].options) == explore.EPSILONS
    sliders["N"].value = 5                                                  # a move redraws with the new value
    assert calls == [dict(epsilon=0.02, max_memory=3, slip=0.05), dict(epsilon=0.02, max_memory=5, slip=0.05)]
    markers = datasets.load("markers")
    box = explore.prototypes_sliders(markers)
    sliders = {w.description: w for w in box.children if hasattr(w, "description")}
    s = paper.SETTINGS["markers"]
    assert sliders["λ"].options == tuple(sorted(set(explore.LAMBDAS) | {s.lam}))
    sliders["λ"].value = 3.0
    assert calls[2:] == [("markers", s.n_prototypes, s.lam), ("markers", s.n_prototypes, 3.0)]
    assert "interactive(" in capsys.readouterr().out                        # displayed

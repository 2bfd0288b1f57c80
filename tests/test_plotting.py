"""Figure helpers with logic of their own (the drawing itself is checked by the committed figures)."""
import numpy as np

from vlmm.study.plotting.figures import key_layout


def test_key_layout_puts_the_hub_in_the_centre_and_neighbours_side_by_side():
    # Key 2 is joined to every other key; 0-1 and 3-4 are joined to each other only.
    probs = np.zeros((5, 5))
    for k in (0, 1, 3, 4):
        probs[2, k] = probs[k, 2] = 0.5
    probs[0, 1] = probs[1, 0] = probs[3, 4] = probs[4, 3] = 0.5
    pos = key_layout(probs, radius=3.0)
    np.testing.assert_allclose(pos[2], 0.0)
    ring = [0, 1, 3, 4]
    np.testing.assert_allclose(np.linalg.norm(pos[ring], axis=1), 3.0)
    # Four keys round the circle: neighbours 90 degrees apart, so joined pairs are adjacent.
    side = 3.0 * np.sqrt(2)
    assert np.isclose(np.linalg.norm(pos[0] - pos[1]), side) and np.isclose(np.linalg.norm(pos[3] - pos[4]), side)


def test_key_layout_without_a_hub_is_a_circle():
    probs = np.roll(np.eye(4), 1, axis=1)            # a cycle 0 → 1 → 2 → 3 → 0
    pos = key_layout(probs, radius=2.0)
    np.testing.assert_allclose(np.linalg.norm(pos, axis=1), 2.0)


# ---- the house style: 200 dpi, Okabe-Ito, and series that differ without colour ----------------------------

import matplotlib  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402
from matplotlib.colors import to_hex  # noqa: E402
from PIL import Image  # noqa: E402

from vlmm import VLMM
from vlmm.study import plotting  # noqa: E402
from vlmm.study.data.sources import toy_routine  # noqa: E402
from vlmm.study.plotting import figures, measured, stick  # noqa: E402
from vlmm.prediction import PredictionError  # noqa: E402


@pytest.fixture
def styled():
    with matplotlib.rc_context():
        plotting.setup()
        yield
    plt.close("all")


def _style(line):
    """What tells a line apart besides its colour."""
    return (str(line.get_linestyle()), str(line.get_marker()))


def _series_lines(ax, skip=()):
    """The labelled lines of ax: plotted lines, and the data line of each error bar plot."""
    lines = [ln for ln in ax.get_lines() if not ln.get_label().startswith("_")]
    for c in ax.containers:
        if getattr(c, "lines", None) and c.lines[0] is not None:
            c.lines[0].set_label(c.get_label())
            lines.append(c.lines[0])
    return [ln for ln in lines if ln.get_label() not in skip]


def test_setup_saves_at_200_dpi_with_readable_text(styled, tmp_path):
    assert matplotlib.rcParams["savefig.dpi"] == figures.DPI == 200
    assert min(matplotlib.rcParams[k] for k in ("font.size", "axes.labelsize", "xtick.labelsize",
                                                "ytick.labelsize", "legend.fontsize")) >= 9
    fig, ax = plt.subplots(figsize=(2, 1))
    ax.plot([0, 1])
    with Image.open(plotting.save(fig, "a.png", folder=tmp_path)) as im:
        assert im.info["dpi"] == pytest.approx((200, 200), abs=0.5)


def test_the_default_cycle_is_okabe_ito_with_a_line_style_each(styled):
    cycle = matplotlib.rcParams["axes.prop_cycle"].by_key()
    assert [c.upper() for c in cycle["color"]] == [c.upper() for c in figures.OKABE_ITO.values()]
    assert figures.OKABE_ITO["orange"] == "#E69F00" and figures.OKABE_ITO["blue"] == "#0072B2"
    assert len({str(ls) for ls in cycle["linestyle"]}) == len(cycle["linestyle"])
    styles = figures.SERIES
    for key in ("color", "linestyle", "marker"):
        assert len({str(s[key]) for s in styles}) == len(styles)
    # A plot with no style given takes the next colour and line style.
    fig, ax = plt.subplots()
    a, b = ax.plot([0, 1]), ax.plot([1, 0])
    assert to_hex(a[0].get_color()) != to_hex(b[0].get_color()) and _style(a[0]) != _style(b[0])


def _error(n, scale):
    T = np.arange(1, n + 1)
    return PredictionError(T=T, mean=scale * T / n, mad=0.1 * np.ones(n), count=np.full(n, 5))


def test_prediction_error_lines_differ_by_line_style_and_marker(styled):
    fig, ax = plt.subplots()
    figures.prediction_error(ax, {"first-order": _error(30, 1.0), "N=5": _error(30, 0.8), "N=20": _error(30, 0.7)},
                             fps=25)
    lines = _series_lines(ax)
    assert len(lines) == 3
    assert len({ln.get_linestyle() for ln in lines}) == 3 and len({ln.get_marker() for ln in lines}) == 3
    assert {t.get_text() for t in ax.get_legend().get_texts()} == {"first-order", "N=5", "N=20"}


def test_measured_plots_tell_methods_apart_without_colour(styled):
    methods = ["VLMM", "spline", "linear"]
    gaps = pd.DataFrame([dict(method=m, gap_s=g, mean=1 + k + g, mad=0.1)
                         for k, m in enumerate(methods) for g in (0.2, 0.5, 1.0)])
    fig, axes = plt.subplots(2, 3)
    measured.gap_errors(axes[0, 0], gaps, methods)
    measured.gap_example(axes[0, 1], np.random.default_rng(0).normal(size=(200, 2)), 80, 30,
                         {m: np.full(30, k) for k, m in enumerate(methods)}, column=0, fps=25)
    measured.strike_predictions(axes[0, 2], np.arange(100), np.arange(100) % 20,
                                {m: (np.arange(100) + k) % 20 for k, m in enumerate(methods)}, fps=100)
    measured.error_by_lead(axes[1, 0], pd.DataFrame({m: np.arange(5) + k for k, m in enumerate(methods)}))
    for ax in axes.flat[:4]:
        lines = [ln for ln in _series_lines(ax, skip={"truth", "truth (labels)"}) if ln.get_label() in methods]
        assert len(lines) == 3, ax
        assert len({_style(ln) for ln in lines}) == 3, ax

    table = pd.DataFrame([dict(method=m, mode=mode, accuracy=0.5 + 0.1 * k, n=10)
                          for mode in ("offline", "online") for k, m in enumerate(methods)])
    measured.accuracy_bars(axes[1, 1], table, ["offline", "online"], methods)
    hatch = {c.get_label(): c.patches[0].get_hatch() for c in axes[1, 1].containers
             if not c.get_label().startswith("_")}
    assert set(hatch) == set(methods) and len(set(hatch.values())) == 3

    measured.label_rows(axes[1, 2], {"truth": np.array(list("AAAABBBBSSSS")),
                                     "VLMM": np.array(list("AAABBBBBSSS") + [""])}, fps=4)
    legend = axes[1, 2].get_legend()
    assert [t.get_text() for t in legend.get_texts()] == ["A", "B", "S"]
    assert len({h.get_hatch() for h in legend.legend_handles}) == 3


def test_contour_strip_names_its_movements_and_has_a_legend(styled):
    rng = np.random.default_rng(0)
    C = 0.5 + 0.2 * rng.normal(size=(40, 64))
    labels = np.array(["S"] * 10 + ["A"] * 14 + ["B"] * 16)
    fig, ax = plt.subplots()
    figures.contour_strip(ax, C, every=2, per_row=5, labels=labels)
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["A", "B", "S"]
    # 20 contours, 5 to a row: S S S S S | A A A A A | A A B B B | B B B B B. Every run of one movement,
    # and every row, starts with its name.
    assert [t.get_text() for t in ax.texts] == ["S", "A", "A", "B", "B"]


def test_gait_legs_differ_by_line_style(styled):
    from vlmm.study.data.datasets import GAIT_MARKERS
    X = np.random.default_rng(1).normal(size=(3, len(GAIT_MARKERS), 3))
    fig, ax = plt.subplots()
    stick.gait_strip(ax, X, every=1)
    by_colour = {}
    for ln in ax.get_lines():
        by_colour.setdefault(to_hex(ln.get_color()), set()).add(str(ln.get_linestyle()))
    assert by_colour[to_hex(stick.LEFT)] != by_colour[to_hex(stick.RIGHT)]


def test_automaton_labels_cover_no_node(styled):
    model = VLMM(max_memory=3, epsilon=0.02).fit(toy_routine(repeats=30, slip=0.0))
    fig, ax = plt.subplots(figsize=(6, 6))
    figures.draw_automaton(model, ax, names="ABCD")
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    to_px = ax.transData.transform
    nodes = [(to_px(c.center), to_px(c.center + np.array([c.radius, 0]))[0] - to_px(c.center)[0])
             for c in ax.patches if isinstance(c, plt.Circle)]
    labels = [t for t in ax.texts if t.get_bbox_patch() is not None]
    assert len(nodes) == model.n_states_ and labels
    for text in labels:
        box = text.get_window_extent(renderer)
        for centre, r in nodes:
            nearest = np.clip(centre, [box.x0, box.y0], [box.x1, box.y1])
            assert np.linalg.norm(nearest - centre) > r, f"label {text.get_text()!r} covers a node"
    assert all(t.get_fontsize() >= 8.5 for t in ax.texts)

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


# ---- the drawings the notebooks share, on small inputs made by hand ----------------------------------------
from types import SimpleNamespace  # noqa: E402

from matplotlib.patches import FancyArrowPatch, Polygon  # noqa: E402

from vlmm.study import calibration as calibration_study  # noqa: E402
from vlmm.study import datasets, paper  # noqa: E402


def _circle(radius, n=32, centre=(0.5, 0.5)):
    """A contour's 32 control points on a circle, as a configuration vector C (x, y interleaved)."""
    t = 2 * np.pi * np.arange(n) / n
    return np.column_stack([centre[0] + radius * np.cos(t), centre[1] + radius * np.sin(t)]).ravel()


def _fills(ax):
    return [p for p in ax.patches if isinstance(p, Polygon)]


def test_save_text_and_table_write_where_asked(tmp_path):
    assert figures.save_text("a\nb\n", "note.md", folder=tmp_path).read_text() == "a\nb\n"
    path = figures.save_table(pd.DataFrame(dict(x=[1, 2], y=[0.5, 0.25])), "t.csv", folder=tmp_path)
    assert path == tmp_path / "t.csv" and path.read_text() == "x,y\n1,0.5\n2,0.25\n"


def test_text_colour_reads_on_its_background():
    # Relative luminance: white 1 and the Okabe-Ito orange 0.42 take black; black 0 and blue 0.15 take white.
    assert [figures.text_colour(c) for c in ("#FFFFFF", figures.OKABE_ITO["orange"], "#000000",
                                             figures.OKABE_ITO["blue"])] == ["black", "black", "white", "white"]


def test_routine_timeline_draws_one_bar_per_block(styled):
    fig, ax = plt.subplots()
    starts, ends = figures.routine_timeline(ax, list("AAAABBSS"), fps=2)
    assert starts.tolist() == [0, 4, 6] and ends.tolist() == [4, 6, 8]
    bars = [(p.get_x(), p.get_width(), to_hex(p.get_facecolor())) for p in ax.patches]
    assert bars == [(0.0, 2.0, figures.OKABE_ITO["blue"].lower()), (2.0, 1.0, figures.OKABE_ITO["orange"].lower()),
                    (3.0, 1.0, figures.OKABE_ITO["green"].lower())]
    assert [(t.get_text(), t.get_position()) for t in ax.texts] == [("A", (1.0, 0.5)), ("B", (2.5, 0.5)),
                                                                   ("S", (3.5, 0.5))]
    assert ax.get_xlim() == (0.0, 4.0)


def test_block_extremes_are_the_first_repetitions_farthest_frame():
    # Block A goes out 5 and back; block B goes out 4 and back, then out 6 and back: its first repetition counts.
    d = np.array([0, 1, 2, 3, 4, 5, 4, 3, 2, 1] + [0, 2, 4, 2, 0, 3, 6, 3, 0], float)
    C = np.column_stack([d, np.zeros_like(d)])
    assert figures.block_extremes(C, ["A"] * 10 + ["B"] * 9).tolist() == [5, 12]


def test_silhouette_fills_the_contour_where_asked(styled, tmp_path):
    fig, ax = plt.subplots(figsize=(1, 1))
    pts = figures.silhouette(ax, _circle(0.2), offset=(1.0, 0.0), color="black")
    assert pts.shape == (160, 2) and len(_fills(ax)) == 1
    np.testing.assert_allclose(pts.mean(axis=0), [1.5, 0.5], atol=1e-12)     # the offset moves it
    assert 0.1 < np.linalg.norm(pts - [1.5, 0.5], axis=1).min() < 0.2        # a B-spline inside its control polygon
    ax.set(xlim=(1, 2), ylim=(0, 1))
    ax.axis("off")
    fig.subplots_adjust(0, 0, 1, 1)
    with Image.open(figures.save(fig, "disc.png", folder=tmp_path)) as im:
        size, pixels = im.size, np.asarray(im.convert("L")) < 128
    # One inch (one data unit) at 200 dpi, and matplotlib's 0.1 in of padding round a tight box. A black disc
    # in the middle of it, white in the corners, with the curve's radius (0.199) in pixels.
    assert size == (240, 240)
    assert pixels[120, 120] and not pixels[0, 0] and not pixels[-1, -1]
    radius = np.linalg.norm(pts - [1.5, 0.5], axis=1).mean() * figures.DPI
    assert pixels.sum() == pytest.approx(np.pi * radius ** 2, rel=0.03)


def test_shape_representation_of_the_committed_example(styled):
    sil = datasets.load("silhouette")
    ex = sil.extra
    frame, index = ex["example_frames"][0], int(ex["example_index"][0])
    fig = figures.shape_representation(frame, ex["background"], sil.train[0].extra["control"][index])
    a, b = fig.axes
    assert (a.get_title(), b.get_title()) == ("(i) video frame", "(ii) tracked shape")
    assert [t.get_text() for t in b.get_legend().get_texts()] == [
        "segmented boundary", "closed cubic B-spline", "32 control points", "reference point"]
    assert [t.get_text() for t in b.texts] == ["1", "5", "9", "17", "25"]
    boundary, star = b.get_lines()[0], b.get_lines()[-1]
    # The reference point is the boundary's top (image y down): no boundary point above it.
    assert star.get_ydata()[0] <= boundary.get_ydata().min() + 1e-9


def test_routine_with_poses_joins_each_pose_to_its_time(styled):
    drawn = []
    fig = figures.routine_with_poses(list("AAAABBBB"), 2, [np.zeros((3, 2)), np.ones((3, 2))], [1, 6], "title",
                                     lambda ax, pose: drawn.append(ax.plot(*pose.T)))
    assert len(fig.axes) == 3 and len(drawn) == 2 and fig.get_suptitle() == "title"
    # From the middle of each pose's panel down to its frame on the 4 s bar (which spans 0.05 .. 0.95).
    joins = [a for a in fig.artists if isinstance(a, plt.Line2D)] or fig.lines
    np.testing.assert_allclose([ln.get_xdata() for ln in joins], [[0.275, 0.05 + 0.9 / 8], [0.725, 0.05 + 0.9 * 6 / 8]])


def test_prediction_error_takes_a_title(styled):
    fig, ax = plt.subplots()
    figures.prediction_error(ax, {"m": _error(10, 1.0)}, fps=25, every=3, title="Figure 4")
    assert ax.get_title() == "Figure 4" and ax.get_xlabel() == "T (frames ahead, 25 fps)"
    assert ax.get_xlim() == (0.0, 11.0)


def test_extrapolation_shades_the_past_and_outlines_the_future(styled):
    C = np.array([_circle(0.1 + 0.01 * f) for f in range(20)])
    predicted = [np.vstack([_circle(0.3), np.full(64, np.nan), _circle(0.4)]), np.array([_circle(0.3)] * 2)]
    fig, axes = plt.subplots(1, 2)
    figures.extrapolation(axes, C, [4, 15], predicted)
    # Frame 4: frames 0, 2, 4 shaded; frame 15: 3, 5, ..., 15. A prediction with no value is not drawn.
    assert [len(_fills(ax)) for ax in axes] == [3, 7]
    assert [len(ax.get_lines()) for ax in axes] == [2, 2]
    assert [ax.get_title() for ax in axes] == ["frame 4", "frame 15"]
    assert axes[0].yaxis_inverted()
    shades = [float(p.get_facecolor()[0]) for p in _fills(axes[0])]
    assert shades == pytest.approx([0.15, 0.475, 0.8])                        # darkest oldest, lightest now


def _structured():
    """A duck-typed silhouette structured model: 6 prototypes, keys k1 = {0}, k2 = {1, 4}, k3 = {2} in a cycle."""
    C = np.array([_circle(0.1 + 0.03 * p) for p in range(6)])
    keys = [np.array([0]), np.array([1, 4]), np.array([2])]
    atomic = {(0, 1): SimpleNamespace(templates=[np.array([0, 3, 1]), np.array([0, 5, 1])]),
              (1, 2): SimpleNamespace(templates=[np.array([1, 3, 2])]),
              (2, 0): SimpleNamespace(templates=[np.array([2, 5, 0])])}
    return SimpleNamespace(prototypes_=SimpleNamespace(configuration=C), keys_=keys,
                           key_of_=np.array([0, 1, 2, -1, 1, -1]), atomic_behaviours_=atomic,
                           key_model_=VLMM(1, 0.0).fit(np.array([0, 1, 2] * 10), n_symbols=3))


def test_template_strip_names_its_keys(styled):
    fig, ax = plt.subplots()
    figures.template_strip(ax, _structured(), [0, 3, 5, 1])
    fills = _fills(ax)
    assert len(fills) == 4
    assert [to_hex(p.get_facecolor()) for p in fills] == [to_hex("C3"), to_hex("0.25"), to_hex("0.25"), to_hex("C3")]
    assert [(t.get_text(), t.get_position()[0]) for t in ax.texts] == [("k1", 0.0), ("k2", pytest.approx(1.35))]
    assert ax.get_xlim() == (-0.3, 2.5)


def test_key_poses_overlay_each_keys_prototypes(styled):
    fig, axes = plt.subplots(1, 3)
    figures.key_poses(axes, _structured())
    assert [ax.get_title() for ax in axes] == ["k1: prototype 0", "k2: prototypes 1, 4", "k3: prototype 2"]
    assert [len(_fills(ax)) for ax in axes] == [1, 2, 1]


def test_draw_key_model_draws_every_transition_of_m_k(styled):
    fig, ax = plt.subplots()
    figures.draw_key_model(ax, _structured())
    # The cycle k1 → k2 → k3 → k1, each with probability 1, labelled with its number of templates.
    assert len([p for p in ax.patches if isinstance(p, FancyArrowPatch)]) == 3
    texts = [t.get_text() for t in ax.texts]
    assert sorted(texts[:3]) == ["1.00 (1)", "1.00 (1)", "1.00 (2)"] and texts[3:] == ["k1", "k2", "k3"]
    assert len(_fills(ax)) == 3 and ax.get_xlim() == (-4.3, 4.3)


def test_humanoid_strip_puts_frames_side_by_side(styled):
    images = [np.full((10, 20, 3), k * 100, np.uint8) for k in range(2)]
    fig, ax = plt.subplots()
    figures.humanoid_strip(images, ax, labels=["0 s", "1 s"])
    (shown,) = ax.get_images()
    assert shown.get_array().shape == (10, 40, 3) and shown.get_array()[0, 25, 0] == 100
    assert [(t.get_text(), t.get_position()) for t in ax.texts] == [("0 s", (10.0, 2)), ("1 s", (30.0, 2))]


def _sweep():
    """Counts the paper's times 0.5, 2, 4 (silhouettes: calibrated at 0.25) or 1.5, 2, 4 (markers: never below)."""
    rows = []
    for name, factor in (("silhouette", (0.5, 2.0, 4.0)), ("markers", (1.5, 2.0, 4.0))):
        for v, k in zip((0.0, 0.5, 1.0), factor):
            for r in range(3):
                for N, n in paper.PROTOTYPE_STATES[name].items():
                    for definition in calibration_study.DEFINITIONS:
                        for base in calibration_study.BASES:
                            rows.append(dict(dataset=name, variability=v, replicate=r, base=base, N=N,
                                             definition=definition, count=n * k * (1 + 0.1 * r)))
    return pd.DataFrame(rows)


def test_calibration_figure_shows_every_panel_and_the_level(styled):
    table = _sweep()
    levels = calibration_study.levels(table, n_boot=20)
    fig = figures.calibration(table, levels, paper.PROTOTYPE_STATES)
    axes = fig.axes
    assert len(axes) == 4
    titles = [ax.get_title() for ax in axes]
    sil = levels[(levels.dataset == "silhouette") & (levels.definition == "states") & (levels.base == "nats")].iloc[0]
    assert titles[0] == (f"silhouette: automaton states |Q|; calibrated {sil.level:.2f} [{sil.low:.2f}, "
                         f"{sil.high:.2f}]")
    assert titles[2:] == ["markers: automaton states |Q|; not bracketed (below)",
                          "markers: PST nodes; not bracketed (below)"]
    for ax in axes:
        # Two N, each in nats and bits, with min-max bars; the paper's two counts dotted.
        assert len([c for c in ax.containers if c.has_yerr]) == 4 and ax.get_yscale() == "log"
        assert sorted(ln.get_ydata()[0] for ln in ax.get_lines() if ln.get_linestyle() == ":") == \
            sorted(paper.PROTOTYPE_STATES["silhouette" if ax in axes[:2] else "markers"].values())
    assert axes[0].get_legend() is not None and all(ax.get_legend() is None for ax in axes[1:])
    # The calibrated level is a vertical line on the silhouettes' panels only.
    assert [len([ln for ln in ax.get_lines() if ln.get_xdata()[0] == ln.get_xdata()[-1] and
                 ln.get_linestyle() == "-" and len(ln.get_xdata()) == 2]) for ax in axes] == [1, 1, 0, 0]


def test_draw_automaton_puts_a_short_cycle_and_the_rest_on_one_circle(styled):
    # A B A B ... with a few A A B B: maximum-likelihood generation settles into a cycle of 2 of the 6 states.
    model = VLMM(max_memory=2, epsilon=0.0).fit(np.array([0, 1] * 20 + [0, 0, 1, 1] * 3), n_symbols=2)
    fig, ax = plt.subplots()
    pos = figures.draw_automaton(model, ax, names="AB")
    assert sorted(pos) == list(range(model.n_states_)) and model.n_states_ == 7
    radii = {q: np.hypot(*p) for q, p in pos.items()}
    assert radii[0] == 0 and all(r == pytest.approx(3.0) for q, r in radii.items() if q)
    edges = sum(int((model.emission_probs(q) > 0).sum()) for q in range(model.n_states_))
    assert len([p for p in ax.patches if isinstance(p, FancyArrowPatch)]) == edges


def test_draw_automaton_draws_a_self_loop_outside_its_state(styled):
    # A A A B repeated: after an A, another A with probability 2/3, from the state of memory "A" back to itself.
    model = VLMM(max_memory=1, epsilon=0.0).fit(np.array([0, 0, 0, 1] * 20), n_symbols=2)
    fig, ax = plt.subplots()
    pos = figures.draw_automaton(model, ax, names="AB")
    a = model.state_index((0,))
    assert model.transition(a, 0) == a
    (label,) = [t for t in ax.texts if t.get_text() == "A:0.67" and np.hypot(*t.get_position()) > np.hypot(*pos[a])]
    np.testing.assert_allclose(label.get_position(), np.array(pos[a]) * (np.hypot(*pos[a]) + 1.0) / np.hypot(*pos[a]))

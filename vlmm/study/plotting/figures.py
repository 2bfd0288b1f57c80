"""Figures: one fixed style, and the drawings the notebooks share.

Every figure is saved through :func:`save`, at :data:`DPI` dots per inch,
atomically and without the matplotlib version, so the same run writes the
same bytes.

The style is meant to be read by everyone at the width of a page: text of
at least 9 pt, the colour-blind-safe palette of Okabe and Ito
(:data:`OKABE_ITO`), and series told apart by line style and marker as well
as by colour (:data:`SERIES`), so that no figure needs colour to be read.
"""
import matplotlib as mpl
import matplotlib.pyplot as plt
import numpy as np
from cycler import cycler
from matplotlib import patheffects
from matplotlib.patches import FancyArrowPatch, Patch

from ... import _io
from ...sequences import runs
from ..data import tracking
from ..data.tracking import bspline_curve
from ..paths import FIGURES

#: Resolution of saved figures (dots per inch).
DPI = 200
#: Resolution of figures shown inline in a notebook: sharp, without making the notebook heavy.
INLINE_DPI = 120
#: The Okabe-Ito palette (Okabe & Ito 2008, "Color universal design"), yellow left out (too light on white).
OKABE_ITO = {"blue": "#0072B2", "orange": "#E69F00", "green": "#009E73", "vermillion": "#D55E00",
             "purple": "#CC79A7", "sky blue": "#56B4E9", "black": "#000000"}
#: One style per series, in order: a colour, a line style and a marker, all three different from the
#: other series'. The default property cycle is its colours and line styles (markers are left to the
#: plots whose points are few enough to mark, :func:`series`).
SERIES = [dict(color=c, linestyle=ls, marker=m) for c, ls, m in zip(
    OKABE_ITO.values(), ["-", "--", "-.", ":", (0, (5, 1.5, 1, 1.5, 1, 1.5)), (0, (8, 2)), (0, (1, 1))],
    ["o", "s", "^", "D", "v", "P", "X"])]
#: Hatches for filled areas of different series (bars, bands), in the order of :data:`SERIES`.
HATCHES = ["", "//", "..", "xx", "\\\\", "oo", "++"]

STYLE = {
    "figure.dpi": INLINE_DPI,
    "savefig.dpi": DPI,
    "font.size": 10,
    "axes.titlesize": 11,
    "axes.labelsize": 10,
    "legend.fontsize": 9,
    "xtick.labelsize": 9,
    "ytick.labelsize": 9,
    "figure.titlesize": 12,
    "lines.linewidth": 1.5,
    "lines.markersize": 5,
    "axes.prop_cycle": (cycler(color=[s["color"] for s in SERIES])
                        + cycler(linestyle=[s["linestyle"] for s in SERIES])),
    "axes.spines.top": False,
    "axes.spines.right": False,
    "image.cmap": "viridis",
    "hatch.linewidth": 0.6,
    "svg.hashsalt": "vlmm",
}


def setup():
    """Apply the house style to matplotlib (call once per notebook)."""
    mpl.rcParams.update(STYLE)


def series(k, markevery=None):
    """The plotting keywords of the ``k``-th series (:data:`SERIES`, repeating after the last).

    ``markevery`` thins the markers of a line with many points (matplotlib's
    ``markevery``: an int marks every so many points).
    """
    style = dict(SERIES[k % len(SERIES)])
    if markevery is not None:
        style["markevery"] = markevery
    return style


def save(fig, name, folder=None):
    """Save ``fig`` as ``figures/<name>`` (atomic, reproducible bytes); return the path."""
    path = (FIGURES if folder is None else folder) / name
    _io.savefig(fig, path, dpi=DPI, bbox_inches="tight")
    return path


def save_table(frame, name, folder=None):
    """Save a pandas DataFrame as ``figures/<name>`` (CSV, fixed float format, atomic); return the path."""
    path = (FIGURES if folder is None else folder) / name
    _io.write_csv(path, frame)
    return path


def save_text(text, name, folder=None):
    """Save text as ``figures/<name>`` (atomic); return the path."""
    path = (FIGURES if folder is None else folder) / name
    _io.write_text(path, text)
    return path


def memory_label(memory, names=None):
    """A state's memory as text, oldest symbol first ('∅' for the empty memory).

    The empty memory is ∅, not ε: ε is the pruning threshold of equation 5
    (the course's notation page, ``book/notation.md``).
    """
    if not memory:
        return "∅"
    return " ".join(str(names[a]) if names is not None else str(a) for a in memory)


def draw_automaton(model, ax, names=None, min_prob=0.0, node_size=0.4, radius=3.0, states=None):
    """Draw a (small) VLMM's automaton, states in the order behaviour visits them.

    The empty memory (the initial state) sits in the middle. The states of the
    cycle that maximum-likelihood generation settles into lie clockwise on the
    outer ring, so a routine reads round the circle; the other states lie on
    an inner ring in the order a seeded random walk first reaches them. When
    that cycle holds less than half of the states, all lie on one circle in
    the walk's order. Arrows are labelled
    with the token and its probability γ.

    Parameters
    ----------
    model : VLMM
        A fitted model; meant for a few dozen states at most.
    ax : matplotlib Axes
    names : sequence of str, optional
        A name for each symbol.
    min_prob : float
        Transitions with γ below this are not drawn.
    states : sequence of int, optional
        Draw only these states (and the transitions among them): "part of"
        a larger automaton.
    """
    show = set(range(model.n_states_)) if states is None else {int(q) for q in states}
    memories = model.states_
    _, ml = model.generate(3 * model.n_states_, mode="ml", return_states=True)
    tail = ml[model.n_states_:]  # the walk has settled into its cycle by now
    ring = [q for q in dict.fromkeys(int(q) for q in tail if q != 0) if q in show]
    _, walk = model.generate(50 * model.n_states_, rng=0, start=0, return_states=True)
    inner = [q for q in dict.fromkeys(int(q) for q in walk) if q != 0 and q not in ring and q in show]
    inner += [q for q in range(1, model.n_states_) if q not in ring and q not in inner and q in show]
    if len(ring) < 0.5 * (len(ring) + len(inner)):
        # A short cycle would crowd everything else inside: one circle in visit order.
        order = list(dict.fromkeys(int(q) for q in walk if q in show and q != 0))
        ring = order + [q for q in ring + inner if q not in order]
        inner = []
    pos = {0: (0.0, 0.0)} if 0 in show else {}
    for members, r, phase in ((ring, radius, 0.0), (inner, 0.5 * radius, 0.5)):
        t = np.pi / 2 - 2 * np.pi * (np.arange(len(members)) + phase) / max(len(members), 1)
        pos.update({q: (r * np.cos(a), r * np.sin(a)) for q, a in zip(members, t)})
    # Arrows first, labels after: each label goes where the arc is farthest from every node and
    # from the labels already placed, so no label covers a node or another label.
    edges = []
    for i in pos:
        g = model.emission_probs(i)
        for a in np.flatnonzero(g > min_prob):
            j = model.transition(i, int(a))
            if j in pos:
                edges.append((i, j, f"{names[a] if names is not None else a}:{g[a]:.2f}"))
    centres = np.array(list(pos.values()))
    placed = []
    rad = 0.15
    for i, j, label in edges:
        x0, y0 = pos[i]
        if i == j:
            r = np.hypot(x0, y0) or 1.0
            ux, uy = x0 / r, y0 / r
            ax.add_patch(FancyArrowPatch((x0 + ux * node_size - uy * 0.15, y0 + uy * node_size + ux * 0.15),
                                         (x0 + ux * node_size + uy * 0.15, y0 + uy * node_size - ux * 0.15),
                                         connectionstyle="arc3,rad=-2.0", arrowstyle="-|>",
                                         mutation_scale=9, lw=0.8, color="0.35"))
            at = np.array([x0 + ux * (node_size + 0.6), y0 + uy * (node_size + 0.6)])
        else:
            # The chord shortened by a node's radius at either end, so the arrowhead touches the circle.
            p0, p1 = np.array(pos[i], float), np.array(pos[j], float)
            u = (p1 - p0) / np.linalg.norm(p1 - p0)
            a0, a1 = p0 + u * node_size, p1 - u * node_size
            ax.add_patch(FancyArrowPatch(tuple(a0), tuple(a1), connectionstyle=f"arc3,rad={rad}",
                                         arrowstyle="-|>", mutation_scale=9, lw=0.8, color="0.35",
                                         shrinkA=1, shrinkB=1))
            # Points of the arc (a quadratic Bézier through arc3's control point) to choose from.
            d = a1 - a0
            control = (a0 + a1) / 2 + rad * np.array([d[1], -d[0]])
            t = np.linspace(0.2, 0.8, 13)[:, None]
            candidates = (1 - t) ** 2 * a0 + 2 * t * (1 - t) * control + t ** 2 * a1
            # A label's box is about (0.8, 0.3) in data units at the default sizes: the clearance is
            # from the box to the nearest node's circle and to the nearest other label's box.
            half = np.array([0.4, 0.15])
            to_node = np.maximum(np.abs(candidates[:, None] - centres[None]) - half, 0.0)
            clear = np.min(np.linalg.norm(to_node, axis=2), axis=1) - node_size
            if placed:
                to_label = np.maximum(np.abs(candidates[:, None] - np.array(placed)[None]) - 2 * half, 0.0)
                clear = np.minimum(clear, np.min(np.linalg.norm(to_label, axis=2), axis=1))
            # The most clearance, up to 0.15: beyond that, the point nearest the arc's middle.
            at = candidates[int(np.argmax(np.minimum(clear, 0.15) - 0.01 * np.abs(t[:, 0] - 0.5)))]
        placed.append(at)
        ax.text(*at, label, ha="center", va="center", fontsize=8.5, zorder=3,
                bbox=dict(boxstyle="round,pad=0.12", fc="white", ec="none", alpha=0.9))
    for i, (x, y) in pos.items():
        ax.add_patch(plt.Circle((x, y), node_size, fc="#d6eaf8" if i else "#fde0c5", ec="0.2", lw=0.9, zorder=2))
        ax.text(x, y, memory_label(memories[i], names), ha="center", va="center", fontsize=9.5, zorder=2)
    lim = radius + 1.0
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal")
    ax.axis("off")
    return pos


def memory_histogram(ax, lengths, max_memory, title=None, color="C0"):
    """Frequency histogram of state memory lengths (Figures 3 and 8)."""
    counts = np.bincount(np.asarray(lengths), minlength=max_memory + 1)
    ax.bar(np.arange(max_memory + 1), counts, width=0.8, color=color)
    ax.set_xlabel("memory length")
    ax.set_ylabel("number of states")
    ax.set_xticks(np.arange(0, max_memory + 1, 1 if max_memory <= 10 else 2))
    if title:
        ax.set_title(title)
    return counts


# Movement colours shared by every figure (Okabe-Ito), and hatches so that they differ without colour.
MOVEMENT_COLOURS = {"A": OKABE_ITO["blue"], "B": OKABE_ITO["orange"], "S": OKABE_ITO["green"],
                    "E1": OKABE_ITO["blue"], "E2": OKABE_ITO["orange"], "E3": OKABE_ITO["vermillion"]}
MOVEMENT_HATCHES = {"A": "", "B": "//", "S": "..", "E1": "", "E2": "//", "E3": "xx"}


def text_colour(colour):
    """Black or white, whichever reads better on ``colour`` (by its relative luminance)."""
    r, g, b = (c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4 for c in mpl.colors.to_rgb(colour))
    return "black" if 0.2126 * r + 0.7152 * g + 0.0722 * b > 0.18 else "white"


def silhouette(ax, control, color="0.25", alpha=1.0, offset=(0.0, 0.0), edge=None, lw=0.6):
    """Fill the closed B-spline contour with the given control points.

    Parameters
    ----------
    control : ndarray, shape (n_control, 2) or (2 * n_control,)
        Control points (x, y), or a configuration vector C_t; y points down,
        as in the image the contour came from.
    """
    pts = bspline_curve(np.asarray(control, float).reshape(-1, 2), 160) + np.asarray(offset)
    ax.fill(pts[:, 0], pts[:, 1], color=color, alpha=alpha, lw=lw, ec=edge or "none")
    return pts


def routine_timeline(ax, labels, fps, y=0.0, height=1.0):
    """A coloured bar per movement block along a time axis in seconds."""
    labels = np.asarray(labels)
    starts, ends = runs(labels)
    for s, e in zip(starts, ends):
        colour = MOVEMENT_COLOURS.get(labels[s], "0.6")
        ax.add_patch(plt.Rectangle((s / fps, y), (e - s) / fps, height, color=colour, lw=0))
        ax.text((s + e) / 2 / fps, y + height / 2, labels[s], ha="center", va="center",
                color=text_colour(colour), fontsize=9, fontweight="bold")
    ax.set_xlim(0, labels.size / fps)
    return starts, ends


def block_extremes(C, labels):
    """For each movement block, the frame farthest from the block's first frame.

    A movement's extreme pose, for drawing "key poses" above a timeline.
    """
    labels = np.asarray(labels)
    starts, ends = runs(labels)
    out = []
    for s, e in zip(starts, ends):
        # The first repetition only: up to the next return near the start pose.
        d = np.linalg.norm(C[s:e] - C[s], axis=1)
        first = max(2, int(np.argmax(d > 0.5 * d.max())))
        back = np.flatnonzero(d[first:] < 0.25 * d.max())
        stop = first + (back[0] if back.size else e - s - first)
        out.append(s + int(np.argmax(d[:max(stop, 1)])))
    return np.array(out)


def shape_representation(frame, background, control, n_control=32):
    """Figure 1(a): a video frame (i) beside its tracked shape (ii).

    (ii) shows the boundary found by segmentation, the closed B-spline fitted
    to it, its control points (numbered from the reference control point, in
    the consistent direction) and the reference point at the top of the head.
    """
    boundary = tracking.outer_boundary(tracking.segment(frame, background))
    ref = boundary[tracking.reference_point(boundary)]
    curve = tracking.bspline_curve(control, 400)
    fig, (a, b) = plt.subplots(1, 2, figsize=(7.2, 3.8))
    a.imshow(frame, cmap="gray", vmin=0, vmax=255)
    a.set_title("(i) video frame")
    b.plot(boundary[:, 0], boundary[:, 1], "-", color="0.7", lw=3, label="segmented boundary")
    b.plot(*np.vstack([curve, curve[:1]]).T, "-", color="C3", lw=1.2, label="closed cubic B-spline")
    b.plot(*np.vstack([control, control[:1]]).T, ":", color="C0", lw=0.7)
    b.plot(control[:, 0], control[:, 1], "o", color="C0", ms=3.5, label=f"{n_control} control points")
    for k in (0, 4, 8, 16, 24):
        b.annotate(str(k + 1), control[k], textcoords="offset points", xytext=(4, 3), fontsize=9,
                   color="C0")
    b.plot(*ref, "*", color="C1", ms=12, mec="k", mew=0.5, label="reference point")
    b.set_title("(ii) tracked shape")
    for ax in (a, b):
        ax.set_xlim(25, 175)
        ax.set_ylim(195, 15)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
    b.legend(loc="lower center", bbox_to_anchor=(0.5, -0.32), ncol=2, frameon=False)
    fig.tight_layout()
    return fig


def routine_with_poses(labels, fps, poses, frames, title, draw):
    """A routine's timeline with key poses drawn above it (Figures 1(b) and 2).

    ``draw(ax, pose)`` draws one key pose into its own small axes; ``frames``
    are the frame indices of the poses.
    """
    n = len(poses)
    fig = plt.figure(figsize=(9.5, 3.4))
    bar = fig.add_axes([0.05, 0.12, 0.9, 0.14])
    routine_timeline(bar, labels, fps)
    bar.set_yticks([])
    bar.set_xlabel("time (s)")
    bar.spines["left"].set_visible(False)
    width = 0.9 / n
    for k, (pose, f) in enumerate(zip(poses, frames)):
        ax = fig.add_axes([0.05 + k * width, 0.36, width * 0.96, 0.56])
        draw(ax, pose)
        ax.set_axis_off()
        centre = 0.05 + (k + 0.5) * width
        t = f / fps / (len(labels) / fps)
        fig.add_artist(plt.Line2D([centre, 0.05 + 0.9 * t], [0.36, 0.26], lw=0.6, color="0.5"))
    fig.suptitle(title, y=0.99)
    return fig


def contour_strip(ax, C, every=2, per_row=25, spacing=(0.42, 0.8), color="0.2", labels=None):
    """Filled contours of a silhouette sequence, left to right, rows top to bottom.

    Used for synthesis strips (Figure 9): frame ``i * every`` goes to row
    ``i // per_row``, column ``i % per_row``. ``labels`` (one per frame, e.g.
    the movement) colours each contour, names each run of drawn contours of
    one label (above its first contour in each row, so the movements are
    told apart without colour) and gives the strip a legend.
    """
    from matplotlib.collections import PolyCollection
    frames = np.arange(0, len(C), every)
    row, col = np.divmod(np.arange(frames.size), per_row)
    control = np.asarray(C, float)[frames].reshape(frames.size, -1, 2) - 0.5
    # Every contour at once (the basis is the same for all), drawn as one collection.
    basis = tracking.closed_bspline_basis(np.arange(160) / 160, control.shape[1])
    curves = np.einsum("sk,fkd->fsd", basis, control) + np.column_stack([col * spacing[0], row * spacing[1]])[:, None]
    colours = [color if labels is None else MOVEMENT_COLOURS.get(str(labels[f]), color) for f in frames]
    ax.add_collection(PolyCollection(curves, facecolors=colours, edgecolors="none"))
    rows = (len(frames) - 1) // per_row + 1
    if labels is not None:
        shown = np.array([str(labels[f]) for f in frames])
        for k in range(frames.size):
            if k == 0 or shown[k] != shown[k - 1] or col[k] == 0:
                # Beside the head of the run's first contour, haloed so that a neighbour's arm does not hide it.
                ax.text(col[k] * spacing[0] - 0.06, row[k] * spacing[1] - 0.4, shown[k], ha="right", va="top",
                        fontsize=9, fontweight="bold", color="0.1",
                        path_effects=[patheffects.withStroke(linewidth=2.5, foreground="white")])
        present = sorted(set(shown), key=lambda v: (v not in MOVEMENT_COLOURS, list(MOVEMENT_COLOURS).index(v)
                                                    if v in MOVEMENT_COLOURS else 0, v))
        ax.legend(handles=[Patch(color=MOVEMENT_COLOURS.get(v, color), label=v) for v in present],
                  title="nearest training movement", ncol=len(present), loc="lower right",
                  bbox_to_anchor=(1.0, 1.0), frameon=False, borderaxespad=0.2)
    ax.set_xlim(-0.4, per_row * spacing[0])
    ax.set_ylim(rows * spacing[1] - 0.4, -0.45)
    ax.set_aspect("equal")
    ax.axis("off")


def prediction_error(ax, results, fps, every=5, title=None):
    """E_T against T with mean ± mean absolute deviation bars (Figures 4 and 10).

    ``results`` maps a label to a :class:`vlmm.prediction.PredictionError`.
    Each series has its own colour, line style and marker (:func:`series`);
    bars and markers are drawn every ``every`` frames, staggered so they do
    not overlap.
    """
    for k, (label, r) in enumerate(results.items()):
        sel = np.arange(k % every, r.T.size, every)
        line, = ax.plot(r.T, r.mean, lw=1.5, label=label, **series(k, markevery=list(sel)))
        ax.errorbar(r.T[sel], r.mean[sel], yerr=r.mad[sel], fmt="none", ecolor=line.get_color(),
                    elinewidth=0.8, capsize=2, alpha=0.8)
    ax.set_xlabel(f"T (frames ahead, {fps} fps)")
    ax.set_ylabel("mean error $E_T$")
    ax.set_xlim(0, max(r.T[-1] for r in results.values()) + 1)
    ax.set_ylim(bottom=0)
    ax.legend(frameon=False)
    if title:
        ax.set_title(title)


def extrapolation(axes, C, at, predicted, history=12, every=2):
    """Figure 7: recent behaviour shaded by recency, and the extrapolation.

    For each frame in ``at``: the filled contours of the last ``history``
    frames (every ``every``-th), darkest oldest and lightest now, then the
    extrapolated contours as outlines from red (next frame) to yellow.
    """
    cmap = plt.get_cmap("autumn")
    for ax, t, pred in zip(axes, at, predicted):
        past = list(range(max(t - history, 0), t + 1, every))
        if past[-1] != t:
            past.append(t)
        for k, f in enumerate(past):
            shade = 0.15 + 0.65 * k / max(len(past) - 1, 1)
            silhouette(ax, C[f].reshape(-1, 2), color=str(shade))
        for k, p in enumerate(pred):
            if np.all(np.isfinite(p)):
                pts = bspline_curve(p.reshape(-1, 2), 160)
                ax.plot(*np.vstack([pts, pts[:1]]).T, "-", lw=0.8, color=cmap(k / max(len(pred) - 1, 1)))
        ax.set_aspect("equal")
        ax.invert_yaxis()
        ax.axis("off")
        ax.set_title(f"frame {t}", fontsize=9)


def template_strip(ax, model, template, spacing=0.45, color="0.25"):
    """One atomic-behaviour template as a row of silhouettes, keys highlighted and named k1, k2, ..."""
    C = model.prototypes_.configuration
    for k, p in enumerate(template):
        key = model.key_of_[p]
        silhouette(ax, C[p].reshape(-1, 2) - 0.5, color="C3" if key >= 0 else color, offset=(k * spacing, 0.0))
        if key >= 0:
            ax.text(k * spacing, 0.45, f"k{key + 1}", ha="center", va="top", fontsize=9, color="C3")
    ax.set_xlim(-0.3, max(len(template) * spacing, 2.5))
    ax.set_ylim(0.5, -0.42)
    ax.set_aspect("equal")
    ax.axis("off")


def key_poses(axes, model):
    """Each key of a (silhouette) structured model: its key prototypes' contours overlaid."""
    C = model.prototypes_.configuration
    for g, (ax, members) in enumerate(zip(axes, model.keys_)):
        for p in members:
            silhouette(ax, C[p].reshape(-1, 2), color="0.25", alpha=0.6)
        ax.set_title(f"k{g + 1}: prototype{'s' if len(members) > 1 else ''} "
                     + ", ".join(str(p) for p in members), fontsize=9)
        ax.set_aspect("equal")
        ax.invert_yaxis()
        ax.axis("off")


def key_layout(probs, radius=3.0):
    """Positions for the keys of a first-order M_k so that few arrows cross.

    The key joined to the most others, if it is joined to at least half of
    them and no other key to as many (the neutral pose of a routine,
    typically), goes in the centre; the rest go round a circle, each
    next to the key it is most strongly joined to (a greedy path, starting
    from the key with the fewest links, ties to the lower index).

    Parameters
    ----------
    probs : ndarray, shape (n, n)
        P_Mk(k_j | k_i).

    Returns
    -------
    ndarray, shape (n, 2)
    """
    n = probs.shape[0]
    w = probs + probs.T
    links = (w > 0).sum(axis=1) - (np.diag(w) > 0)
    unique_max = np.sum(links == links.max()) == 1
    hub = int(np.argmax(links)) if n > 3 and unique_max and links.max() >= (n - 1) / 2 else -1
    ring = [k for k in range(n) if k != hub]
    order = []
    if ring:
        inner = w[np.ix_(ring, ring)].copy()
        np.fill_diagonal(inner, 0.0)
        at = int(np.argmin((inner > 0).sum(axis=1)))
        left = set(range(len(ring))) - {at}
        order = [at]
        while left:
            nxt = max(sorted(left), key=lambda k: inner[at, k])
            order.append(nxt)
            left.discard(nxt)
            at = nxt
    pos = np.zeros((n, 2))
    angle = np.pi / 2 - 2 * np.pi * np.arange(len(order)) / max(len(order), 1)
    for a, k in zip(angle, order):
        pos[ring[k]] = radius * np.cos(a), radius * np.sin(a)
    return pos


def draw_key_model(ax, model, min_prob=0.0, radius=3.0, pose_size=1.1):
    """The whole first-order M_k of a (silhouette) structured model, keys drawn as poses.

    Each key is a node showing its pose (its slowest key prototype), laid
    out by :func:`key_layout`; each arrow k_i → k_j is the atomic behaviour
    α_ij, labelled with P_Mk(k_j | k_i) and, in brackets, its number of
    templates. Meant for ``max_memory=1``, where every state's memory is one key.
    """
    hl = model.key_model_
    C = model.prototypes_.configuration
    n = len(model.keys_)
    probs = np.array([hl.emission_probs(hl.state_index((i,))) for i in range(n)])
    pos = key_layout(probs, radius)
    rad = 0.25
    for i in range(n):
        for j in np.flatnonzero(probs[i] > min_prob):
            if i == j:
                continue
            (x0, y0), (x1, y1) = pos[i], pos[j]
            ax.add_patch(FancyArrowPatch((x0, y0), (x1, y1), connectionstyle=f"arc3,rad={rad}", arrowstyle="-|>",
                                         mutation_scale=10, lw=0.8 + 2.5 * probs[i, j], color="0.45",
                                         shrinkA=30, shrinkB=30))
            ab = model.atomic_behaviours_.get((i, int(j)))
            n_tpl = f" ({len(ab.templates)})" if ab is not None else ""
            # The middle of the arc3 curve: half the control point's offset from the chord's midpoint.
            dx, dy = x1 - x0, y1 - y0
            ax.text((x0 + x1) / 2 + 0.5 * rad * dy, (y0 + y1) / 2 - 0.5 * rad * dx, f"{probs[i, j]:.2f}{n_tpl}",
                    ha="center", va="center", fontsize=8.5,
                    bbox=dict(boxstyle="round,pad=0.1", fc="white", ec="none", alpha=0.85))
    for i, members in enumerate(model.keys_):
        contour = C[members[0]].reshape(-1, 2)
        centred = (contour - contour.mean(axis=0)) * np.array([1.0, -1.0]) * pose_size / 0.45
        silhouette(ax, centred, color="C3", offset=tuple(pos[i]))
        ax.text(pos[i, 0], pos[i, 1] - 0.75 * pose_size, f"k{i + 1}", ha="center", va="top", fontsize=10,
                color="C3", fontweight="bold")
    lim = radius + 1.3
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal")
    ax.axis("off")


def humanoid_strip(images, ax, labels=None):
    """Rendered humanoid frames side by side (Figure 6)."""
    ax.imshow(np.hstack(images))
    ax.axis("off")
    if labels is not None:
        w = images[0].shape[1]
        for k, lab in enumerate(labels):
            ax.text((k + 0.5) * w, images[0].shape[0] - 8, lab, ha="center", fontsize=9, color="0.2")


def calibration(table, levels, paper_states):
    """The calibration sweep: prototype VLMM state counts against performer variability, both readings of "states".

    Parameters
    ----------
    table : pandas.DataFrame
        ``figures/calibration.csv`` (:func:`vlmm.study.calibration.sweep`).
    levels : pandas.DataFrame
        ``figures/calibration_levels.csv`` (:func:`vlmm.study.calibration.levels`).
    paper_states : dict of str to dict of int to int
        The paper's prototype VLMM state counts per data set and N (dotted lines).

    Returns
    -------
    matplotlib.figure.Figure
        One panel per data set (rows) and reading (columns: automaton states
        |Q|, PST nodes): the median over each level's replicates (bars: min to
        max), ε in nats (solid) and bits (dashed), one marker per N; the
        calibrated level in nats (vertical line) and its bootstrap interval
        (shaded).
    """
    names = list(dict.fromkeys(table.dataset))
    definitions = list(dict.fromkeys(table.definition))
    fig, axes = plt.subplots(len(names), len(definitions), figsize=(10, 3.2 * len(names)), squeeze=False)
    g = table.groupby(["dataset", "definition", "base", "N", "variability"])["count"]
    summary = g.median().to_frame("median").assign(low=g.min(), high=g.max())
    for i, name in enumerate(names):
        for j, definition in enumerate(definitions):
            ax = axes[i, j]
            colours = (OKABE_ITO["blue"], OKABE_ITO["vermillion"])
            for N, marker, color in zip(paper_states[name], ("o", "s"), colours):
                for base, ls in (("nats", "-"), ("bits", "--")):
                    s = summary.loc[(name, definition, base, N)]
                    ax.errorbar(s.index, s["median"], yerr=[s["median"] - s["low"], s["high"] - s["median"]],
                                capsize=2, lw=1, ls=ls, marker=marker, ms=4, color=color,
                                mfc=color if base == "nats" else "white", label=f"N = {N}, ε in {base}")
                ax.axhline(paper_states[name][N], ls=":", lw=1, color=color)
            row = levels[(levels.dataset == name) & (levels.definition == definition) & (levels.base == "nats")]
            if len(row) and np.isfinite(row.level.iloc[0]):
                ax.axvline(row.level.iloc[0], color="0.2", lw=1)
                ax.axvspan(row.low.iloc[0], row.high.iloc[0], color="0.85", zorder=0)
                where = f"calibrated {row.level.iloc[0]:.2f} [{row.low.iloc[0]:.2f}, {row.high.iloc[0]:.2f}]"
            else:
                where = f"not bracketed ({row.bracketed.iloc[0]})" if len(row) else ""
            ax.set_yscale("log")
            ax.set_title(f"{name}: {'automaton states |Q|' if definition == 'states' else 'PST nodes'}; {where}",
                         fontsize=10)
            ax.set_xlabel("performer variability (0 = identical repetitions, 1 = the stress test)")
            ax.set_ylabel("prototype VLMM count (dotted: paper)")
            if i == 0 and j == 0:
                ax.legend(frameon=False)
    fig.suptitle("Calibration: our prototype VLMMs' state counts against how variable the performer is "
                 "(median, min-max over replicates)", fontsize=11)
    fig.tight_layout()
    return fig

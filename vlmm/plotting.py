"""Figures: one fixed style, and the drawings the notebooks share.

Every figure is saved through :func:`save`, which writes atomically and
without the matplotlib version, so the same run writes the same bytes.
"""
import matplotlib as mpl
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import FancyArrowPatch

from . import _io
from .paths import FIGURES

STYLE = {
    "figure.dpi": 100,
    "savefig.dpi": 100,
    "font.size": 9,
    "axes.titlesize": 10,
    "axes.labelsize": 9,
    "legend.fontsize": 8,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "image.cmap": "viridis",
    "svg.hashsalt": "vlmm",
}


def setup():
    """Apply the house style to matplotlib (call once per notebook)."""
    mpl.rcParams.update(STYLE)


def save(fig, name, folder=None):
    """Save ``fig`` as ``figures/<name>`` (atomic, reproducible bytes); return the path."""
    path = (FIGURES if folder is None else folder) / name
    _io.savefig(fig, path, bbox_inches="tight")
    return path


def memory_label(memory, names=None):
    """A state's memory as text, oldest symbol first ('ε' for the empty memory)."""
    if not memory:
        return "ε"
    return " ".join(str(names[a]) if names is not None else str(a) for a in memory)


def draw_automaton(model, ax, names=None, min_prob=0.0, node_size=0.34, radius=3.0):
    """Draw a (small) VLMM's automaton, states in the order behaviour visits them.

    The empty memory (the initial state) sits in the middle. The states of the
    cycle that maximum-likelihood generation settles into lie clockwise on the
    outer ring, so a routine reads round the circle; the other states lie on
    an inner ring in the order a seeded random walk first reaches them. Arrows are labelled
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
    """
    states = model.states
    _, ml = model.generate(3 * model.n_states, mode="ml", return_states=True)
    tail = ml[model.n_states:]  # the walk has settled into its cycle by now
    ring = list(dict.fromkeys(int(q) for q in tail if q != 0))
    _, walk = model.generate(50 * model.n_states, rng=0, start=0, return_states=True)
    inner = [q for q in dict.fromkeys(int(q) for q in walk) if q != 0 and q not in ring]
    inner += [q for q in range(1, model.n_states) if q not in ring and q not in inner]
    pos = {0: (0.0, 0.0)}
    for members, r, phase in ((ring, radius, 0.0), (inner, 0.5 * radius, 0.5)):
        t = np.pi / 2 - 2 * np.pi * (np.arange(len(members)) + phase) / max(len(members), 1)
        pos.update({q: (r * np.cos(a), r * np.sin(a)) for q, a in zip(members, t)})
    for i in range(model.n_states):
        g = model.emission_probs(i)
        for a in np.flatnonzero(g > min_prob):
            j = model.transition(i, int(a))
            label = f"{names[a] if names is not None else a}:{g[a]:.2f}"
            (x0, y0), (x1, y1) = pos[i], pos[j]
            if i == j:
                r = np.hypot(x0, y0) or 1.0
                ux, uy = x0 / r, y0 / r
                ax.add_patch(FancyArrowPatch((x0 + ux * node_size - uy * 0.15, y0 + uy * node_size + ux * 0.15),
                                             (x0 + ux * node_size + uy * 0.15, y0 + uy * node_size - ux * 0.15),
                                             connectionstyle="arc3,rad=-2.0", arrowstyle="-|>",
                                             mutation_scale=8, lw=0.7, color="0.4"))
                ax.text(x0 + ux * (node_size + 0.55), y0 + uy * (node_size + 0.55), label,
                        ha="center", va="center", fontsize=6.5)
                continue
            ax.add_patch(FancyArrowPatch((x0, y0), (x1, y1), connectionstyle="arc3,rad=0.15",
                                         arrowstyle="-|>", mutation_scale=8, lw=0.7, color="0.4",
                                         shrinkA=15, shrinkB=15))
            # The label sits beside the arc's midpoint, on the side the arc bends to.
            dx, dy = x1 - x0, y1 - y0
            norm = np.hypot(dx, dy)
            mx, my = (x0 + x1) / 2 + 0.12 * dy, (y0 + y1) / 2 - 0.12 * dx
            ax.text(mx, my, label, ha="center", va="center", fontsize=6.5,
                    bbox=dict(boxstyle="round,pad=0.1", fc="white", ec="none", alpha=0.85))
    for i, (x, y) in pos.items():
        ax.add_patch(plt.Circle((x, y), node_size, fc="#dbe9f6" if i else "#fde0c5", ec="0.2", lw=0.8))
        ax.text(x, y, memory_label(states[i], names), ha="center", va="center", fontsize=7.5)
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

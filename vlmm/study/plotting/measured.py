"""Figures of the measurements beyond the paper: recognition (Figure 12), occlusion filling (Figure 13)
and predicting the next foot strike on real gait (notebook 10).

Imported on its own (``from vlmm.study.plotting import measured``); the house style
is :func:`vlmm.study.plotting.setup`.
"""
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Patch

from ...sequences import runs
from .figures import HATCHES, MOVEMENT_COLOURS, MOVEMENT_HATCHES, series


def accuracy_bars(ax, table, modes, methods, title=None):
    """Accuracy per mode (groups) and method (bars) from rows of ``fig12_recognition.csv``.

    Parameters
    ----------
    ax : matplotlib Axes
    table : pandas.DataFrame
        ``method, mode, accuracy, n`` rows of one data set.
    modes, methods : list of str
        Their order; each method keeps its colour and hatch (:data:`~vlmm.study.plotting.figures.SERIES`,
        :data:`~vlmm.study.plotting.figures.HATCHES`, in ``methods`` order), and a group holds the methods that
        have a row in it.
    """
    per_group = max(int((table["mode"] == m).sum()) for m in modes)
    width = 0.8 / per_group
    labelled = set()
    for g, mode in enumerate(modes):
        rows = table[table["mode"] == mode]
        present = [m for m in methods if m in set(rows["method"])]
        for j, method in enumerate(present):
            acc = float(rows.loc[rows["method"] == method, "accuracy"].iloc[0])
            x = g - 0.4 + (j + 0.5) * width
            k = methods.index(method)
            ax.bar(x, acc, width * 0.9, color=series(k)["color"], hatch=HATCHES[k % len(HATCHES)], edgecolor="white",
                   lw=0, label=None if method in labelled else method)
            ax.text(x, acc + 0.01, f"{acc:.2f}", ha="center", va="bottom", fontsize=7 if per_group > 3 else 8,
                    rotation=90 if per_group > 3 else 0)
            labelled.add(method)
    wrapped = [m.replace(", ", ",\n") for m in modes]
    ax.set_xticks(range(len(modes)), [f"{w}\n(n = {int(table[table['mode'] == m]['n'].iloc[0])})"
                                      for w, m in zip(wrapped, modes)], fontsize=9)
    ax.set_ylim(0, 1.2 if per_group > 3 else 1.1)
    ax.set_yticks(np.linspace(0, 1, 6))
    ax.set_ylabel("accuracy")
    if title:
        ax.set_title(title)


def label_rows(ax, rows, fps, title=None):
    """Per-frame movement labels as coloured, hatched bands, one row per recogniser (top to bottom).

    Parameters
    ----------
    rows : dict of str to array of str, shape (n_frames,)
        '' (undecided) is left blank.
    fps : float
    """
    for y, (name, labels) in enumerate(rows.items()):
        labels = np.asarray(labels)
        for a, b in zip(*runs(labels)):
            if labels[a]:
                ax.broken_barh([(a / fps, (b - a) / fps)], (-y - 0.4, 0.8),
                               facecolor=MOVEMENT_COLOURS.get(labels[a], "0.6"),
                               hatch=MOVEMENT_HATCHES.get(labels[a], ""), edgecolor="white", lw=0)
    ax.set_yticks(-np.arange(len(rows)), list(rows), fontsize=9)
    ax.set_ylim(-len(rows) + 0.4, 0.6)
    ax.set_xlim(0, len(next(iter(rows.values()))) / fps)
    ax.set_xlabel("time (s)")
    present = sorted({str(v) for r in rows.values() for v in np.unique(r) if v})
    ax.legend(handles=[Patch(facecolor=MOVEMENT_COLOURS.get(v, "0.6"), hatch=MOVEMENT_HATCHES.get(v, ""),
                             edgecolor="white", lw=0, label=v) for v in present], ncol=len(present),
              loc="lower right", bbox_to_anchor=(1.0, 1.0), frameon=False)
    if title:
        ax.set_title(title, loc="left")


def gap_errors(ax, table, methods, title=None):
    """Mean error against gap length (± mean absolute deviation) from rows of ``fig13_occlusion.csv``.

    Parameters
    ----------
    table : pandas.DataFrame
        ``method, gap_s, mean, mad`` rows of one case.
    methods : list of str
    """
    gaps = np.sort(table["gap_s"].unique())
    for k, method in enumerate(methods):
        r = table[table["method"] == method].sort_values("gap_s", kind="stable")
        if r.empty:      # a method not scored in this case keeps its style index, so colours match across panels
            continue
        x = r["gap_s"].to_numpy() * (1 + 0.04 * (k - (len(methods) - 1) / 2))  # staggered so bars do not overlap
        ax.errorbar(x, r["mean"], yerr=r["mad"], ms=4, lw=1.2, capsize=2, elinewidth=0.8,
                    label=method, **series(k))
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xticks(gaps, [f"{g:g}" for g in gaps])
    ax.minorticks_off()
    ax.set_xlabel("gap (s)")
    ax.set_ylabel("mean error in the gap")
    if title:
        ax.set_title(title)


def gap_example(ax, truth, start, gap, fills, column, fps, context=None, title=None):
    """One coordinate around one gap: the truth and every fill of it.

    Parameters
    ----------
    truth : ndarray, shape (n_frames, d)
    start, gap : int
        The gap's first frame and length.
    fills : dict of str to ndarray, shape (gap,)
        Each method's fill of ``column``.
    column : int
    fps : float
    context : int, optional
        Frames shown either side (default: half the gap, at least one second).
    """
    context = max(gap // 2, int(fps)) if context is None else context
    lo, hi = max(start - context, 0), min(start + gap + context, len(truth))
    t = np.arange(lo, hi) / fps
    ax.axvspan(start / fps, (start + gap) / fps, color="0.92", lw=0)
    ax.plot(t, truth[lo:hi, column], "-", color="k", lw=1.6, label="truth")
    inside = np.arange(start, start + gap) / fps
    for k, (name, y) in enumerate(fills.items()):
        ax.plot(inside, y, lw=1.3, ms=4, label=name, **series(k, markevery=max(gap // 6, 1)))
    ax.set_xlabel("time (s)")
    if title:
        ax.set_title(title, fontsize=10)
    plt.setp(ax.get_yticklabels(), fontsize=9)


def strike_predictions(ax, frames, truth, predictions, fps, title=None):
    """Predicted and true time to the next foot strike at every frame of a test part.

    Parameters
    ----------
    ax : matplotlib Axes
    frames : ndarray of int, shape (n,)
        The frames predicted from (:func:`vlmm.events.next_strike_predictions`).
    truth : ndarray, shape (n,)
        Frames to the next labelled strike, drawn thick and grey beneath.
    predictions : dict of str to ndarray, shape (n,)
        Each method's prediction in frames, one line each (:func:`~vlmm.study.plotting.figures.series` in order).
    fps : float
    title : str, optional
    """
    t_ms = 1000 / fps
    ax.plot(frames * t_ms / 1000, truth * t_ms, "-", color="k", lw=2.5, alpha=0.35, label="truth (labels)")
    for k, (label, p) in enumerate(predictions.items()):
        ax.plot(frames * t_ms / 1000, p * t_ms, lw=1.1, ms=4, label=label,
                **series(k, markevery=max(len(frames) // 12, 1)))
    ax.set_xlabel("test time (s)")
    ax.set_ylabel("time to the next foot strike (ms)")
    if title:
        ax.set_title(title)
    ax.legend(frameon=False)


def error_by_lead(ax, table, title=None):
    """Each method's mean absolute error against the true time to the strike.

    Parameters
    ----------
    ax : matplotlib Axes
    table : pandas.DataFrame
        :func:`vlmm.events.error_by_lead`: one row per lead-time bin, one column per method.
    title : str, optional
    """
    for k, column in enumerate(table.columns):
        ax.plot(table.index, table[column], ms=4, lw=1.2, label=column, **series(k))
    ax.set_xlabel("true time to the strike (ms)")
    ax.set_ylabel("mean absolute error (ms)")
    if title:
        ax.set_title(title)

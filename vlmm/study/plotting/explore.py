"""Interactive explorations for the course (notebooks 00 and 02): sliders that redraw a figure.

Each exploration is a plain function that draws the figure for one setting
(so a batch run, strict nbval and the static website store that figure), and
a ``*_sliders`` function that returns ipywidgets sliders driving it, or
prints one line where no person is looking: nbconvert and nbval run the
notebook with no front end, and a widget's stored repr would change from
run to run.
"""
import matplotlib.pyplot as plt
import numpy as np

from ..._checks import check_float, check_int
from ...prototypes import flicker
from ...vlmm import VLMM
from .. import experiments, paper
from ..data.sources import toy_routine
from .figures import draw_automaton, memory_histogram

#: The ε values of the primer's slider (0 keeps every context).
EPSILONS = (0.0, 1e-4, 3e-4, 1e-3, 3e-3, 0.01, 0.02, 0.03, 0.1, 0.3)
#: The λ values of notebook 02's slider.
LAMBDAS = (1.0, 3.0, 10.0, 30.0, 100.0)
NAMES = "ABCD"


def live_front_end():
    """True in a kernel a person drives (JupyterLab, Notebook, VS Code): those execute requests allow input."""
    try:
        kernel = get_ipython().kernel  # noqa: F821  (defined inside IPython only)
    except (NameError, AttributeError):
        return False
    return bool(kernel.get_parent().get("content", {}).get("allow_stdin"))


def primer(epsilon=0.02, max_memory=3, slip=0.05):
    """Notebook 00's exploration: the automaton (or its memory lengths) and held-out log-loss against ε.

    Trains on 30 repetitions of the toy routine A B C A B D with the given
    slip rate and scores 100 fresh repetitions, at every ε of :data:`EPSILONS`
    and at ``epsilon`` (any threshold >= 0: one off the slider's grid is
    added to the curve, and marked on it).
    """
    epsilon = check_float(epsilon, "epsilon", minimum=0.0)
    max_memory = check_int(max_memory, "max_memory", minimum=0)
    slip = check_float(slip, "slip", minimum=0.0)
    if slip >= 1:
        raise ValueError(f"slip must be a probability below 1, got {slip}")
    train = toy_routine(repeats=30, slip=slip, rng=np.random.default_rng(0))
    held_out = toy_routine(repeats=100, slip=slip, rng=np.random.default_rng(2))
    grid = sorted(set(EPSILONS) | {epsilon})
    loss = [VLMM(max_memory, eps).fit(train, n_symbols=4).log_loss(held_out) for eps in grid]
    m, here = VLMM(max_memory, epsilon).fit(train, n_symbols=4), grid.index(epsilon)
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 5), width_ratios=(1.25, 1))
    if m.n_states_ <= 20:
        draw_automaton(m, left, names=NAMES, min_prob=0.1)
    else:
        memory_histogram(left, m.memory_lengths(), max_memory)
    left.set_title(f"N = {max_memory}, ε = {epsilon:g}, slip = {slip:g}: {m.n_states_} states", fontsize=9)
    right.plot(range(len(grid)), loss, marker="o", color="0.6")
    right.plot(here, loss[here], "o", ms=10, color="C3")
    right.axhline(VLMM(1, 0.0).fit(train, n_symbols=4).log_loss(held_out), ls="--", color="0.3",
                  label="first order")
    right.set_xticks(range(len(grid)), [f"{e:g}" for e in grid], rotation=45)
    right.set(xlabel="ε", ylabel="held-out log-loss (bits/token)", title="held-out log-loss against ε")
    right.legend()
    fig.tight_layout()
    print(f"N = {max_memory}, ε = {epsilon:g}, slip = {slip:g}: {m.n_states_} states, {m.n_contexts_} contexts; "
          f"held-out log-loss {loss[here]:.3f} bits/token")
    plt.show()


def prototypes(dataset, n_prototypes=None, lam=None):
    """Notebook 02's exploration: what the number of prototypes and λ do to the token sequence and the VLMMs.

    Parameters
    ----------
    dataset : Dataset
        ``datasets.load(...)``.
    n_prototypes : int, optional
        Default: the data set's setting (:data:`vlmm.study.paper.SETTINGS`, the paper's).
    lam : float, optional
        λ; default: the data set's setting.

    Only the data set's own setting goes through the prototype cache
    (:func:`vlmm.study.experiments.prototypes_for`): each move of a slider is a
    one-off, computed afresh and not stored.
    """
    s = paper.SETTINGS[dataset.name]
    n_prototypes = s.n_prototypes if n_prototypes is None else check_int(n_prototypes, "n_prototypes", minimum=1)
    lam = s.lam if lam is None else check_float(lam, "lam", minimum=1e-12)
    p = experiments.prototypes_for(dataset, n_prototypes=n_prototypes, lam=lam,
                                   cache=(n_prototypes, lam) == (s.n_prototypes, s.lam))
    tokens = experiments.token_sequences(p, dataset.train)
    frames, n_tokens = sum(len(q) for q in dataset.train), sum(map(len, tokens))
    print(f"{n_prototypes} prototypes, λ = {lam:g}: {n_tokens} tokens ({frames / n_tokens:.1f} frames per token), "
          f"a→b→a {100 * flicker(tokens):.1f}%, λĊ holds "
          f"{100 * experiments.derivative_share(p, dataset.train):.0f}% of the variance of F")
    fig, axes = plt.subplots(1, 2, figsize=(8, 2.8), sharey=True)
    for ax, N in zip(axes, s.prototype_N):
        m = VLMM(N, paper.EPSILON).fit(tokens, n_symbols=n_prototypes)
        memory_histogram(ax, m.memory_lengths(), N, title=f"{dataset.name}, N = {N}: {m.n_states_} states")
    fig.tight_layout()
    plt.show()


def _sliders(function, message, **controls):
    if not live_front_end():
        print(message)
        return None
    import ipywidgets as widgets
    from IPython.display import display
    box = widgets.interactive(function, **{name: make(widgets) for name, make in controls.items()})
    display(box)
    return box


def primer_sliders():
    """Sliders for ε, N and the slip rate driving :func:`primer` (in a live notebook)."""
    return _sliders(
        primer, "Sliders for ε, N and the slip rate appear here when this notebook runs in Jupyter.",
        epsilon=lambda w: w.SelectionSlider(options=EPSILONS, value=0.02, description="ε", continuous_update=False),
        max_memory=lambda w: w.IntSlider(value=3, min=0, max=8, description="N", continuous_update=False),
        slip=lambda w: w.FloatSlider(value=0.05, min=0.0, max=0.3, step=0.01, description="slip",
                                     continuous_update=False))


def prototypes_sliders(dataset):
    """Sliders for the number of prototypes and λ driving :func:`prototypes` (in a live notebook)."""
    s = paper.SETTINGS[dataset.name]
    return _sliders(
        lambda n_prototypes, lam: prototypes(dataset, n_prototypes, lam),
        "Sliders for the number of prototypes and λ appear here when this notebook runs in Jupyter.",
        n_prototypes=lambda w: w.IntSlider(value=s.n_prototypes, min=10, max=200, description="prototypes",
                                           continuous_update=False),
        lam=lambda w: w.SelectionSlider(options=sorted(set(LAMBDAS) | {s.lam}), value=s.lam, description="λ",
                                        continuous_update=False))

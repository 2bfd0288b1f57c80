"""The recognition tasks that go past the paper's data (notebook 13): GunPoint and the order task.

Every choice is made on training data by the rules of
:data:`vlmm.study.comparison.TASK_RULES`, written and pinned before either task was run.

**GunPoint** (:data:`vlmm.study.data.datasets.SERIES`): each series is one
value per frame, so its configuration C is that value (d = 1) and the
augmented space of equation 2 is the value and its velocity (the central
difference). λ makes the two weigh the same: λ · sd(ẋ) = sd(x) over the
training frames. The prototypes are fitted on the training series, without
their classes; their number is chosen per memory N by cross-validated
accuracy on the training series (:func:`gunpoint_vlmm_choice`).

**Order task** (:mod:`vlmm.study.data.orders`): two routines of the same
movements in another order, named by a VLMM per routine on the markers data
set's own prototypes (:func:`order_task`).
"""
import numpy as np

from .. import PrototypeVLMM, Prototypes, recognition
from ..configuration import derivative
from . import comparison, experiments, paper
from .data import datasets, orders


def _epsilon(max_memory):
    return paper.EPSILON if max_memory > 1 else 0.0          # N <= 1: every context kept, as notebook 13 does


def gunpoint_lam(train):
    """λ with λ · sd(ẋ) = sd(x) over the frames of the training sequences (value and velocity weigh the same)."""
    x = np.concatenate([s.C for s in train])
    dx = np.concatenate([derivative(s.C) for s in train])
    return float(x.std() / dx.std())


def gunpoint_prototypes(train, n_prototypes, seed=0):
    """Prototypes of GunPoint training sequences (no labels): (x, λẋ), central differences, k-means seed ``seed``.

    Through :func:`vlmm.study.experiments.prototypes_for`'s cache: the folds of the choice and the three
    memories ask for the same prototypes again and again.
    """
    from types import SimpleNamespace
    setting = paper.Setting("gunpoint", lam=gunpoint_lam(train), n_prototypes=n_prototypes, window=None, horizon=0,
                            seed=seed, prototype_N=(), structured_N=())
    return experiments.prototypes_for(SimpleNamespace(train=train), setting)


def gunpoint_vlmm(train, max_memory, n_prototypes):
    """One prototype VLMM per class, on prototypes fitted on ``train`` (no labels), memory ``max_memory``."""
    protos = gunpoint_prototypes(train, n_prototypes)
    return recognition.MovementModels(lambda label: PrototypeVLMM(prototypes=protos, max_memory=max_memory,
                                                                  epsilon=_epsilon(max_memory))).fit(train)


def gunpoint_vlmm_choice(train, max_memory):
    """The number of prototypes for memory N, by :data:`comparison.GUNPOINT_FOLDS`-fold accuracy on ``train``.

    Returns
    -------
    table : pandas.DataFrame
        ``n_prototypes, accuracy``.
    chosen : int
        The fewest prototypes among the most accurate.
    """
    import pandas as pd
    table = pd.DataFrame([dict(n_prototypes=k, accuracy=recognition.heldout_accuracy(
        lambda fit, k=k: gunpoint_vlmm(fit, max_memory, k), train, comparison.GUNPOINT_FOLDS))
        for k in comparison.GUNPOINT_PROTOTYPES])
    return table, int(table.n_prototypes.iloc[int(np.argmax(table.accuracy.to_numpy()))])


def gunpoint_hmm(train):
    """The Gaussian HMM baseline per class on F = (x, λẋ), its states chosen on ``train`` (held-out likelihood).

    Returns the fitted MovementModels and the states chosen per class.
    """
    features = recognition.Features(Prototypes(lam=gunpoint_lam(train), window=None), n_components=2).fit(train)
    _, states = recognition.choose_hmm_states(features, train, candidates=comparison.GUNPOINT_HMM_STATES)
    models = recognition.MovementModels(
        lambda label: recognition.GaussianHMMModel(states[label], features)).fit(train)
    return models, states


def series_matrix(sequences):
    """The values of one-dimensional sequences of one length as X, shape (n, length), and their classes."""
    return np.vstack([s.C[:, 0] for s in sequences]), np.array([str(s.labels[0]) for s in sequences])


def order_task(seeds):
    """The routines of the order task made with ``seeds`` (:data:`comparison.MEMORY_ORDERS`, ...)."""
    variability = datasets.calibrated_variability("markers")
    return [s for seed in seeds for s in orders.routines(comparison.MEMORY_ORDERS, seed, comparison.MEMORY_PER_SEED,
                                                          comparison.MEMORY_CYCLES, variability)]


def classified_table(task, classified, reference="vlmm"):
    """Rows of ``fig12_recognition_tasks.csv``: accuracy, n and the paired counts against ``reference``.

    ``classified`` maps a method key of :data:`vlmm.recognition.METHODS` to a table with ``label`` and
    ``predicted`` columns over the same segments.
    """
    import pandas as pd
    ref = classified[reference]
    rows = []
    for key, r in classified.items():
        right, right_ref = (r.label == r.predicted).to_numpy(), (ref.label == ref.predicted).to_numpy()
        if not np.array_equal(r.label.to_numpy(), ref.label.to_numpy()):
            raise ValueError(f"{key} and {reference} must name the same segments, in the same order")
        rows.append(dict(task=task, method=recognition.METHODS[key], accuracy=round(float(right.mean()), 4),
                         n=len(r), vlmm_only=int(np.sum(right_ref & ~right)), method_only=int(np.sum(right & ~right_ref))))
    return pd.DataFrame(rows)

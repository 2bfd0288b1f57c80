"""Choosing a behaviour model's settings on training data only (beyond the paper).

The paper states its settings (λ, the number of prototypes, N) without saying
how they were found. For new data, such as the real recordings of notebook
09, we choose them by a rule that never looks at the test data: the training
part is split again in time (:func:`holdout`), the first ``fraction`` of
every training sequence fits a candidate model and the rest validates it, and
each candidate is scored by its mean prediction error E_T (equation 9,
averaged over T) on the validation frames (:func:`grid_search`). The setting
with the lowest score wins; ties go to the first in the grid, and
:func:`refit` fits it on all the training data (passing over settings whose
refitted model cannot be used). The derivative window comes first, by the
rule of notebook 02 (:func:`vlmm.prototypes.smallest_window`).

>>> import numpy as np
>>> from vlmm import PrototypeVLMM
>>> t = np.linspace(0, 24 * np.pi, 1200)
>>> C = 0.5 + 0.3 * np.column_stack([np.cos(t), np.sin(2 * t)])
>>> table, best, model = grid_search(lambda **s: PrototypeVLMM(lam=10, rng=0, n_init=1, **s),
...                                  [dict(n_prototypes=8), dict(n_prototypes=16)], C, horizon=10)
>>> list(table.columns), sorted(best), model.n_prototypes == best["n_prototypes"]
(['n_prototypes', 'mean_E', 'failed'], ['n_prototypes'], True)

The winner comes back fitted on the fitting part, so that a search over the
next setting can reuse its prototypes (``PrototypeVLMM(prototypes=model.prototypes_, ...)``)
instead of running k-means again.
"""
import numpy as np

from ._checks import check_float, check_int
from .prediction import as_sequences, predictor_error


def holdout(sequences, fraction=0.7):
    """Each sequence split in time: its first ``fraction`` of frames, and the rest.

    Parameters
    ----------
    sequences : ndarray, shape (n_frames, d), Sequence, or a list of them
    fraction : float
        Share of every sequence's frames that fits, in (0, 1).

    Returns
    -------
    fit, validate : list of ndarray, shape (n_fit, d) and (n_frames - n_fit, d)
    """
    fraction = check_float(fraction, "fraction")
    if not 0.0 < fraction < 1.0:
        raise ValueError(f"fraction must lie strictly between 0 and 1, got {fraction}")
    Cs = as_sequences(sequences)
    cuts = [int(round(fraction * C.shape[0])) for C in Cs]
    if min(min(cut, C.shape[0] - cut) for cut, C in zip(cuts, Cs)) < 2:
        raise ValueError("a sequence is too short to split: each part needs at least two frames")
    return [C[:cut] for C, cut in zip(Cs, cuts)], [C[cut:] for C, cut in zip(Cs, cuts)]


def grid_search(make, grid, sequences, horizon, fraction=0.7, n_samples=5, every=4, rng=0):
    """Score candidate settings by validation prediction error on training data.

    Parameters
    ----------
    make : callable
        ``make(**setting)`` returns an unfitted behaviour model
        (:class:`~vlmm.PrototypeVLMM` or :class:`~vlmm.StructuredModel`).
    grid : list of dict
        The candidate settings, in order of preference for ties.
    sequences : ndarray, Sequence, or a list of them
        Training data only: split by :func:`holdout`.
    horizon : int
        Largest T of E_T.
    fraction : float
        Share of each training sequence that fits (the rest validates).
    n_samples, every : int
        Continuations per frame and frame subsampling of the validation
        error (:func:`~vlmm.predictor_error`): a cheap estimate suffices to
        rank candidates.
    rng : int
        Seed of every candidate's validation error (the same for all, so that
        they are compared on the same random numbers as far as possible).

    Returns
    -------
    table : pandas.DataFrame
        One row per setting: its values, ``mean_E`` (NaN if the model could
        not be fitted) and ``failed`` (the error message, or "").
    best : dict
        The setting with the lowest ``mean_E``.
    model : behaviour model
        ``make(**best)`` fitted on the fitting part (the first ``fraction`` of
        each training sequence).

    Raises
    ------
    ValueError
        If the grid is empty or no setting could be fitted.
    """
    import pandas as pd

    if not grid:
        raise ValueError("grid is empty: give at least one setting")
    horizon = check_int(horizon, "horizon", minimum=1)
    fit, validate = holdout(sequences, fraction)
    rows, models = [], []
    for setting in grid:
        try:
            model = make(**setting).fit(fit)
            score = predictor_error(model, validate, horizon=horizon, n_samples=n_samples, rng=rng,
                                    every=every, progress=False).overall
            rows.append(dict(setting, mean_E=score, failed=""))
        except ValueError as exc:  # e.g. a structured model that finds fewer than two keys
            model = None
            rows.append(dict(setting, mean_E=np.nan, failed=str(exc)))
        models.append(model)
    table = pd.DataFrame(rows)
    if table["mean_E"].isna().all():
        raise ValueError(f"no setting of the grid could be fitted: {table['failed'].iloc[0]}")
    best = int(table["mean_E"].idxmin())
    return table, dict(grid[best]), models[best]


def refit(make, grid, table, sequences, usable=None):
    """Fit the best-scoring usable setting of a :func:`grid_search` on all the training data.

    Settings are tried in order of their validation score (ties: grid order);
    the first whose model, fitted on all of ``sequences``, fits without error
    and passes ``usable`` is returned.

    Parameters
    ----------
    make : callable
        As for :func:`grid_search`.
    grid : list of dict
        The grid that made ``table``.
    table : pandas.DataFrame
        :func:`grid_search`'s table (its ``mean_E`` column is used).
    sequences : ndarray, Sequence, or a list of them
        All the training data.
    usable : callable, optional
        ``usable(model)`` is False for a model that cannot be used.

    Returns
    -------
    setting : dict
    model : behaviour model
        Fitted on ``sequences``.

    Raises
    ------
    ValueError
        If no setting gives a usable model.
    """
    order = np.argsort(table["mean_E"].to_numpy(), kind="stable")
    for i in order[np.isfinite(table["mean_E"].to_numpy()[order])]:
        try:
            model = make(**grid[i]).fit(sequences)
        except ValueError:
            continue
        if usable is None or usable(model):
            return dict(grid[i]), model
    raise ValueError("no setting of the grid gives a usable model on all the training data")

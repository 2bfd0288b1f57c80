"""scikit-learn's estimator contract on the four models (tests/test_estimators.py).

The models inherit no scikit-learn class (``vlmm/_base.py`` says why: the
import budget) but follow its contract by its protocol, so its own tools and
checks apply. Of scikit-learn's 107 estimator checks, those that construct,
clone, inspect and set settings run here as they are (:data:`SKLEARN_CHECKS`).
The others fit a table ``X`` (n_samples, n_features) with targets ``y`` and
score predictions per row; a sequence model fits a list of sequences
(symbols, or configuration vectors over time) with no target, so they do not
apply. What they check that still matters for sequence models (fit returns
self and does not change a setting, refitting gives the same model, a model
survives pickling, an unfitted model refuses to be used) is tested below on
sequences.
"""
import copy
import pickle

import numpy as np
import pytest
import sklearn
from sklearn.base import clone
from sklearn.exceptions import NotFittedError as SklearnNotFittedError
from sklearn.utils import estimator_checks
from sklearn.utils.validation import check_is_fitted

import toy_behaviour as toy
from vlmm import VLMM, NotFittedError, Prototypes, PrototypeVLMM, StructuredModel

#: scikit-learn's checks that apply to models of sequences (the rest need a table X and targets y).
SKLEARN_CHECKS = ("check_estimator_cloneable", "check_estimator_repr", "check_no_attributes_set_in_init",
                  "check_parameters_default_constructible", "check_get_params_invariance", "check_set_params",
                  "check_do_not_raise_errors_in_init_or_set_params", "check_valid_tag_types",
                  "check_estimator_tags_renamed", "check_mixin_order")

TOKENS = [np.array([0, 1, 2, 0, 1, 2, 0, 2, 1, 0] * 6)]
TRAIN = [toy.routine(toy.TRAIN), toy.routine("ba")]


def _models():
    """(name, unfitted model with non-default settings, its training data) for each of the four."""
    return [("VLMM", VLMM(max_memory=3, epsilon="auto", cv=3), TOKENS),
            ("Prototypes", Prototypes(12, lam=toy.LAM, window=5, rng=0, n_init=2), TRAIN),
            ("PrototypeVLMM", PrototypeVLMM(n_prototypes=12, lam=toy.LAM, max_memory=3, rng=0, n_init=1), TRAIN),
            ("StructuredModel", StructuredModel(n_prototypes=25, lam=toy.LAM, max_memory="auto", rng=3,
                                                n_init=1), TRAIN)]


MODELS = _models()
IDS = [name for name, _, _ in MODELS]


@pytest.mark.parametrize("check", SKLEARN_CHECKS)
@pytest.mark.parametrize("name,model,data", MODELS, ids=IDS)
def test_scikit_learns_checks_that_apply(check, name, model, data):
    getattr(estimator_checks, check)(name, clone(model))


@pytest.mark.parametrize("name,model,data", MODELS, ids=IDS)
def test_clone_get_params_set_params(name, model, data):
    params = model.get_params(deep=False)
    twin = clone(model)
    assert type(twin) is type(model) and twin is not model
    assert twin.get_params(deep=False).keys() == params.keys()
    assert repr(twin) == repr(model) and repr(model).startswith(f"{name}(")
    twin.set_params(rng=5) if "rng" in params else twin.set_params(cv=4)
    assert model.get_params(deep=False) == params        # the original is untouched
    with pytest.raises(ValueError, match="is not a setting"):
        model.set_params(colour="red")


@pytest.mark.parametrize("name,model,data", MODELS, ids=IDS)
def test_fit_keeps_every_setting_and_refits_the_same(name, model, data):
    model = clone(model)
    before = copy.deepcopy(model.get_params(deep=False))
    assert model.fit(data) is model
    after = model.get_params(deep=False)
    assert after.keys() == before.keys()
    for key in before:
        assert repr(after[key]) == repr(before[key]), key   # "auto" stays "auto": the choice is in key_
    check_is_fitted(model)
    again = clone(model).fit(data)
    assert again.to_dict() == model.to_dict()
    assert pickle.loads(pickle.dumps(model)).to_dict() == model.to_dict()


@pytest.mark.parametrize("name,model,data", MODELS, ids=IDS)
def test_unfitted_models_raise_scikit_learns_not_fitted_error(name, model, data):
    model = clone(model)
    with pytest.raises(SklearnNotFittedError):
        check_is_fitted(model)
    with pytest.raises(SklearnNotFittedError, match="not fitted yet"):
        model.to_dict()
    assert issubclass(NotFittedError, SklearnNotFittedError)
    assert issubclass(NotFittedError, ValueError) and issubclass(NotFittedError, AttributeError)


def test_chosen_values_go_in_underscored_attributes_named_alike():
    vlmm = VLMM(max_memory=[1, 2, 3], epsilon="auto", cv=3).fit(TOKENS)
    pm = PrototypeVLMM(n_prototypes=12, lam=toy.LAM, max_memory=3, epsilon="auto", rng=0, n_init=1).fit(TRAIN)
    sm = StructuredModel(n_prototypes=25, lam=toy.LAM, max_memory="auto", rng=3, n_init=1).fit(TRAIN)
    assert vlmm.max_memory == [1, 2, 3] and vlmm.max_memory_ in (1, 2, 3)
    assert pm.epsilon == "auto" and pm.epsilon_ == pm.vlmm_.epsilon_ and pm.max_memory_ == 3
    assert sm.max_memory == "auto" and sm.max_memory_ == sm.key_model_.max_memory_
    for m in (vlmm, pm, sm):
        assert m.selection_["chosen"].sum() == 1
        assert list(m.selection_.columns)[:3] == ["max_memory", "epsilon", "bits_per_symbol"]
    assert not hasattr(VLMM(2, 0.0).fit(TOKENS), "selection_")


def test_the_old_names_warn_for_one_release():
    m = VLMM(2, 0.0).fit(TOKENS)
    for old in ("n_states", "n_symbols", "n_contexts", "n_leaves", "states", "start_probs"):
        with pytest.warns(FutureWarning, match=f"use {old}_"):
            value = getattr(m, old)
        assert np.array_equal(np.asarray(value, dtype=object), np.asarray(getattr(m, f"{old}_"), dtype=object))
    p = Prototypes(4, lam=1.0, rng=0).fit(np.random.default_rng(0).random((40, 2)))
    with pytest.warns(FutureWarning, match="vectors_"):
        assert p.vectors is p.vectors_


def test_a_setting_is_checked_by_fit_not_by_the_constructor():
    m = VLMM()
    m.max_memory = -3              # as a user might, or set_params does
    with pytest.raises(ValueError, match="max_memory must be >= 0"):
        m.fit(TOKENS)
    with pytest.raises(ValueError, match="n_init must be >= 1"):
        Prototypes(4, lam=1.0).set_params(n_init=0).fit(TRAIN)


def test_scikit_learn_is_imported_only_when_needed():
    assert sklearn.__version__     # here it is; tests/test_layout.py checks `import vlmm` does not load it

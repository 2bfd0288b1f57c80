"""The graded exercises' checkers (vlmm.course): a right answer passes, plausible wrong ones fail, clearly.

Each right answer is written by hand, as a student would, not by calling the
library function the checker compares with; each wrong one is a mistake a
student could plausibly make (the wrong logarithm, a missing factor or
normalisation, > for >=, a forgotten suffix or end case).
"""
from collections import Counter

import numpy as np
import pytest

from vlmm import course

# ----------------------------------------------------------- right answers


def delta_h(x, context, log=np.log, weight=True, shorter=lambda c: c[1:]):
    def nexts(u):
        return Counter(x[t] for t in range(len(u), len(x)) if tuple(x[t - len(u):t]) == tuple(u))
    aw, w = nexts(context), nexts(shorter(context))
    v_aw, v_w = sum(aw.values()), sum(w.values())
    kl = sum(n / v_aw * log((n / v_aw) / (w[a] / v_w)) for a, n in aw.items())
    return v_aw / len(x) * kl if weight else kl


def augment(C, lam, scale=True, ends="one-sided"):
    D = np.empty_like(C)
    D[1:-1] = (C[2:] - C[:-2]) / 2
    D[0], D[-1] = (C[1] - C[0], C[-1] - C[-2]) if ends == "one-sided" else (0, 0)
    return np.hstack([C, lam * D if scale else D])


def prune(dh, epsilon, keep=lambda v, e: v >= e, suffixes=True):
    kept = {()}
    for c, v in dh.items():
        if keep(v, epsilon):
            kept.update(c[i:] for i in range(len(c))) if suffixes else kept.add(c)
    return kept


def prediction_error(predicted, truth, norm=lambda e: np.linalg.norm(e, axis=-1), per_valid=True):
    err = norm(predicted - truth)
    valid = np.isfinite(err)
    n = valid.sum(axis=0) if per_valid else err.shape[0]
    return np.where(valid, err, 0).sum(axis=0) / n


def key_prototypes(speed, sequences, key_speed, centre=np.median, strict=False, order=True):
    occ, minima = np.zeros(speed.size), np.zeros(speed.size)
    for t in sequences:
        for i, p in enumerate(t):
            occ[p] += 1
            if 0 < i < len(t) - 1:
                lower = (lambda a, b: a < b) if strict else (lambda a, b: a <= b)
                minima[p] += lower(speed[p], speed[t[i - 1]]) and lower(speed[p], speed[t[i + 1]])
    keys = [p for p in range(speed.size)
            if occ[p] > 0 and minima[p] >= occ[p] / 2 and speed[p] < key_speed * centre(speed)]
    return sorted(keys, key=lambda p: speed[p]) if order else keys


def intervals(C, Cdot, factor=2.0, clip=True):
    step = np.sqrt(((C[1:] - C[:-1]) ** 2).sum(axis=1))
    speed = np.sqrt((Cdot ** 2).sum(axis=1))
    delta = factor * step / (speed[1:] + speed[:-1])
    return np.clip(delta, 0.1, 50.0) if clip else delta


def posterior(costs, template_probs, key_probs, normalise=True, likelihood=None):
    if likelihood is not None:
        like = likelihood(costs)
    elif len(costs) == 1 or costs.sum() == 0:
        like = np.ones(len(costs))
    else:
        like = 1 - costs / costs.sum()
    post = like * template_probs * key_probs
    return post / post.sum() if normalise else post


RIGHT = {"delta_h": delta_h, "augment": augment, "prune": prune, "prediction_error": prediction_error,
         "key_prototypes": key_prototypes, "intervals": intervals, "posterior": posterior}

WRONG = {
    "delta_h": {"log base 2": lambda x, c: delta_h(x, c, log=np.log2),
                "no weight P(aw)": lambda x, c: delta_h(x, c, weight=False),
                "drops the newest token": lambda x, c: delta_h(x, c, shorter=lambda u: u[:-1])},
    "augment": {"no λ": lambda C, lam: augment(C, lam, scale=False),
                "zero derivative at the ends": lambda C, lam: augment(C, lam, ends="zero"),
                "forward difference": lambda C, lam: np.hstack([C, lam * np.vstack([np.diff(C, axis=0),
                                                                                    C[-1:] - C[-2:-1]])])},
    "prune": {"> instead of >=": lambda dh, e: prune(dh, e, keep=lambda v, eps: v > eps),
              "no suffixes": lambda dh, e: prune(dh, e, suffixes=False),
              "no empty context": lambda dh, e: prune(dh, e) - {()}},
    "prediction_error": {"squared norm": lambda p, t: prediction_error(p, t, norm=lambda e: (e ** 2).sum(-1)),
                         "divides by every trial": lambda p, t: prediction_error(p, t, per_valid=False),
                         "mean absolute coordinate": lambda p, t: np.nanmean(np.abs(p - t), axis=(0, 2))},
    "key_prototypes": {"mean for median": lambda s, q, k: key_prototypes(s, q, k, centre=np.mean),
                       "strict local minimum": lambda s, q, k: key_prototypes(s, q, k, strict=True),
                       "not sorted by speed": lambda s, q, k: key_prototypes(s, q, k, order=False)},
    "intervals": {"no factor 2": lambda C, V: intervals(C, V, factor=1.0),
                  "not clipped": lambda C, V: intervals(C, V, clip=False)},
    "posterior": {"not normalised": lambda c, t, k: posterior(c, t, k, normalise=False),
                  "costs as likelihood": lambda c, t, k: posterior(c, t, k, likelihood=lambda x: x),
                  "no single-candidate case": lambda c, t, k: posterior(
                      c, t, k, likelihood=lambda x: 1 - x / x.sum())},
}

CHECKERS = {name: getattr(course, f"check_{name}") for name in RIGHT}


def test_every_checker_is_tested():
    assert sorted(CHECKERS) == sorted(WRONG) and sorted(course.__all__) == sorted(f"check_{n}" for n in RIGHT)


@pytest.mark.parametrize("name", RIGHT)
def test_a_right_answer_passes(name, capsys):
    CHECKERS[name](RIGHT[name])
    assert capsys.readouterr().out == f"{name}: all 20 hidden cases pass.\n"


@pytest.mark.parametrize("name, mistake", [(n, m) for n in WRONG for m in WRONG[n]])
def test_a_wrong_answer_fails_with_input_expected_got_and_a_hint(name, mistake, capsys):
    with pytest.raises(AssertionError) as err:
        CHECKERS[name](WRONG[name][mistake])
    message = str(err.value)
    assert message.startswith(f"{name} ") and "hidden case" in message
    assert all(part in message for part in ("input", "hint:")), message
    assert ("expected:" in message and "got:" in message) or "raised" in message, message
    assert capsys.readouterr().out == ""


@pytest.mark.parametrize("name", RIGHT)
def test_not_callable_is_a_type_error(name):
    with pytest.raises(TypeError, match=f"check_{name}\\({name}\\)"):
        CHECKERS[name](42)


@pytest.mark.parametrize("name", RIGHT)
def test_an_unfinished_function_is_left_to_the_caller(name):
    def unfinished(*args):
        raise NotImplementedError

    with pytest.raises(NotImplementedError):
        CHECKERS[name](unfinished)


def test_an_exception_in_the_student_code_is_reported_with_its_input():
    def broken(x, context):
        return {}[context]

    with pytest.raises(AssertionError, match=r"delta_h raised KeyError on hidden case 1 of 20: .*\n  input: +x = \["):
        course.check_delta_h(broken)


def test_a_wrong_shape_is_reported():
    with pytest.raises(AssertionError, match=r"expected: an array of shape \(\d+, \d+\)\n  got:      shape"):
        course.check_augment(lambda C, lam: C)


def test_the_hidden_cases_are_the_same_every_run():
    messages = []
    for _ in range(2):
        with pytest.raises(AssertionError) as err:
            course.check_posterior(WRONG["posterior"]["not normalised"])
        messages.append(str(err.value))
    assert messages[0] == messages[1]


def test_the_library_does_not_import_the_course():
    import subprocess
    import sys
    code = "import sys, vlmm, vlmm.structured, vlmm.study.plotting; print('vlmm.course' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout == "False\n"

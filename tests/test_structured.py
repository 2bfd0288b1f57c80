"""The structured behaviour model (Section 4): DTW, keys, templates, M_k, eq. 12-14."""
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from vlmm import StructuredModel, datasets, experiments, predictor_error
from vlmm.dtw import OpenEndDTW, dtw, pairwise
from vlmm.structured import key_prototypes, movement_blocks, order_fractions


def brute_dtw(cost):
    """The DTW recursion, cell by cell, straight from its definition."""
    n, m = cost.shape
    D = np.full((n + 1, m + 1), np.inf)
    D[0, 0] = 0.0
    for i in range(1, n + 1):
        for j in range(1, m + 1):
            D[i, j] = cost[i - 1, j - 1] + min(D[i - 1, j - 1], D[i - 1, j], D[i, j - 1])
    return D[1:, 1:]


@given(st.integers(1, 7), st.integers(1, 7), st.integers(0, 2**31))
def test_dtw_matches_brute_force(n, m, seed):
    rng = np.random.default_rng(seed)
    a, b = rng.normal(size=(n, 3)), rng.normal(size=(m, 3))
    cost = np.linalg.norm(a[:, None] - b[None], axis=2)
    assert dtw(a, b) == pytest.approx(brute_dtw(cost)[-1, -1], rel=1e-12)


def test_pairwise_matches_single_dtw(rng):
    table = rng.random((6, 6))
    table = table + table.T
    np.fill_diagonal(table, 0)
    seqs = [rng.integers(6, size=rng.integers(1, 9)) for _ in range(7)]
    D = pairwise(seqs, table)
    for i in range(7):
        for j in range(7):
            want = 0.0 if i == j else dtw(seqs[i], seqs[j], table) / (len(seqs[i]) + len(seqs[j]))
            assert D[i, j] == pytest.approx(want, rel=1e-12, abs=1e-15)


@given(st.integers(0, 2**31))
def test_open_end_incremental_equals_full_recomputation(seed):
    rng = np.random.default_rng(seed)
    table = rng.random((5, 5))
    templates = [rng.integers(5, size=rng.integers(1, 8)) for _ in range(3)]
    obs = rng.integers(5, size=9)
    aligner = OpenEndDTW(templates, table)
    for t in range(1, obs.size + 1):
        aligner.push(obs[t - 1])
        costs, xi = aligner.costs()
        for k, tpl in enumerate(templates):
            full = brute_dtw(table[tpl[:, None], obs[None, :t]])[:, -1]  # all prefixes ξ
            assert costs[k] == pytest.approx(full.min(), rel=1e-12, abs=1e-15)
            assert full[xi[k]] == pytest.approx(full.min(), rel=1e-12, abs=1e-15)
    # A copy goes on independently of the original.
    before = aligner.costs()[0].copy()
    branch = aligner.copy().push(0)
    assert branch.n_observed == aligner.n_observed + 1
    np.testing.assert_array_equal(aligner.costs()[0], before)


def test_key_prototypes_on_a_hand_made_speed_profile():
    # Prototype speeds: 0 and 3 are slow; 1, 2, 4 fast; 5 slow but never a local minimum.
    speed = np.array([0.1, 1.0, 1.2, 0.05, 0.9, 0.2])
    seqs = [np.array([0, 1, 2, 3, 4, 0, 1, 3, 2, 5, 5]),   # 5 at the end: no right neighbour
            np.array([5, 1, 3, 2, 0, 4, 3])]
    keys = key_prototypes(speed, seqs, key_speed=0.5)
    assert keys.tolist() == [3, 0]                    # slowest first
    assert key_prototypes(speed, seqs, key_speed=0.05).tolist() == []


@pytest.fixture(scope="module")
def fitted():
    ds = datasets.load("markers", regenerate=False)
    protos = experiments.prototypes_for(ds)
    return ds, StructuredModel(max_memory=4).fit(protos, ds.train)


def test_templates_and_probabilities(fitted):
    ds, sm = fitted
    assert sm.n_keys >= 2 and len(sm.atomic_behaviours) >= sm.n_keys
    for (i, j), ab in sm.atomic_behaviours.items():
        assert i != j
        assert ab.probs.sum() == pytest.approx(1.0)
        for tpl in ab.templates:
            assert sm.key_of[tpl[0]] == i and sm.key_of[tpl[-1]] == j
            assert (sm.key_of[tpl[1:-1]] < 0).all()     # no other key inside
            assert np.all(tpl[1:] != tpl[:-1])          # repeats removed


def test_generation_follows_the_high_level_model(fitted):
    ds, sm = fitted
    for seed in range(20):
        tokens, chosen = sm.generate_tokens(12, rng=seed, return_templates=True)
        assert (chosen < sm.n_templates).all()         # never a direct jump
        assert np.all(sm._tpl_to[chosen[:-1]] == sm._tpl_from[chosen[1:]])
        keys = np.concatenate([[sm._tpl_from[chosen[0]]], sm._tpl_to[chosen]])
        # M_k reads the key sequence without a single unseen event.
        state = 0
        for a, b in zip(keys[:-1], keys[1:]):
            state = sm.high_level.transition(state, int(a))
            assert sm.high_level.emission_probs(state)[b] > 0
        assert np.all(tokens[1:] != tokens[:-1])
    ml1 = sm.generate(100, rng=1, mode="ml", start=None)
    ml2 = sm.generate(100, rng=2, mode="ml", start=None)
    np.testing.assert_array_equal(ml1, ml2)


def test_posterior_equations_13_and_14(fitted):
    ds, sm = fitted
    key = int(np.argmax([c.size for c in sm._from_key]))
    cand = sm._from_key[key]
    costs = np.linspace(1.0, 2.0, cand.size)
    state = sm.high_level.state_index((key,))
    post, fallback = sm.posterior(state, key, costs)
    like = 1 - costs / costs.sum() if cand.size > 1 else np.ones(1)
    prior = sm._tpl_prob[cand] * sm.high_level.emission_probs(state)[sm._tpl_to[cand]]
    if (like * prior).max() >= sm.theta:
        assert not fallback
        np.testing.assert_allclose(post, like * prior / (like * prior).sum())
    # A prior of zero everywhere falls back to the likelihood alone.
    blind = StructuredModel(theta=2.0)
    blind.__dict__.update({k: v for k, v in sm.__dict__.items() if k != "theta"})
    post, fallback = blind.posterior(state, key, costs)
    assert fallback
    np.testing.assert_allclose(post, like / like.sum())


def test_order_fractions():
    routine = [("A", 4), ("S", 4), ("B", 4), ("S", 4)]
    good = [[("A", 2.0), ("S", 4.0), ("B", 4.1), ("S", 1.0)]]
    assert order_fractions(good, routine) == (1.0, 1.0, 3, 2)
    bad = [[("A", 1.0), ("B", 3.0), ("A", 4.0), ("S", 2.0)]]
    t, r, n, c = order_fractions(bad, routine)
    assert (t, r, n, c) == (pytest.approx(1 / 3), 0.5, 3, 2)


def test_structured_prediction_runs_and_refuses_bad_input(fitted):
    ds, sm = fitted
    C = ds.test[0].C[:200]
    err = predictor_error(sm, None, C, horizon=30, n_samples=4, rng=0)
    assert np.isfinite(err.mean).all() and (err.count > 0).all()
    blocks = movement_blocks(sm, *sm.generate(300, rng=1, return_templates=True), ds.train)
    assert all(lab in ("E1", "E2", "E3", "S") for lab, _ in blocks)
    with pytest.raises(ValueError, match="dimensions"):
        predictor_error(sm, None, C[:, :20], horizon=5)
    with pytest.raises(ValueError, match="likelihood"):
        StructuredModel(likelihood="best")
    with pytest.raises(RuntimeError, match="fit"):
        StructuredModel().generate(10)

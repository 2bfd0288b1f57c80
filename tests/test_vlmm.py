"""The VLMM of Section 3.1: toy example, brute-force oracle, properties, errors."""
import json
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import reference as ref
from vlmm import VLMM, NotFittedError
from vlmm.study.data.sources import ContextTreeSource

# ----------------------------------------------------------------- toy example
# The sequence 0 1 0 1 0 2 with N = 2, worked by hand.
#   v(()) = 6, next {0: 3, 1: 2, 2: 1}
#   v(0)  = 3, next {1: 2, 2: 1}      v(1) = 2, next {0: 2}   (2 precedes nothing)
#   v(10) = 2, next {1: 1, 2: 1}      v(01) = 2, next {0: 2}
#   ΔH(0, ())  = 3/6 [2/3 ln((2/3)/(2/6)) + 1/3 ln((1/3)/(1/6))] = ln(2)/2
#   ΔH(1, ())  = 2/6 [1 ln(1/(3/6))]                           = ln(2)/3
#   ΔH(10, 0)  = 2/6 [1/2 ln((1/2)/(2/3)) + 1/2 ln((1/2)/(1/3))] = ln(9/8)/6
#   ΔH(01, 1)  = 2/6 [1 ln(1/1)]                               = 0
TOY = [0, 1, 0, 1, 0, 2]
TOY_DH = {(0,): math.log(2) / 2, (1,): math.log(2) / 3,
          (1, 0): math.log(9 / 8) / 6, (0, 1): 0.0}


def test_toy_counts_and_delta_h():
    m = VLMM(max_memory=2, epsilon=0.0).fit(TOY)
    table = m.context_table().set_index("memory")
    assert table.loc[[()], "count"].item() == 6
    assert table.loc[[()], "next_counts"].item() == {0: 3, 1: 2, 2: 1}
    assert table.loc[[(0,)], "next_counts"].item() == {1: 2, 2: 1}
    assert table.loc[[(1, 0)], "next_counts"].item() == {1: 1, 2: 1}
    for ctx, dh in TOY_DH.items():
        assert table.loc[[ctx], "delta_h"].item() == pytest.approx(dh, abs=1e-15)
    assert m.states_ == [(), (0,), (1,), (1, 0), (0, 1)]
    assert m.n_states_ == 5 and m.n_contexts_ == 5


def test_toy_pruning_by_epsilon():
    # ε between ΔH(10, 0) = 0.0196 and ΔH(1, ()) = 0.231: only the length-1 contexts survive.
    m = VLMM(max_memory=2, epsilon=0.05).fit(TOY)
    assert m.states_ == [(), (0,), (1,)]
    # ε = 0.25 keeps only (0,): ΔH(1, ()) = 0.231 < 0.25 <= ΔH(0, ()) = 0.347.
    assert VLMM(max_memory=2, epsilon=0.25).fit(TOY).states_ == [(), (0,)]


def test_toy_automaton():
    m = VLMM(max_memory=2, epsilon=0.0).fit(TOY)
    s = {mem: i for i, mem in enumerate(m.states_)}
    np.testing.assert_allclose(m.emission_probs(s[()]), [3 / 6, 2 / 6, 1 / 6])
    np.testing.assert_allclose(m.emission_probs(s[(1, 0)]), [0, 1 / 2, 1 / 2])
    assert m.transition(s[(1, 0)], 1) == s[(0, 1)]
    assert m.transition(s[(0, 1)], 0) == s[(1, 0)]
    assert m.transition(s[(0,)], 2) == s[()]       # no state (2,): longest suffix is ()
    assert m.transition(s[(0, 1)], 2) == s[()]     # unseen event: back-off
    # π: tokens are emitted from (), (0), (01), (10), (01), (10).
    np.testing.assert_allclose(m.start_probs_, [1 / 6, 1 / 6, 0, 2 / 6, 2 / 6])
    # Recognition: 0 1 then 2 is unseen after (0 1): back to (), then 2, 2, 0.
    assert [m.states_[i] for i in m.recognise([0, 1, 2, 2, 0])] == [(0,), (0, 1), (), (), (0,)]


def test_toy_witten_bell_by_hand():
    m = VLMM(max_memory=2, epsilon=0.0).fit(TOY)
    # root: (3 + 3/3)/9; context 1: (2 + 3 * p_root)/3; context 01: (2 + p_1)/3
    p_root = 4 / 9
    p_1 = (2 + p_root) / 3
    p_01 = (2 + p_1) / 3
    assert m.predict_proba([0, 1])[0] == pytest.approx(p_01, rel=1e-12)


# ---------------------------------------------------------------------- oracle
def small_sequences(rng, n_symbols, lengths):
    # A sticky chain, so that long contexts repeat and some are significant.
    out = []
    for n in lengths:
        s = [int(rng.integers(n_symbols))]
        for _ in range(n - 1):
            s.append(s[-1] if rng.random() < 0.4 else int(rng.integers(n_symbols)))
        out.append(np.array(s))
    return out


@pytest.mark.parametrize("n_symbols,max_memory,epsilon", [
    (2, 4, 0.0), (3, 3, 0.0), (3, 5, 1e-3), (4, 6, 1e-2), (5, 2, 3e-3), (1, 3, 0.0)])
def test_matches_brute_force(rng, n_symbols, max_memory, epsilon):
    seqs = small_sequences(rng, n_symbols, [60, 35, 3])
    m = VLMM(max_memory, epsilon).fit(seqs, n_symbols=n_symbols)
    pst, nxt = ref.pst(seqs, max_memory, epsilon)
    table = m.context_table()
    assert set(table["memory"]) == pst
    for mem, count, counts, dh in table[["memory", "count", "next_counts", "delta_h"]].itertuples(index=False):
        assert counts == dict(nxt[mem]) and count == sum(nxt[mem].values())
        if mem:
            assert dh == pytest.approx(ref.delta_h(nxt, mem, sum(map(len, seqs))), rel=1e-9, abs=1e-15)
    Q = ref.states(pst)
    assert set(m.states_) == Q and len(m.states_) == len(Q) and m.states_[0] == ()
    for i, mem in enumerate(m.states_):
        ctx = ref.longest_suffix(mem, pst)
        total = sum(nxt[ctx].values())
        want = np.array([nxt[ctx][a] / total for a in range(n_symbols)])
        np.testing.assert_allclose(m.emission_probs(i), want, rtol=1e-12)
        for a in np.flatnonzero(want):
            assert m.states_[m.transition(i, a)] == ref.longest_suffix(mem + (int(a),), Q)
    for s in seqs:
        assert [m.states_[i] for i in m.recognise(s)] == ref.recognise(s, Q, pst, nxt, max_memory)
    probe = rng.integers(n_symbols, size=12)
    for t in range(len(probe)):
        p = m.predict_proba(probe[:t])
        for a in range(n_symbols):
            assert p[a] == pytest.approx(ref.witten_bell(probe[:t], pst, nxt, n_symbols, a), rel=1e-10)


def test_recognition_back_off_matches_reference(rng):
    train = small_sequences(rng, 4, [80])
    m = VLMM(max_memory=4, epsilon=0.0).fit(train, n_symbols=5)  # symbol 4 never seen
    pst, nxt = ref.pst(train, 4, 0.0)
    Q = ref.states(pst)
    for _ in range(20):
        probe = rng.integers(5, size=40)
        assert [m.states_[i] for i in m.recognise(probe)] == ref.recognise(probe, Q, pst, nxt, 4)


# ------------------------------------------------------------------ properties
sequences = st.lists(st.lists(st.integers(0, 3), min_size=1, max_size=40), min_size=1, max_size=3)


@given(sequences, st.integers(0, 6), st.sampled_from([0.0, 1e-4, 1e-2, 0.1]))
def test_distributions_and_transitions(seqs, max_memory, epsilon):
    m = VLMM(max_memory, epsilon).fit(seqs, n_symbols=4)
    assert m.start_probs_.sum() == pytest.approx(1) and (m.start_probs_ >= 0).all()
    Q = set(m.states_)
    assert () == m.states_[0] and len(Q) == m.n_states_
    assert all(len(q) <= max_memory for q in Q)
    for i, mem in enumerate(m.states_):
        g = m.emission_probs(i)
        assert g.sum() == pytest.approx(1) and (g >= 0).all()
        for a in np.flatnonzero(g):
            assert m.states_[m.transition(i, a)] == ref.longest_suffix(mem + (int(a),), Q)
    h = [v for s in seqs for v in s][:7]
    p = m.predict_proba(h)
    assert (p > 0).all() and p.sum() == pytest.approx(1, abs=1e-12)


@given(sequences, st.integers(0, 5))
def test_epsilon_zero_keeps_every_context(seqs, max_memory):
    m = VLMM(max_memory, 0.0).fit(seqs, n_symbols=4)
    observed = set(ref.context_counts(seqs, max_memory))
    assert set(m.context_table()["memory"]) == observed


@given(sequences, st.integers(0, 6))
def test_huge_epsilon_leaves_only_initial_state(seqs, max_memory):
    m = VLMM(max_memory, 1e9).fit(seqs, n_symbols=4)
    assert m.states_ == [()]
    assert VLMM(max_memory, math.inf).fit(seqs, n_symbols=4).states_ == [()]


@given(sequences, st.integers(0, 6), st.integers(0, 2**32 - 1))
def test_generation_is_reproducible(seqs, max_memory, seed):
    m = VLMM(max_memory, 0.0).fit(seqs, n_symbols=4)
    a = m.generate(30, rng=np.random.default_rng(seed))
    b = m.generate(30, rng=np.random.default_rng(seed))
    np.testing.assert_array_equal(a, b)
    ml1 = m.generate(30, rng=np.random.default_rng(seed), mode="ml")
    ml2 = m.generate(30, rng=np.random.default_rng(seed + 1), mode="ml")
    np.testing.assert_array_equal(ml1, ml2)


@given(sequences, st.integers(0, 6), st.sampled_from([0.0, 1e-3, 0.05]))
def test_generation_never_takes_a_zero_probability_transition(seqs, max_memory, epsilon):
    m = VLMM(max_memory, epsilon).fit(seqs, n_symbols=4)
    symbols, states = m.generate(60, rng=1, return_states=True)
    prev = np.concatenate([[states[0]], states[:-1]])
    # The first symbol is emitted from the start state, which generate chose.
    for q, a, nxt in zip(prev[1:], symbols[1:], states[1:]):
        assert m.emission_probs(q)[a] > 0
        assert m.transition(q, a) == nxt


@given(sequences, st.integers(0, 6), st.sampled_from([0.0, 1e-3, 0.05]))
def test_save_load_is_exact(tmp_path_factory, seqs, max_memory, epsilon):
    m = VLMM(max_memory, epsilon).fit(seqs, n_symbols=5)
    path = tmp_path_factory.mktemp("model") / "m.json"
    m.save(path)
    m2 = VLMM.load(path)
    assert m2.to_dict() == m.to_dict()
    assert m2.states_ == m.states_
    np.testing.assert_array_equal(m2.start_probs_, m.start_probs_)
    for i in range(m.n_states_):
        np.testing.assert_array_equal(m2.emission_probs(i), m.emission_probs(i))
    probe = [v for s in seqs for v in s]
    np.testing.assert_array_equal(m2.recognise(probe), m.recognise(probe))
    assert m2.log_loss(probe) == m.log_loss(probe)
    np.testing.assert_array_equal(m2.generate(20, rng=3), m.generate(20, rng=3))


def test_sampling_follows_the_emission_distribution():
    m = VLMM(1, 0.0).fit([0, 1, 0, 0, 2, 0, 1, 0, 0, 0, 2])
    s0 = m.state_index((0,))
    first = np.array([m.generate(1, rng=np.random.default_rng(k), start=s0)[0] for k in range(4000)])
    freq = np.bincount(first, minlength=3) / first.size
    np.testing.assert_allclose(freq, m.emission_probs(s0), atol=0.03)


# -------------------------------------------------------- known-source recovery
def test_recovers_the_source_context_tree_as_data_grows():
    # At fixed ε, noise makes deep contexts significant in small samples; as
    # data grows they disappear and the PST becomes exactly the source's tree.
    rng = np.random.default_rng(7)
    src = ContextTreeSource.random(n_symbols=3, depth=4, rng=rng, n_split=1, concentration=2.0)
    tree = {leaf[i:] for leaf in src.contexts for i in range(len(leaf) + 1)}
    spurious = []
    for n in (2_000, 20_000, 200_000):
        m = VLMM(max_memory=8, epsilon=2e-4).fit(src.generate(n // 10, rng=rng, n_sequences=10))
        pst = set(m.context_table()["memory"])
        spurious.append(len(pst - tree))
    assert spurious[0] > spurious[1] > spurious[2] == 0
    assert pst == tree


def test_log_loss_approaches_the_source_entropy():
    rng = np.random.default_rng(11)
    src = ContextTreeSource.random(n_symbols=4, depth=3, rng=rng)
    m = VLMM(max_memory=6, epsilon=1e-4).fit(src.generate(20_000, rng=rng, n_sequences=10))
    test = src.generate(50_000, rng=rng)
    assert m.log_loss(test) - src.log_loss(test) < 0.02


def test_large_alphabet():
    rng = np.random.default_rng(3)
    x = rng.integers(1500, size=20_000)
    m = VLMM(max_memory=3, epsilon=0.0).fit(x, n_symbols=2000)
    assert m.n_symbols_ == 2000
    assert m.n_contexts_ == len(ref.context_counts([x], 3))
    assert m.predict_proba(x[:5]).sum() == pytest.approx(1)
    assert m.emission_probs(0)[1999] == 0


def test_first_order_model_is_vlmm_n1_eps0(rng):
    x = rng.integers(5, size=300)
    m = VLMM(max_memory=1, epsilon=0.0).fit(x)
    assert sorted(m.states_) == [()] + [(a,) for a in range(5)]
    counts = np.zeros((5, 5))
    np.add.at(counts, (x[:-1], x[1:]), 1)
    for a in range(5):
        np.testing.assert_allclose(m.emission_probs(m.state_index((a,))), counts[a] / counts[a].sum())


# --------------------------------------------------------------- legal edges
def test_sequence_shorter_than_memory_and_one_symbol():
    m = VLMM(max_memory=10, epsilon=0.0).fit([[0, 0, 0], [0]])
    assert m.states_ == [(), (0,), (0, 0)]
    assert m.predict_proba([0, 0, 0]) == pytest.approx([1.0])
    assert m.generate(4, rng=0).tolist() == [0, 0, 0, 0]
    m0 = VLMM(max_memory=0, epsilon=0.0).fit([1, 2, 2])
    assert m0.states_ == [()] and m0.n_symbols_ == 3


def test_accepts_lists_tuples_and_arrays():
    a = VLMM(3, 0.0).fit([0, 1, 1, 0]).to_dict()
    assert VLMM(3, 0.0).fit(np.array([0, 1, 1, 0], dtype=np.uint8)).to_dict() == a
    assert VLMM(3, 0.0).fit([(0, 1, 1, 0)]).to_dict() == a


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize("kwargs,exc,match", [
    (dict(max_memory=-1), ValueError, "max_memory"),
    (dict(max_memory=2.5), TypeError, "max_memory"),
    (dict(max_memory=True), TypeError, "max_memory"),
    (dict(epsilon=-1e-3), ValueError, "epsilon"),
    (dict(epsilon=float("nan")), ValueError, "epsilon"),
    (dict(epsilon="0.1"), TypeError, "epsilon"),
])
def test_bad_parameters(kwargs, exc, match):
    model = VLMM(**kwargs)            # settings are stored as given (scikit-learn's convention) ...
    assert model.get_params()[next(iter(kwargs))] is next(iter(kwargs.values()))
    with pytest.raises(exc, match=match):
        model.fit([0, 1, 0, 1])       # ... and checked by fit


@pytest.mark.parametrize("seqs,exc,match", [
    ([], ValueError, "empty"),
    ([[]], ValueError, "empty"),
    (np.array([], dtype=int), ValueError, "empty"),
    ([0, -1, 2], ValueError, "negative"),
    ([0.0, 1.0], TypeError, "integers"),
    (np.array([0, np.nan]), TypeError, "integers"),
    (np.zeros((2, 3), dtype=int), ValueError, "1-D"),
    ("0101", TypeError, "string"),
    (["01", "10"], TypeError, "string"),
    ([[0, 1], 2], TypeError, "mixes"),
    ([True, False], TypeError, "integers"),
    (42, TypeError, "sequences"),
])
def test_bad_sequences(seqs, exc, match):
    with pytest.raises(exc, match=match):
        VLMM(2).fit(seqs)


def test_bad_use_after_fit():
    with pytest.raises(NotFittedError, match="fit"):
        VLMM(2).predict_proba([0])
    with pytest.raises(ValueError, match="fit"):
        VLMM(2).step([0], [0])
    with pytest.raises(AttributeError, match="fit"):
        VLMM(2).sample(3)
    with pytest.raises(ValueError, match="n_symbols"):
        VLMM(2).fit([0, 3], n_symbols=2)
    m = VLMM(2, 0.0).fit([0, 1, 2, 0, 1])
    with pytest.raises(ValueError, match="alphabet"):
        m.predict_proba([0, 3])
    with pytest.raises(ValueError, match="alphabet"):
        m.log_loss([0, 5])
    with pytest.raises(ValueError, match="alphabet"):
        m.recognise([7])
    with pytest.raises(ValueError, match="mode"):
        m.generate(5, mode="greedy")
    with pytest.raises(ValueError, match="state index"):
        m.emission_probs(m.n_states_)
    with pytest.raises(ValueError, match="state index"):
        m.transition(-1, 0)
    with pytest.raises(ValueError, match="alphabet"):
        m.transition(0, 3)
    with pytest.raises(ValueError, match="start"):
        m.generate(5, start=99)
    with pytest.raises(ValueError, match="not a state"):
        m.state_index((2, 2))
    with pytest.raises(TypeError, match="rng"):
        m.generate(5, rng="seed")


def test_bad_model_files(tmp_path):
    m = VLMM(2, 0.0).fit([0, 1, 2, 0, 1])
    path = tmp_path / "m.json"
    m.save(path)
    text = path.read_text()
    path.write_text(text[: len(text) // 2])
    with pytest.raises(ValueError, match="truncated or not JSON"):
        VLMM.load(path)
    good = json.loads(text)
    for change, match in [
        (lambda d: d.update(format="other"), "format"),
        (lambda d: d.update(version=99), "version"),
        (lambda d: d.pop("contexts"), "contexts"),
        (lambda d: d["contexts"].append([[1, 1, 1, 1], [0], [1]]), "longer than max_memory"),
        (lambda d: d["contexts"].pop(1), "no parent"),
        (lambda d: d["contexts"][4].__setitem__(2, [5]), "more often than its parent"),
        (lambda d: d["contexts"][1].__setitem__(2, [-1]), "positive integer counts"),
        (lambda d: d["contexts"][1].__setitem__(1, [9]), "alphabet"),
        (lambda d: d["contexts"].__setitem__(1, [[0], [0, 1, 2], [2, 2, 1]]),
         "less often than its extensions"),
    ]:
        bad = json.loads(text)
        change(bad)
        path.write_text(json.dumps(bad))
        with pytest.raises(ValueError, match=match):
            VLMM.load(path)
    assert VLMM.from_dict(good).to_dict() == m.to_dict()

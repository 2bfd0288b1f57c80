"""ε chosen by cross-validation, and Kneser-Ney smoothing: by hand, brute-force oracles, properties, errors."""
import json
from collections import Counter

import numpy as np
import pandas as pd
import pytest
from hypothesis import given
from hypothesis import strategies as st

import reference as ref
from vlmm import VLMM
from vlmm import selection as sel
from vlmm.study.data.sources import ContextTreeSource
from vlmm.counting import assemble, count_levels, count_prefix_tree, prune


# ------------------------------------------------- brute-force Kneser-Ney
def kn_discounts_ref(values):
    """Chen and Goodman's D1, D2, D3+ from a list of counts (the rule of ``selection.kn_discounts``)."""
    n = Counter(v for v in values if 1 <= v <= 4)
    Y = n[1] / (n[1] + 2 * n[2]) if n[1] else 0.5
    D = [0.0]
    for k in (1, 2, 3):
        d = min(k - (k + 1) * Y * n[k + 1] / n[k] if n[k] else Y, k)
        D.append(d if d > 0 else Y)
    return D


def kneser_ney_ref(history, pst, nxt, n_symbols, a):
    """Interpolated Kneser-Ney P(a | history) along the matching PST context, from the definitions.

    The matching context predicts from its counts v(w a); each shorter one on
    its suffix chain from continuation counts N1+(•w a) = #{b : v(b w a) > 0}.
    Discounts per depth from the count-of-counts of the PST's counts, and of
    the continuation counts of its contexts that have an extension in the PST.
    """
    inner = {w[1:] for w in pst if w}
    cont = {w: Counter({s: sum(nxt.get((b,) + w, {}).get(s, 0) > 0 for b in range(n_symbols))
                        for s in range(n_symbols)}) for w in inner}
    cont = {w: +c for w, c in cont.items()}  # drop zeros
    ctx = ref.longest_suffix(tuple(history), pst)
    p = 1.0 / n_symbols
    for n in range(len(ctx) + 1):
        w = ctx[len(ctx) - n:]
        if n == len(ctx):
            counts = nxt[w]
            D = kn_discounts_ref([v for u in pst if len(u) == n for v in nxt[u].values()])
        else:
            counts = cont[w]
            D = kn_discounts_ref([v for u in inner if len(u) == n for v in cont[u].values()])
        total = sum(counts.values())
        mass = sum(D[min(v, 3)] for v in counts.values())
        c = counts.get(a, 0)
        p = (max(c - D[min(c, 3)], 0) + mass * p) / total
    return p


def sticky(rng, n_symbols, lengths):
    """A sticky chain, so that long contexts repeat and some are significant."""
    out = []
    for n in lengths:
        s = [int(rng.integers(n_symbols))]
        for _ in range(n - 1):
            s.append(s[-1] if rng.random() < 0.4 else int(rng.integers(n_symbols)))
        out.append(np.array(s))
    return out


# ---------------------------------------------------------- Kneser-Ney
TOY = [0, 1, 0, 1, 0, 2]


def test_toy_kneser_ney_by_hand():
    # The toy of test_vlmm.py, N = 2, ε = 0: every context is in the PST.
    # Raw counts: () {0: 3, 1: 2, 2: 1}; (0) {1: 2, 2: 1}; (1) {0: 2}; (10) {1: 1, 2: 1}; (01) {0: 2}.
    # Continuation counts: () {0: 1, 1: 1, 2: 1} (0 after 1; 1 and 2 after 0), (0) {1: 1, 2: 1}.
    # Depth 0 raw count-of-counts n1 = n2 = n3 = 1: Y = 1/3, D1 = 1/3, D2 = 1, D3 = 3.
    # Depth 2 raw n1 = 2, n2 = 1: Y = 1/2, D1 = 1/2, D2 = 2. Continuation: all counts 1, D = 1.
    m = VLMM(max_memory=2, epsilon=0.0, smoothing="kneser-ney").fit(TOY)
    # Empty history: (max(c - D, 0) + (D1 + D2 + D3) / 3) / 6, with D1 + D2 + D3 = 13/3.
    np.testing.assert_allclose(m.predict_proba([]), [13 / 54, 22 / 54, 19 / 54], rtol=1e-12)
    # After 1 0: top (10): (max(c - 1/2, 0) + 1 * q(0)) / 2; q(0) = q(()) = (0 + 2 * 1/3... ) = 1/3
    # for symbols 1, 2 and (0 + 2 * 1/3) / 2 = 1/3 for 0 too, so P = (1/2 + 1/3)/2, (1/2 + 1/3)/2, (1/3)/2.
    np.testing.assert_allclose(m.predict_proba([1, 0]), [1 / 6, 5 / 12, 5 / 12], rtol=1e-12)


@pytest.mark.parametrize("n_symbols,max_memory,epsilon", [
    (2, 4, 0.0), (3, 3, 0.0), (3, 5, 1e-3), (4, 6, 1e-2), (5, 2, 3e-3), (1, 3, 0.0)])
def test_kneser_ney_matches_brute_force(rng, n_symbols, max_memory, epsilon):
    seqs = sticky(rng, n_symbols, [60, 35, 3])
    m = VLMM(max_memory, epsilon, smoothing="kneser-ney").fit(seqs, n_symbols=n_symbols)
    pst, nxt = ref.pst(seqs, max_memory, epsilon)
    assert set(m.context_table()["memory"]) == pst
    probe = rng.integers(n_symbols, size=14)
    bits = 0.0
    for t in range(len(probe)):
        p = m.predict_proba(probe[:t])
        want = [kneser_ney_ref(probe[:t], pst, nxt, n_symbols, a) for a in range(n_symbols)]
        np.testing.assert_allclose(p, want, rtol=1e-10)
        bits -= np.log2(want[probe[t]])
    assert m.log_loss(probe) == pytest.approx(bits / len(probe), rel=1e-10)


sequences = st.lists(st.lists(st.integers(0, 3), min_size=1, max_size=40), min_size=1, max_size=3)


@given(sequences, st.integers(0, 6), st.sampled_from([0.0, 1e-3, 0.05]),
       st.lists(st.integers(0, 4), max_size=8))
def test_kneser_ney_is_a_proper_distribution(seqs, max_memory, epsilon, history):
    m = VLMM(max_memory, epsilon, smoothing="kneser-ney").fit(seqs, n_symbols=5)  # symbol 4 unseen
    for h in (history, [v for s in seqs for v in s][:7]):
        p = m.predict_proba(h)
        assert (p > 0).all() and p.sum() == pytest.approx(1, abs=1e-12)


@given(st.lists(st.integers(0, 50), min_size=5, max_size=5))
def test_discounts_lie_in_zero_to_k(n):
    D = sel.kn_discounts(n)
    assert D[0] == 0 and all(0 < D[k] <= k for k in (1, 2, 3))
    assert D.tolist() == pytest.approx(kn_discounts_ref([k for k in range(1, 5) for _ in range(n[k])]))


def test_kneser_ney_beats_witten_bell_on_text_like_data():
    # Many distinct contexts, each seen a few times: where continuation counts help.
    rng = np.random.default_rng(4)
    words = [rng.integers(12, size=rng.integers(2, 7)) for _ in range(60)]
    text = np.concatenate([words[i] for i in rng.zipf(1.3, size=4000) % 60])
    train, test = text[:15000], text[15000:]
    wb = VLMM(6, 0.0).fit(train, n_symbols=12).log_loss(test)
    kn = VLMM(6, 0.0, smoothing="kneser-ney").fit(train, n_symbols=12).log_loss(test)
    assert kn < wb


# ------------------------------------------------- counting once, pruning many times
@given(sequences, st.integers(0, 6), st.sampled_from([1e-4, 1e-3, 1e-2, 0.05]))
def test_counting_at_zero_then_pruning_equals_counting_at_epsilon(seqs, max_memory, epsilon):
    seqs = [np.array(s) for s in seqs]
    levels = count_levels(seqs, 4, max_memory, 0.0)
    for N in range(max_memory + 1):
        want = count_prefix_tree(seqs, 4, N, epsilon)
        got = assemble(levels, prune(levels, epsilon, N), 4)
        assert want.keys() == got.keys()
        for key in want:
            np.testing.assert_array_equal(got[key], want[key], err_msg=key)


def assert_folds_match_fits_from_scratch(seqs, n_symbols, max_memory, grid, cv):
    """Every fold's counts, pruned at every (N, ε), equal a fit from scratch on its training pieces."""
    lengths = [s.size for s in seqs]
    pieces = ref.fold_sequences(seqs, cv)
    v_folds = [sum(t.size for t in train) for train, _ in pieces]
    levels = sel.count_for_folds(seqs, n_symbols, max_memory, min(grid), v_folds)
    for (start, stop), (train, _), v in zip(sel.fold_ranges(lengths, cv), pieces, v_folds):
        fold = sel.fold_levels(levels, start, stop, v)
        for eps in grid:
            for N in range(max_memory + 1):
                want = count_prefix_tree(train, n_symbols, N, eps)
                got = assemble(fold, prune(fold, eps, N), n_symbols)
                for key in want:
                    np.testing.assert_array_equal(got[key], want[key], err_msg=f"{key} at {eps}, N={N}")


@pytest.mark.parametrize("lengths,cv", [([60, 50, 40, 30, 20, 10], 3), ([300], 4), ([90, 70], 5)])
def test_fold_pruning_equals_fit_from_scratch(rng, lengths, cv):
    seqs = sticky(rng, 3, lengths)
    assert_folds_match_fits_from_scratch(seqs, 3, 5, [0.0, 1e-3, 3e-3, 1e-2], cv)
    assert_folds_match_fits_from_scratch(seqs, 3, 5, [2e-3, 5e-3, 2e-2], cv)


def test_fold_pruning_equals_fit_from_scratch_on_a_source():
    # Enough data that the counting bound drops positions at every threshold.
    rng = np.random.default_rng(3)
    src = ContextTreeSource.random(4, 4, rng)
    assert_folds_match_fits_from_scratch(src.generate(2000, rng=rng, n_sequences=6), 4, 7, [2e-4, 1e-3], 3)
    assert_folds_match_fits_from_scratch([src.generate(9000, rng=rng)], 4, 7, [2e-4, 1e-3], 5)


@given(st.lists(st.lists(st.integers(0, 2), min_size=1, max_size=30), min_size=1, max_size=5),
       st.integers(2, 4), st.integers(0, 4))
def test_fold_pruning_property(seqs, cv, max_memory):
    seqs = [np.array(s) for s in seqs]
    if sum(s.size for s in seqs) < cv:
        return
    assert_folds_match_fits_from_scratch(seqs, 3, max_memory, [0.0, 1e-2, 5e-2], cv)


@pytest.mark.parametrize("smoothing", ["witten-bell", "kneser-ney"])
@pytest.mark.parametrize("lengths,cv", [([60, 50, 40, 30, 20, 10], 3), ([300], 4), ([90, 70], 5)])
def test_cross_validated_loss_equals_fits_from_scratch(rng, smoothing, lengths, cv):
    seqs = sticky(rng, 3, lengths)
    grid = [0.0, 1e-3, 3e-3, 1e-2, 3e-2]
    table, _ = sel.cross_validate(seqs, 3, [2, 5], grid, cv, smoothing)
    pieces = ref.fold_sequences(seqs, cv)
    total = sum(lengths)
    for row in table.itertuples():
        bits = 0.0
        for train, test in pieces:
            m = VLMM(row.max_memory, row.epsilon, smoothing=smoothing).fit(train, n_symbols=3)
            bits += m.log_loss(test) * sum(t.size for t in test)
        assert row.bits_per_symbol == pytest.approx(bits / total, abs=1e-12)
        assert row.n_contexts == VLMM(row.max_memory, row.epsilon).fit(seqs, n_symbols=3).n_contexts_
    best = table.loc[table["chosen"]].iloc[0]
    assert best.bits_per_symbol == table["bits_per_symbol"].min()


def test_folds_partition_the_tokens():
    seqs = [np.arange(7), np.arange(3), np.arange(5)]
    for cv in (2, 3, 5):
        pieces = ref.fold_sequences(seqs, cv)
        held = np.concatenate([np.concatenate(test) for _, test in pieces])
        assert held.size == 15 and len(pieces) == cv
        for train, test in pieces:
            assert sum(t.size for t in train) + sum(t.size for t in test) == 15
    # At least as many sequences as folds: whole sequences, split in order.
    assert [len(test) for _, test in ref.fold_sequences(seqs, 3)] == [1, 1, 1]
    assert [len(test) for _, test in ref.fold_sequences(seqs, 2)] == [2, 1]
    # One sequence: contiguous blocks; the training parts around a block are separate sequences.
    train, test = ref.fold_sequences([np.arange(10)], 5)[2]
    assert [t.tolist() for t in test] == [[4, 5]]
    assert [t.tolist() for t in train] == [[0, 1, 2, 3], [6, 7, 8, 9]]


# ---------------------------------------------------------------- epsilon="auto"
def source_data(n, n_sequences=10, seed=2):
    rng = np.random.default_rng(seed)
    src = ContextTreeSource.random(4, 4, rng, concentration=0.5)
    return src.generate(n // n_sequences, rng=rng, n_sequences=n_sequences)


def test_auto_fits_all_the_data_at_the_chosen_epsilon():
    seqs = source_data(20_000)
    auto = VLMM(max_memory=8, epsilon="auto").fit(seqs)
    assert auto.epsilon == "auto" and auto.selection_["chosen"].sum() == 1
    chosen = auto.selection_.loc[auto.selection_["chosen"]].iloc[0]
    assert auto.epsilon_ == chosen.epsilon and chosen.max_memory == 8
    plain = VLMM(8, auto.epsilon_).fit(seqs)
    drop = ("selected_from", "cv", "selection")
    assert {k: v for k, v in auto.to_dict().items() if k not in drop} == plain.to_dict()
    assert list(auto.selection_["epsilon"]) == list(sel.EPSILONS)
    assert repr(auto).startswith("VLMM(max_memory=8, epsilon='auto'")


def test_auto_searches_coarse_to_fine():
    seqs = source_data(65_000)
    grid = VLMM(8, list(sel.EPSILONS)).fit(seqs).selection_       # an explicit grid: every value
    auto = VLMM(8, "auto").fit(seqs).selection_
    assert grid["bits_per_symbol"].notna().all()
    cheap = auto["epsilon"] * 52_000 >= sel.STAGE_GAIN             # each fold trains on 52k tokens
    evaluated = auto["bits_per_symbol"].notna()
    # The loss rose below the best cheap threshold, so the costly ones were not counted.
    assert (evaluated == cheap).all() and not evaluated.all()
    np.testing.assert_allclose(auto.loc[evaluated, "bits_per_symbol"], grid.loc[evaluated, "bits_per_symbol"],
                               rtol=1e-12)
    assert auto.loc[auto["chosen"], "epsilon"].item() == grid.loc[grid["chosen"], "epsilon"].item()
    # Data a long memory predicts exactly: the loss is still falling at the smallest cheap ε
    # (3e-3 here), so the second stage runs; equal losses go to the larger ε.
    period = np.random.default_rng(0).integers(4, size=40)
    deep = VLMM(8, "auto").fit([np.tile(period, 150)]).selection_
    assert deep["bits_per_symbol"].notna().all() and deep.loc[deep["chosen"], "epsilon"].item() == 3e-3


def test_select_chooses_memory_and_epsilon():
    seqs = source_data(20_000)
    grid = [1e-4, 3e-4, 1e-3, 3e-3]
    model = VLMM.select(seqs, max_memory=[1, 2, 4, 8], epsilon=grid, cv=4)
    table = model.selection_
    assert len(table) == 16 and table["chosen"].sum() == 1
    chosen = table.loc[table["chosen"]].iloc[0]
    assert (model.max_memory_, model.epsilon_) == (chosen.max_memory, chosen.epsilon)
    assert model.max_memory == [1, 2, 4, 8] and model.epsilon == grid   # the settings stay as given
    assert chosen.bits_per_symbol == table["bits_per_symbol"].min()
    assert table.loc[table["max_memory"] == 1, "bits_per_symbol"].min() > chosen.bits_per_symbol
    # Refitting chooses ε again at the chosen N: the same model.
    refit = VLMM(model.max_memory_, model.epsilon, cv=4).fit(seqs)
    assert refit.to_dict()["contexts"] == model.to_dict()["contexts"] and refit.epsilon_ == model.epsilon_
    # Refitting the same settings (both grids) chooses the same pair: the same model.
    again = VLMM(**model.get_params()).fit(seqs)
    assert again.to_dict() == model.to_dict()


@pytest.mark.parametrize("smoothing", ["witten-bell", "kneser-ney"])
def test_auto_model_saves_loads_and_refits_the_same(tmp_path, smoothing):
    seqs = source_data(8_000, n_sequences=4)
    m = VLMM(6, "auto", smoothing=smoothing, cv=3).fit(seqs)
    path = tmp_path / "auto.json"
    m.save(path)
    m2 = VLMM.load(path)
    assert m2.to_dict() == m.to_dict()
    assert (m2.epsilon, m2.epsilon_, m2.cv, m2.smoothing) == ("auto", m.epsilon_, 3, smoothing)
    pd.testing.assert_frame_equal(m2.selection_, m.selection_)
    probe = np.concatenate(seqs)[:500]
    assert m2.log_loss(probe) == m.log_loss(probe)
    assert m2.fit(seqs).to_dict() == m.to_dict()   # a refit gives the same model


@given(sequences, st.integers(0, 6), st.sampled_from([0.0, 1e-3, 0.05]))
def test_kneser_ney_save_load_is_exact(tmp_path_factory, seqs, max_memory, epsilon):
    m = VLMM(max_memory, epsilon, smoothing="kneser-ney").fit(seqs, n_symbols=5)
    path = tmp_path_factory.mktemp("model") / "m.json"
    m.save(path)
    m2 = VLMM.load(path)
    assert m2.to_dict() == m.to_dict()
    probe = [v for s in seqs for v in s]
    assert m2.log_loss(probe) == m.log_loss(probe)


def test_version_2_files_still_load():
    m = VLMM(2, 0.0).fit([0, 1, 2, 0, 1])
    old = {k: v for k, v in m.to_dict().items() if k != "smoothing"}
    old["version"] = 2
    loaded = VLMM.from_dict(old)
    assert loaded.smoothing == "witten-bell" and loaded.to_dict() == m.to_dict()


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize("kwargs,exc,match", [
    (dict(epsilon="fast"), TypeError, "epsilon must be a number >= 0, 'auto'"),
    (dict(epsilon=[1e-4, -1e-3]), ValueError, r"epsilon\[1\] must be >= 0"),
    (dict(epsilon=[1e-4, float("inf")]), ValueError, r"epsilon\[1\] must be finite"),
    (dict(epsilon=[]), ValueError, "empty grid"),
    (dict(epsilon=["1e-4"]), TypeError, r"epsilon\[0\]"),
    (dict(cv=1), ValueError, "cv must be >= 2"),
    (dict(cv=2.5), TypeError, "cv"),
    (dict(smoothing="kn"), ValueError, "smoothing must be one of"),
    (dict(smoothing=None), ValueError, "smoothing"),
])
def test_bad_selection_parameters(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        VLMM(**kwargs).fit([0, 1, 0, 1, 1, 0, 1, 0, 0, 1])


def test_bad_selection_use():
    with pytest.raises(ValueError, match="cv=5 folds need at least 5 tokens, got 4"):
        VLMM(2, "auto").fit([[0, 1], [1, 0]])
    with pytest.raises(ValueError, match="epsilon must be 'auto' or a list"):
        VLMM.select([0, 1, 0, 1, 1, 0], max_memory=[1, 2], epsilon=1e-3)
    with pytest.raises(ValueError, match="max_memory is an empty grid"):
        VLMM.select([0, 1, 0, 1, 1, 0], max_memory=[])
    with pytest.raises(ValueError, match="max_memory must be >= 0"):
        VLMM.select([0, 1, 0, 1, 1, 0], max_memory=[2, -1])


def test_bad_kneser_ney_files(tmp_path):
    m = VLMM(2, 0.0, smoothing="kneser-ney").fit([0, 1, 2, 0, 1, 1, 0])
    text = json.dumps(m.to_dict())
    for change, match in [
        (lambda d: d["contexts"][1].__setitem__(3, [-1] * len(d["contexts"][1][1])), "continuation counts"),
        (lambda d: d["contexts"][0].__setitem__(3, [0] * len(d["contexts"][0][1])),
         "positive continuation counts"),
        (lambda d: d["contexts"][1].pop(), "not enough values"),
        (lambda d: d.update(smoothing="good-turing"), "smoothing"),
        (lambda d: d.update(selected_from="auto", cv=5, selection=[]), "selection"),
    ]:
        bad = json.loads(text)
        change(bad)
        with pytest.raises(ValueError, match=match):
            VLMM.from_dict(bad)


@pytest.mark.parametrize("n_tokens, n_pairs", [(1000, 10), (1000, 5000), (50, 3), (1, 1)])
def test_grouping_by_counting_is_np_unique(n_tokens, n_pairs):
    pair = np.random.default_rng(n_tokens + n_pairs).integers(0, n_pairs, n_tokens)
    expected = np.unique(pair, return_index=True, return_inverse=True, return_counts=True)
    for got, want in zip(sel.group_pairs(pair, n_pairs), expected):
        np.testing.assert_array_equal(got, want.reshape(-1))

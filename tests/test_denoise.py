"""Event-level grammar denoising (esec.denoise): a column is kept or replaced as a whole."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from esec.chain import Chain, row_index
from esec.denoise import (
    CausalDenoiser,
    _pair_ok,
    _vocabulary_fix,
    denoise_chain,
    detect_cells,
)
from esec.errors import ChainError, ParameterError
from esec.grammar import Grammar, learned_grammar
from esec.library import library_chains, load_library
from esec.params import Params
from esec.symbols import Aspect, Symbol


@pytest.fixture(scope="module")
def grammar() -> Grammar:
    return Grammar().fit(library_chains())


def _blip(chain: Chain, after: int, row: int, sym: Symbol, frames: list[int]) -> Chain:
    """``chain`` (timed by ``frames``) with a one-frame column inserted after column
    ``after``: the same symbols with ``row`` set to ``sym``."""
    m = chain.matrix
    col = m[:, after].copy()
    col[row] = int(sym)
    out = np.concatenate((m[:, : after + 1], col[:, None], m[:, after + 1:]), axis=1)
    # the inserted column starts one frame before the next event
    f = [*frames[: after + 1], frames[after + 1] - 1, *frames[after + 1:]]
    return Chain(out, tuple(f), name=chain.name)


def _push_with_a_static_blip() -> Chain:
    """The library's push, one event a second at 30 fps, with a one-frame H,1 To (a static
    relation that keeps eq. 13: ArT -> To while touching) after its third column."""
    chain = load_library()["push"].chain
    frames = [0, 30, 60, 90, 120, 150]
    ss = row_index(Aspect.STATIC, ("H", "1"))
    return _blip(Chain(chain.matrix, tuple(frames)), 2, ss, Symbol.To, frames)


def test_clean_library_chains_stay_as_they_are(grammar: Grammar) -> None:
    # The thesis reports FPR = 0: on the chains the grammar was learned from, nothing is
    # flagged and nothing changes.
    for chain in library_chains():
        assert detect_cells(chain, grammar) == []
        for method in ("greedy", "viterbi"):
            out = denoise_chain(chain, grammar, method)
            assert out.corrections == ()
            assert out.chain.equals(chain)


@pytest.mark.parametrize("method", ["greedy", "viterbi"])
def test_a_one_frame_flicker_is_removed_as_a_whole_event(grammar: Grammar, method: str) -> None:
    chain = load_library()["push"].chain
    frames = [0, 30, 60, 90, 120, 150]
    clean = Chain(chain.matrix, tuple(frames), name="push")
    tn = row_index(Aspect.TOUCH, ("H", "1"))
    # the hand's contact with object 1 flickers off for one frame while pushing
    assert clean.matrix[tn, 2] == clean.matrix[tn, 3] == Symbol.T
    noisy = _blip(clean, 2, tn, Symbol.N, frames)
    assert noisy.n_columns == clean.n_columns + 1
    out = denoise_chain(noisy, grammar, method, n_frames=200)
    assert out.chain.equals(clean)
    # the whole inserted column was replaced, by the event before it
    assert {c.column for c in out.corrections} == {3}


@pytest.mark.parametrize("method", ["greedy", "viterbi"])
def test_a_long_event_is_kept_even_if_rare(grammar: Grammar, method: str) -> None:
    # a static relation that keeps eq. 13 (ArT -> To while touching), for one frame...
    noisy = _push_with_a_static_blip()
    assert denoise_chain(noisy, grammar, method, n_frames=200, margin=0.0).corrections
    # ... and the same column lasting 25 frames: evidence, not flicker
    f = list(noisy.frames)
    f[3] -= 24
    long = Chain(noisy.matrix, tuple(f))
    assert denoise_chain(long, grammar, method, n_frames=250).chain.equals(long)


@pytest.mark.parametrize("method", ["greedy", "viterbi"])
def test_the_margin_keeps_what_the_grammar_doubts_only_a_little(
    grammar: Grammar, method: str
) -> None:
    noisy = _push_with_a_static_blip()
    # One wrong cell for one frame: under the library grammar rejecting the flicker is
    # more probable than keeping it, but by far fewer than 1000 nats.
    assert denoise_chain(noisy, grammar, method, n_frames=200, margin=0.0).corrections
    kept = denoise_chain(noisy, grammar, method, n_frames=200, margin=1000.0)
    assert kept.corrections == () and kept.chain.equals(noisy)
    stream = CausalDenoiser(grammar, method, margin=1000.0)  # type: ignore[arg-type]
    assert all(stream.push(noisy.matrix[:, c]) is not None for c in range(noisy.n_columns))


def test_learned_grammar_accepts_what_the_data_does(grammar: Grammar) -> None:
    chain = load_library()["push"].chain
    row = row_index(Aspect.STATIC, ("H", "G"))
    m = chain.matrix.copy()
    m[row, 3] = int(Symbol.Be)  # Ab -> Be -> Ab: never in the library
    odd = Chain(m, name="odd")
    assert detect_cells(odd, grammar)
    data = learned_grammar([odd, odd], grammar)
    assert detect_cells(odd, data) == []
    # the library's rules stay rules under the prior
    for c in library_chains():
        assert detect_cells(c, data) == []
    assert data.log_probabilities_[2].max() < 0  # smoothed: nothing certain


def test_u_cells_are_never_produced_where_the_input_has_none(grammar: Grammar) -> None:
    chain = load_library()["stir"].chain
    for method in ("greedy", "viterbi"):
        fixed = denoise_chain(chain, grammar, method).chain
        assert np.array_equal(fixed.matrix == Symbol.U, chain.matrix == Symbol.U)


def test_bad_options_are_clear_errors(grammar: Grammar) -> None:
    chain = load_library()["push"].chain
    with pytest.raises(ParameterError, match="greedy"):
        denoise_chain(chain, grammar, "smooth")  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="cell error"):
        denoise_chain(chain, grammar, "viterbi", cell_error=1.5)
    with pytest.raises(ParameterError, match="cell error"):
        CausalDenoiser(grammar, "greedy", cell_error=0.0)
    with pytest.raises(ParameterError, match="margin"):
        denoise_chain(chain, grammar, "greedy", margin=-1.0)
    with pytest.raises(ParameterError, match="margin"):
        CausalDenoiser(grammar, "viterbi", margin=float("nan"))
    with pytest.raises(ParameterError, match="denoise_margin"):
        Params(denoise_margin=-0.5)


_NAMES = sorted(load_library())


@settings(max_examples=30, deadline=None)
@given(
    name=st.sampled_from(_NAMES),
    flips=st.lists(st.tuples(st.integers(0, 29), st.integers(0, 13), st.integers(0, 20)),
                   max_size=4),
    method=st.sampled_from(["greedy", "viterbi"]),
)
def test_streaming_denoiser_emits_observed_columns_only_once(
    grammar: Grammar, name: str, flips: list[tuple[int, int, int]], method: str
) -> None:
    chain = load_library()[name].chain
    m = chain.matrix.copy()
    for r, c, s in flips:
        if c < m.shape[1] and m[r, c] != Symbol.U and s != Symbol.U:
            m[r, c] = s
    seen = {m[:, c].tobytes() for c in range(m.shape[1])}
    den = CausalDenoiser(grammar, method)  # type: ignore[arg-type]
    emitted: list[np.ndarray] = []
    for c in range(m.shape[1]):
        out = den.push(m[:, c])
        if out is not None:
            emitted.append(out)
    assert emitted, "the first column is always emitted"
    assert np.array_equal(emitted[0], m[:, 0])
    for a, b in itertools.pairwise(emitted):
        assert not np.array_equal(a, b)
    # whole columns: every emitted column is one that was observed, but for pairs that
    # broke eq. 13 and took the triple of the column before
    for col in emitted:
        if col.tobytes() in seen:
            continue
        assert any(
            all(_pair_ok(*(int(v) for v in col[[p, p + 10, p + 20]]))
                or col[p] == o[p] for p in range(10)) for o in m.T
        )


def _release(static_first: bool) -> Chain:
    """Hand pushes object 1, then lets go; with ``static_first`` an extra column where the
    static relation already says apart (O) while touch (held by hysteresis) and the dynamic
    relation still say touching: eq. 13 broken."""
    chain = load_library()["push"].chain
    tn, ss, ds = (row_index(a, ("H", "1")) for a in Aspect)
    m = chain.matrix
    released = next(c for c in range(1, m.shape[1])
                    if m[tn, c - 1] == Symbol.T and m[tn, c] == Symbol.N)
    if not static_first:
        return Chain(m, tuple(range(0, 30 * m.shape[1], 30)), name="push")
    col = m[:, released].copy()
    col[[tn, ds]] = m[[tn, ds], released - 1]
    assert not _pair_ok(int(col[tn]), int(col[ss]), int(col[ds]))
    out = np.concatenate((m[:, :released], col[:, None], m[:, released:]), axis=1)
    return Chain(out, tuple(range(0, 30 * out.shape[1], 30)), name="push")


@pytest.mark.parametrize("method", ["greedy", "viterbi"])
def test_a_pair_that_breaks_eq13_takes_the_triple_sharing_its_static(
    grammar: Grammar, method: str
) -> None:
    noisy, clean = _release(True), _release(False)
    out = denoise_chain(noisy, grammar, method, n_frames=30 * noisy.n_columns,
                        margin=1000.0)
    # the pair is released where its static relation says so: the column takes the
    # next column's triple (the same column as the clean release), whatever the margin
    assert out.chain.matrix.tolist() == clean.matrix.tolist()
    rows = {c.row for c in out.corrections}
    assert rows == {row_index(Aspect.TOUCH, ("H", "1")), row_index(Aspect.DYNAMIC, ("H", "1"))}
    assert denoise_chain(noisy, grammar, "none").chain.equals(noisy)


@pytest.mark.parametrize("method", ["greedy", "viterbi"])
def test_duration_counts_in_event_seconds_when_the_rate_is_known(
    grammar: Grammar, method: str
) -> None:
    noisy = _push_with_a_static_blip()
    f = list(noisy.frames)
    f[3] -= 24  # the flicker lasts 25 frames
    long = Chain(noisy.matrix, tuple(f))
    # 25 frames are 25 units of evidence without a frame rate, and kept; at 100 fps they
    # are 0.25 s, less than one event_seconds (0.5 s): one unit, and rejected
    assert denoise_chain(long, grammar, method, n_frames=250, margin=0.0).chain.equals(long)
    fast = denoise_chain(long, grammar, method, n_frames=250, margin=0.0, fps=100.0,
                         event_seconds=0.5)
    assert fast.chain.n_columns == long.n_columns - 1
    slow = denoise_chain(long, grammar, method, n_frames=250, margin=0.0, fps=10.0,
                         event_seconds=0.5)
    assert slow.chain.equals(long)  # 2.5 s: five units


def _late_change(chain: Chain) -> tuple[Chain, int, int]:
    """``chain`` with the first row that changes after its first column changing one event
    late, where that keeps eq. 13: the cell keeps the value of the column before (a column
    no other chain has, one cell from the true one). Returns the chain, column and row."""
    m0 = chain.matrix
    for c in range(1, chain.n_columns - 1):
        rows = np.flatnonzero(m0[:, c] != m0[:, c - 1])
        for row in rows if rows.size > 2 else ():
            m = m0.copy()
            m[row, c] = m0[row, c - 1]
            p = int(row) % 10
            if _pair_ok(*(int(v) for v in m[[p, p + 10, p + 20], c])):
                return Chain(m, chain.frames, name=chain.name), c, int(row)
    raise AssertionError("no late change keeps eq. 13")


def test_grammar_counts_whole_columns_of_the_training_chains() -> None:
    push = load_library()["push"].chain
    g = Grammar().fit([push, push, push])
    assert g.column_count(push.matrix[:, 1]) == 3
    late, c, _ = _late_change(push)
    assert g.column_count(late.matrix[:, c]) == 0
    assert int(g.column_counts_.sum()) == 3 * push.n_columns
    with pytest.raises(ChainError, match="column of 30"):
        g.column_count(np.zeros(29, dtype=np.int8))


def test_a_rare_column_one_cell_from_a_frequent_one_is_replaced_as_a_whole() -> None:
    push = load_library()["push"].chain
    frames = (0, 30, 60, 90, 120, 150)
    timed = Chain(push.matrix, frames, name="push")
    late, c, row = _late_change(timed)
    # ten training chains make the true column; the late one never occurs
    g = learned_grammar([timed] * 10, Grammar().fit(library_chains()))
    for method in ("greedy", "viterbi"):
        # a margin no column rejection reaches: only the vocabulary corrects
        kept = denoise_chain(late, g, method, n_frames=180, margin=1e6, fps=30.0)
        assert kept.chain.equals(late)
        # 1 s = 2 units; log(10 / 1) = 2.3 >= 1.0 per unit: replaced
        out = denoise_chain(late, g, method, n_frames=180, margin=1e6, fps=30.0,
                            vocabulary_ratio=1.0)
        assert np.array_equal(out.chain.matrix, timed.matrix)
        assert [(k.row, k.column) for k in out.corrections] == [(row, c)]
        # 2.3 nats are not 2 x 1.5: the evidence is too weak for a column this long
        strict = denoise_chain(late, g, method, n_frames=180, margin=1e6, fps=30.0,
                               vocabulary_ratio=1.5)
        assert strict.chain.equals(late)


def test_the_vocabulary_never_brings_u_where_the_observation_has_a_relation() -> None:
    push = load_library()["push"].chain
    timed = Chain(push.matrix, (0, 30, 60, 90, 120, 150), name="push")
    g = learned_grammar([timed] * 50, Grammar().fit(library_chains()))
    # a training column that differs only by U where the observation has a relation
    m = timed.matrix.copy()
    u_row = int(np.flatnonzero(m[:, 0] == int(Symbol.U))[0])
    m[u_row, 1] = int(Symbol.N)  # observed: a relation where the true column has U
    # (such a pair breaks eq. 13, which the pair repair sees first; the vocabulary on its
    # own must not bring the U either)
    w = np.full(timed.n_columns, 2.0)
    fixed = _vocabulary_fix(m.astype(np.intp), w, g, 0.1)
    assert np.array_equal(fixed, m)
    # the same column one cell from the true one without U is replaced
    m[u_row, 1] = int(Symbol.U)
    late, _, _ = _late_change(timed)
    fixed = _vocabulary_fix(late.matrix.astype(np.intp), w, g, 0.1)
    assert np.array_equal(fixed, timed.matrix)


def test_a_bad_vocabulary_ratio_is_a_clear_error(grammar: Grammar) -> None:
    chain = load_library()["push"].chain
    with pytest.raises(ParameterError, match="vocabulary ratio"):
        denoise_chain(chain, grammar, "greedy", vocabulary_ratio=-1.0)
    with pytest.raises(ParameterError, match="denoise_vocabulary_ratio"):
        Params(denoise_vocabulary_ratio=-0.5)


def _dropout_chain(absent_frames: int, start: int = 1, until_end: bool = False,
                   ) -> tuple[Chain, Chain]:
    """A clean pick-and-place-like chain of objects H, 1, G (30 fps, one event a second)
    and its noisy twin in which object 1 is lost by the tracker (all its pairs A) for
    ``absent_frames`` frames from 10 frames into column ``start`` (to the end of the chain
    with ``until_end``), while the hand's pair with the ground goes on changing."""
    n_rows = 30
    tn_h1, tn_1g = row_index(Aspect.TOUCH, ("H", "1")), row_index(Aspect.TOUCH, ("1", "G"))
    ss_h1, ss_1g = row_index(Aspect.STATIC, ("H", "1")), row_index(Aspect.STATIC, ("1", "G"))
    ds_h1, ds_1g = row_index(Aspect.DYNAMIC, ("H", "1")), row_index(Aspect.DYNAMIC, ("1", "G"))
    ss_hg, ds_hg = row_index(Aspect.STATIC, ("H", "G")), row_index(Aspect.DYNAMIC, ("H", "G"))
    tn_hg = row_index(Aspect.TOUCH, ("H", "G"))
    cols = []
    # (H,1), (1,G), (H,G): touch, static, dynamic per event
    events = [
        (("N", "Ar", "MA"), ("T", "To", "HT"), ("N", "Ab", "S")),
        (("T", "ArT", "HT"), ("T", "To", "HT"), ("N", "Ab", "S")),
        (("T", "ArT", "HT"), ("N", "Ab", "MA"), ("N", "Ab", "S")),
        (("T", "ArT", "HT"), ("N", "Ab", "GC"), ("N", "Ab", "S")),
        (("N", "Ar", "MA"), ("T", "To", "HT"), ("N", "Ab", "Q")),
    ]
    for h1, one_g, hg in events:
        col = np.full(n_rows, int(Symbol.U), dtype=np.int8)
        for (t, s, d), rows in ((h1, (tn_h1, ss_h1, ds_h1)), (one_g, (tn_1g, ss_1g, ds_1g)),
                                (hg, (tn_hg, ss_hg, ds_hg))):
            col[list(rows)] = [int(Symbol[t]), int(Symbol[s]), int(Symbol[d])]
        cols.append(col)
    frames = [0, 30, 60, 90, 120]
    clean = Chain(np.stack(cols, axis=1), tuple(frames), name="clean")
    m = clean.matrix
    one = [tn_h1, ss_h1, ds_h1, tn_1g, ss_1g, ds_1g]
    f0 = frames[start] + 10
    f1 = 150 if until_end else f0 + absent_frames
    new_cols, new_frames = [], []
    for c, f in enumerate(frames):
        nxt = frames[c + 1] if c + 1 < len(frames) else 150
        # split column c at the drop-out's edges
        for a, b, lost in ((f, min(nxt, f0), False), (max(f, f0), min(nxt, f1), True),
                           (max(f, f1), nxt, False)):
            if a >= b:
                continue
            col = m[:, c].copy()
            if lost:
                col[one] = int(Symbol.A)
            if new_cols and np.array_equal(new_cols[-1], col):
                continue
            new_cols.append(col)
            new_frames.append(a)
    noisy = Chain(np.stack(new_cols, axis=1), tuple(new_frames), name="noisy")
    return clean, noisy


@pytest.mark.parametrize("method", ["greedy", "viterbi"])
def test_a_short_tracker_dropout_takes_the_relations_of_before(
    grammar: Grammar, method: str
) -> None:
    # Object 1 is lost for 9 frames (0.3 s) within the second event: its pairs
    # keep the relations of before; the hand-ground pair, which does not involve it, is
    # left as observed, and the chain becomes the clean one.
    clean, noisy = _dropout_chain(9)
    assert noisy.n_columns == clean.n_columns + 2  # the event split by the drop-out
    out = denoise_chain(noisy, grammar, method, n_frames=150, fps=30.0, margin=1e9,
                        dropout_units=2.0)
    assert out.chain.equals(clean)
    changed_rows = {c.row for c in out.corrections}
    one_rows = {row_index(a, p) for a in Aspect for p in (("H", "1"), ("1", "G"))}
    assert changed_rows == one_rows
    assert {c.column for c in out.corrections} == {2}
    assert all(c.before == Symbol.A for c in out.corrections)
    # off by default in the function and with 0 units
    for units in (0.0,):
        kept = denoise_chain(noisy, grammar, method, n_frames=150, fps=30.0, margin=1e9,
                             dropout_units=units)
        assert kept.chain.equals(noisy)


def test_a_long_absence_or_an_object_leaving_is_no_dropout(grammar: Grammar) -> None:
    # 45 frames at 30 fps = 3 units of 0.5 s > 2: kept (the object was away).
    _, long_gap = _dropout_chain(45)
    out = denoise_chain(long_gap, grammar, "greedy", n_frames=150, fps=30.0, margin=1e9,
                        dropout_units=2.0)
    assert out.chain.equals(long_gap)
    # the same gap with a larger limit is undone
    out = denoise_chain(long_gap, grammar, "greedy", n_frames=150, fps=30.0, margin=1e9,
                        dropout_units=3.5)
    assert not out.chain.equals(long_gap)
    # absent to the end: the object left, nothing to undo
    _, gone = _dropout_chain(0, start=3, until_end=True)
    out = denoise_chain(gone, grammar, "greedy", n_frames=150, fps=30.0, margin=1e9,
                        dropout_units=100.0)
    assert out.chain.equals(gone)


@pytest.mark.parametrize("method", ["greedy", "viterbi"])
def test_a_dropout_over_a_change_of_the_pair_is_left_as_observed(
    grammar: Grammar, method: str
) -> None:
    # Object 1 is lost from frame 40 to 65 (0.83 s, within the limit), across the end of
    # the second event, where its pair with the ground changes (T, To, HT) -> (N, Ab, MA)
    # and its pair with the hand does not. The hand pair is seen in the same relations on
    # both sides: undone. The ground pair changed while unseen: its A cells stay.
    _, noisy = _dropout_chain(25)
    out = denoise_chain(noisy, grammar, method, n_frames=150, fps=30.0, margin=1e9,
                        dropout_units=2.0)
    h1 = {row_index(a, ("H", "1")) for a in Aspect}
    one_g = [row_index(a, ("1", "G")) for a in Aspect]
    assert {c.row for c in out.corrections} == h1
    assert all(c.before == Symbol.A for c in out.corrections)
    assert np.any(np.all(out.chain.matrix[one_g] == int(Symbol.A), axis=0))
    # the same run inside one event (the pair unchanged across it) is undone, both pairs
    clean, inside = _dropout_chain(9)
    assert denoise_chain(inside, grammar, method, n_frames=150, fps=30.0, margin=1e9,
                         dropout_units=2.0).chain.equals(clean)


def test_a_bad_dropout_limit_is_a_clear_error(grammar: Grammar) -> None:
    _, noisy = _dropout_chain(9)
    with pytest.raises(ParameterError, match="drop-out"):
        denoise_chain(noisy, grammar, "greedy", dropout_units=-1.0)
    with pytest.raises(ParameterError, match="denoise_dropout_units"):
        Params(denoise_dropout_units=float("nan"))


@pytest.mark.parametrize("sec", [True, False])
def test_a_tie_the_denoising_makes_is_broken_by_the_observed_chains(sec: bool) -> None:
    # Two classes whose clean chains are the same; one of them is always seen with a
    # drop-out (as lay and push on the simulator). Denoised, the two tie; the observed
    # chains tell them apart, and decide: denoising never loses what the observation had.
    from esec.learn.chain_method import ChainMethod
    from esec.learn.samples import Sample

    def sample(chain: Chain, label: str, i: int) -> Sample:
        return Sample(f"{label}{i}", label, chain, 0, 149, 150, 30.0)

    clean, _ = _dropout_chain(9)
    train = [sample(_dropout_chain(n)[1], "lay", n) for n in (9, 12)]
    train += [sample(clean, "push", n) for n in (0, 1)]
    params = Params(denoise_margin=1e9, denoise_vocabulary_ratio=0.0, denoise_dropout_units=2.0)
    model = ChainMethod(sec=sec, denoise="greedy", params=params).fit(train)
    lay_test, push_test = sample(_dropout_chain(10)[1], "lay", 10), sample(clean, "push", 2)
    for s in (lay_test, push_test):
        denoised = model.classifier_.classify(model._offline(s))
        assert denoised.scores["lay"] == denoised.scores["push"] == 100.0  # the tie
    assert model.predict([lay_test, push_test]).tolist() == ["lay", "push"]
    found = model.classification(lay_test)
    assert train[found.nearest].label == "lay" and found.similarity == 100.0
    # without denoising there is nothing to break: the observed chains decide alone
    plain = ChainMethod(sec=sec, params=params).fit(train)
    assert plain.predict([lay_test, push_test]).tolist() == ["lay", "push"]


@pytest.mark.parametrize("weight", [0.0, 1.0, 3.0])
def test_whole_chain_classification_averages_both_readings(weight: float) -> None:
    # With a denoiser, a recording's class scores are the best per class of the denoised
    # chain's similarities to the denoised training chains and the observed chain's to the
    # observed ones, averaged with denoise_observed_weight (0: the denoised chain alone).
    from esec.learn.chain_method import ChainMethod
    from esec.learn.samples import Sample

    def sample(chain: Chain, label: str, i: int) -> Sample:
        return Sample(f"{label}{i}", label, chain, 0, 149, 150, 30.0)

    clean, _ = _dropout_chain(9)
    train = [sample(_dropout_chain(n)[1], "lay", n) for n in (9, 12)]
    train += [sample(_dropout_chain(n, start=2)[1], "push", n) for n in (6, 8)]
    train += [sample(clean, "push", 0)]
    params = Params(denoise_margin=1e9, denoise_vocabulary_ratio=0.0,
                    denoise_dropout_units=2.0, denoise_observed_weight=weight)
    model = ChainMethod(denoise="greedy", params=params).fit(train)
    codes = model.classifier_.label_codes_
    tests = (sample(_dropout_chain(10)[1], "lay", 10), sample(_dropout_chain(7, 2)[1], "push", 7))
    for test in tests:
        den = model.classifier_.similarities(model._offline(test))
        obs = model.observed_classifier_.similarities(test.chain)
        mixed = (den + weight * obs) / (1.0 + weight)
        found = model.classification(test)
        for k, c in enumerate(model.classes_):
            assert found.scores[str(c)] == pytest.approx(float(mixed[codes == k].max()))
        assert found.similarity == max(found.scores.values())
        assert found.label == max(found.scores, key=lambda c: found.scores[c]) or \
            list(found.scores.values()).count(found.similarity) > 1
    with pytest.raises(ParameterError, match="denoise_observed_weight"):
        Params(denoise_observed_weight=-1.0)

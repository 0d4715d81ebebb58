from __future__ import annotations

import numpy as np
import pytest

from esec.chain import Chain, row_index
from esec.denoise import detect_cells
from esec.errors import ChainError
from esec.grammar import Grammar, learned_grammar
from esec.learn.noise import frames_from_chain, noise_rates, rates_by_class, total_rates
from esec.learn.samples import Sample
from esec.library import library_chains, load_library
from esec.params import Params
from esec.symbols import Aspect, Symbol


@pytest.fixture(scope="module")
def grammar() -> Grammar:
    return Grammar().fit(library_chains())


def _timed(chain: Chain, frames: list[int]) -> Chain:
    return Chain(chain.matrix, tuple(frames), name=chain.name)


def test_frames_from_chain_holds_each_column_until_the_next() -> None:
    chain = _timed(load_library()["push"].chain, [0, 3, 5, 9, 10, 12])
    f = frames_from_chain(chain, 15)
    assert f.shape == (30, 15)
    assert np.array_equal(f[:, 3], chain.matrix[:, 1])
    assert np.array_equal(f[:, 4], chain.matrix[:, 1])
    assert np.array_equal(f[:, 14], chain.matrix[:, 5])


def test_clean_chain_has_no_false_events_and_no_alarms(grammar: Grammar) -> None:
    clean = _timed(load_library()["push"].chain, [0, 30, 60, 90, 120, 150])
    r = noise_rates(clean, clean, 200, grammar, "greedy")
    assert (r.events, r.false_events, r.detected, r.false_alarms) == (6, 0, 0, 0)
    assert r.wrong_frames_before == r.wrong_frames_after == 0
    assert r.detection_rate is None


def test_a_detected_and_corrected_false_event_is_counted(grammar: Grammar) -> None:
    frames = [0, 30, 60, 90, 120, 150]
    clean = _timed(load_library()["push"].chain, frames)
    tn = row_index(Aspect.TOUCH, ("H", "1"))
    # a one-frame flicker of the hand's contact inserted after column 3
    m = clean.matrix
    blip = m[:, 2].copy()
    blip[tn] = int(Symbol.N)
    noisy = Chain(np.concatenate((m[:, :3], blip[:, None], m[:, 3:]), axis=1),
                  (0, 30, 60, 89, 90, 120, 150))
    r = noise_rates(noisy, clean, 200, grammar, "viterbi")
    assert (r.events, r.false_events, r.detected, r.corrected) == (7, 1, 1, 1)
    assert r.detection_rate == 1.0 and r.correction_rate == 1.0
    assert r.false_alarms == 0
    assert r.wrong_frames_before == 1 and r.wrong_frames_after == 0
    assert (r.frames_fixed, r.frames_broken) == (1, 0)
    # the flicker lasts one frame and is one cell away from a true column
    assert (r.one_frame, r.one_cell) == (1, 1)


def test_a_legal_long_false_event_goes_undetected(grammar: Grammar) -> None:
    clean = _timed(load_library()["push"].chain, [0, 30, 60, 90, 120, 150])
    # Column 4 (pushing) with the hand Moving apart from the ground instead of Stable:
    # consistent (not touching) and every transition is legal, and it lasts 30 frames.
    m = clean.matrix.copy()
    dsr = row_index(Aspect.DYNAMIC, ("H", "G"))
    assert m[dsr, 3] == Symbol.S
    m[dsr, 3] = int(Symbol.MA)
    noisy = Chain(m, clean.frames)
    assert detect_cells(noisy, grammar) == []
    r = noise_rates(noisy, clean, 200, grammar, "greedy")
    assert (r.false_events, r.detected, r.corrected) == (1, 0, 0)
    assert (r.one_frame, r.one_cell) == (0, 1)
    total = total_rates([r, r])
    assert total.false_events == 2 and total.events == 2 * r.events


def test_hand_span_ignores_drop_outs_and_ends_when_the_hand_leaves() -> None:
    from esec.learn.samples import hand_span_from_chain

    chain = load_library()["put_on_top"].chain  # ssr:H,G  O Ab Ab Ab Ab Ab O A
    timed = _timed(chain, [0, 10, 20, 30, 40, 50, 60, 70])
    assert hand_span_from_chain(timed, 80) == (10, 60)
    m = chain.matrix.copy()
    hg = row_index(Aspect.STATIC, ("H", "G"))
    m[[hg - 10, hg, hg + 10], 3] = int(Symbol.A)  # the hand lost for one column
    dropped = Chain(m, timed.frames)
    assert hand_span_from_chain(dropped, 80) == (10, 60)
    # A hand that never leaves: the action lasts to the end of the recording.
    never = Chain(chain.matrix[:, :6], timed.frames[:6])
    assert hand_span_from_chain(never, 80) == (10, 79)


def test_each_recording_is_denoised_by_the_grammar_of_the_other_folds(
        grammar: Grammar) -> None:
    frames = [0, 30, 60, 90, 120, 150]
    clean = _timed(load_library()["push"].chain, frames)
    m = clean.matrix.copy()
    dsr = row_index(Aspect.DYNAMIC, ("H", "G"))
    m[dsr, 3] = int(Symbol.MA)
    noisy = Chain(m, clean.frames)
    samples = [Sample(f"r{i}", "push", c, 0, 199, 200, 30.0)
               for i, c in enumerate((noisy, clean, clean))]
    truth = [Sample(f"r{i}", "push", clean, 0, 199, 200, 30.0) for i in range(3)]
    p = Params(denoise_vocabulary_ratio=0.1, denoise_margin=1e6)
    # out of fold: the false column of r0 occurs in no other chain, the true one twice
    out = rates_by_class(samples, truth, "greedy", grammar, p, folds=3)["push"]
    assert (out.false_events, out.detected, out.corrected) == (1, 1, 1)
    expect = noise_rates(noisy, clean, 200, learned_grammar([clean, clean], grammar), "greedy",
                         margin=1e6, fps=30.0, vocabulary_ratio=0.1)
    assert out.wrong_frames_after == expect.wrong_frames_after == 0
    # in-sample (one fold) the chain's own column counts: log(2 / 2) < 0.1 x 2 units
    one = rates_by_class(samples, truth, "greedy", grammar, p, folds=1)["push"]
    assert one.detected == 0
    with pytest.raises(ChainError, match="fold"):
        rates_by_class(samples, truth, "greedy", grammar, p, folds=0)


def test_an_undone_dropout_counts_its_cell_frames_as_fixed(grammar: Grammar) -> None:
    # push at 30 fps, one event a second; object 1 lost by the tracker for 9 frames in the
    # middle of the third event (its pairs H,1 and 1,G all A): a false event, and the
    # event after the drop-out repeats the third (split in two).
    frames = [0, 30, 60, 90, 120, 150]
    clean = _timed(load_library()["push"].chain, frames)
    m = clean.matrix
    lost = m[:, 2].copy()
    rows = [row_index(a, p) for a in Aspect for p in (("H", "1"), ("1", "G"))]
    lost[rows] = int(Symbol.A)
    noisy = Chain(np.concatenate((m[:, :3], lost[:, None], m[:, 2:]), axis=1),
                  (0, 30, 60, 70, 79, 90, 120, 150))
    r = noise_rates(noisy, clean, 200, grammar, "greedy", margin=1e9, fps=30.0,
                    dropout_units=2.0)
    assert (r.false_events, r.detected, r.corrected, r.false_alarms) == (1, 1, 1, 0)
    assert r.wrong_frames_before == 9 * len(rows) and r.wrong_frames_after == 0
    assert (r.frames_fixed, r.frames_broken) == (9 * len(rows), 0)
    # without the repair (and with the decoder's margin out of reach) nothing changes
    off = noise_rates(noisy, clean, 200, grammar, "greedy", margin=1e9, fps=30.0)
    assert (off.detected, off.frames_fixed, off.frames_broken) == (0, 0, 0)
    assert off.wrong_frames_after == off.wrong_frames_before

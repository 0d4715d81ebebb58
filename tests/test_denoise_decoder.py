"""What the event-level decoder of esec.denoise may reject: never a column in favour of a
pair not yet seen (no U where the observation has none), never an event other training
recordings make (``Params.denoise_keep_seen``)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import pytest

from esec.chain import Chain, row_index
from esec.denoise import denoise_chain
from esec.errors import ParameterError
from esec.grammar import Grammar, learned_grammar
from esec.library import library_chains, load_library
from esec.params import Params
from esec.symbols import Aspect, Symbol

_FRAMES = (0, 30, 60, 90, 120, 150)


@pytest.fixture(scope="module")
def grammar() -> Grammar:
    return Grammar().fit(library_chains())


def _hand_lost_as_the_object_appears() -> Chain:
    """The library's push (one event a second, 30 fps) with a 6-frame column before its
    third event in which the hand is lost (its pairs with object 1 and the ground A) while
    object 1, seen for the first time, already rests on the ground: the column before
    has the pair of object 1 and the ground still U."""
    m = load_library()["push"].chain.matrix
    col = m[:, 2].copy()
    for pair in (("H", "1"), ("H", "G")):
        for aspect in Aspect:
            col[row_index(aspect, pair)] = int(Symbol.A)
    out = np.concatenate((m[:, :2], col[:, None], m[:, 2:]), axis=1)
    return Chain(out, (0, 30, 60, 66, 90, 120, 150), name="push")


@pytest.mark.parametrize("method", ["greedy", "viterbi"])
@pytest.mark.parametrize("margin", [0.0, 16.0])
def test_a_column_is_never_rejected_in_favour_of_a_pair_not_yet_seen(
    grammar: Grammar, method: str, margin: float
) -> None:
    # Rejecting the short column would give it the column before, in which object 1 and
    # the ground are still U: a pair seen (T, To, HT) would become unknown again. The
    # decoder keeps it (on esec's simulator, seed 0 b low lay_007, such a rejection broke
    # 66 cell-frames and fixed none).
    noisy = _hand_lost_as_the_object_appears()
    out = denoise_chain(noisy, grammar, method, n_frames=180, fps=30.0,  # type: ignore[arg-type]
                        margin=margin)
    assert out.corrections == ()
    assert out.chain.equals(noisy)


def _push_with_a_rare_static_event() -> tuple[Chain, Chain, npt.NDArray[np.int8]]:
    """The library's push, timed, and a copy with a one-frame column (H,1 To for ArT while
    touching) after its third event; and that column."""
    push = load_library()["push"].chain
    timed = Chain(push.matrix, _FRAMES, name="push")
    m = push.matrix
    col = m[:, 2].copy()
    col[row_index(Aspect.STATIC, ("H", "1"))] = int(Symbol.To)
    out = np.concatenate((m[:, :3], col[:, None], m[:, 3:]), axis=1)
    return timed, Chain(out, (0, 30, 60, 89, 90, 120, 150), name="push"), col


@pytest.mark.parametrize("method", ["greedy", "viterbi"])
def test_an_event_other_recordings_make_is_kept(grammar: Grammar, method: str) -> None:
    timed, odd, col = _push_with_a_rare_static_event()
    # Five training chains without the event and one with it: the row grammar still
    # finds it improbable (rejected without the rule), but a recording made it.
    g = learned_grammar([timed] * 5 + [odd], grammar)
    assert g.column_count(col) == 1
    kw = {"n_frames": 180, "fps": 30.0, "margin": 0.0}
    off = denoise_chain(odd, g, method, keep_seen=0, **kw)  # type: ignore[arg-type]
    assert {c.column for c in off.corrections} == {3}
    kept = denoise_chain(odd, g, method, keep_seen=1, **kw)  # type: ignore[arg-type]
    assert kept.corrections == () and kept.chain.equals(odd)
    # The chain itself among the training chains: its own column is no other recording's.
    own = denoise_chain(odd, g, method, keep_seen=1, in_grammar=True, **kw)  # type: ignore[arg-type]
    assert {c.column for c in own.corrections} == {3}
    # ... but a second recording that makes it keeps it.
    g2 = learned_grammar([timed] * 5 + [odd, odd], grammar)
    both = denoise_chain(odd, g2, method, keep_seen=1, in_grammar=True, **kw)  # type: ignore[arg-type]
    assert both.corrections == ()


def test_a_bad_keep_seen_count_is_a_clear_error(grammar: Grammar) -> None:
    chain = load_library()["push"].chain
    with pytest.raises(ParameterError, match="keep seen"):
        denoise_chain(chain, grammar, "greedy", keep_seen=-1)
    with pytest.raises(ParameterError, match="denoise_keep_seen"):
        Params(denoise_keep_seen=-1)
    assert Params().denoise_keep_seen == 1

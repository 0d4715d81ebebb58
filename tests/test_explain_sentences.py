"""The sentences of `esec explain` (esec.vocabulary) tell events, not roles found."""

from __future__ import annotations

import esec
from esec.vocabulary import explanation_lines


def _lines(action: str) -> list[str]:
    rec = esec.simulate_action(action, 1, fps=30)
    return explanation_lines(esec.chain_from_recording(rec))


def test_a_stack_found_at_the_first_touch_is_not_put_together() -> None:
    # take_down: the stack stands from the start; the hand's first touch of its top gives
    # objects 1 and 2 their roles in one column (newuser6: it read "puts ... on ...").
    lines = _lines("take_down")
    touch = next(line for line in lines if "the hand touches" in line)
    assert "puts" not in touch, lines
    assert any("takes" in line and "away from" in line for line in lines), lines
    # Not vacuous: a put_on_top still puts its object on the other.
    put = _lines("put_on_top")
    assert sum("puts" in line and "on table" not in line for line in put) == 1, put

"""The ESEC matrix and the class belief as a page draws them, in the thesis' layout.

Rows are labelled as thesis Figs. 5.19-5.28 print them ("H, 1" ... "3, G") in three
blocks: touching (T/N), static (SSR) and dynamic (DSR) relations. A column appears on the
page at the time its event starts (the chain's ``frames``); the belief and the decision
appear when the predictor learned of them (``accepted_frames``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Final

from esec.chain import N_PAIRS, PAIRS, Chain
from esec.recording import Recording

__all__ = ["BLOCKS", "BeliefPoint", "belief_payload", "chain_payload", "column_times"]

#: Block names of the three aspects, as the thesis heads them.
BLOCKS: Final = ("T/N", "SSR", "DSR")
_ROLE_NAMES: Final = {"hand": "H", "1": "1", "2": "2", "3": "3", "ground": "G"}


def column_times(chain: Chain, rec: Recording, accepted: bool = False) -> list[float]:
    """Seconds from the first frame at which each column starts (or, with ``accepted``,
    at which the temporal filter accepted it)."""
    frames = chain.accepted_frames if accepted else chain.frames
    t0 = float(rec.times[0])
    last = rec.n_frames - 1
    return [round(float(rec.times[min(f, last)]) - t0, 6) for f in frames]


def chain_payload(chain: Chain, rec: Recording) -> dict[str, Any]:
    """Rows, columns (symbol spellings), column start times and named roles."""
    rows = []
    for r, label in enumerate(chain.row_labels):
        a, b = PAIRS[r % N_PAIRS]
        rows.append({"block": BLOCKS[r // N_PAIRS], "pair": f"{a}, {b}", "key": label})
    roles = {
        tag: chain.roles.get(role) for role, tag in _ROLE_NAMES.items()
    }
    return {
        "rows": rows,
        "columns": [list(chain.column(c)) for c in range(chain.n_columns)],
        "start_times": column_times(chain, rec),
        "roles": roles,
        "sec": chain.sec,
    }


@dataclass(frozen=True)
class BeliefPoint:
    """The class scores after one observed column, known at ``time`` seconds."""

    column: int
    time: float
    label: str
    scores: Mapping[str, float]


def belief_payload(
    points: Sequence[BeliefPoint],
    decision_label: str,
    decision_column: int,
    decision_time: float,
    method: str,
    truth: str | None,
) -> dict[str, Any]:
    """The belief over time and the decision moment, ready for the page."""
    classes = sorted({c for p in points for c in p.scores})
    return {
        "classes": classes,
        "points": [
            {"column": p.column, "time": p.time, "label": p.label,
             "scores": [round(float(p.scores.get(c, 0.0)), 3) for c in classes]}
            for p in points
        ],
        "decision": {"label": decision_label, "column": decision_column,
                     "time": decision_time, "method": method},
        "truth": truth,
    }

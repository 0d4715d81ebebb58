"""Simulated scenes through the extractor against the thesis' matrices (issue 4).

Chains are extracted with the simulator's profile ``esec.params.MAVRE`` (event window
0.25 s, box-gap distance for GC/MA/S; spec-notes "Simulator"). What is pinned here is what
the simulator reaches (``benchmarks/sim_vs_library.py`` measures all 30 x 10): the SEC of
every clean simulation equals the library's, the first and last ESEC columns do too, the
nearest of the ten library chains is the own class, and push (and most shakes) equal the
library matrix exactly. The other classes differ from their matrix in a few cells that the
thesis prints and no rigid motion gives (spec-notes "Simulator", idiosyncrasies).
"""

from __future__ import annotations

import numpy as np
import pytest

from esec.chain import Chain, chain_from_recording, extraction_from_recording, sec_from_chain
from esec.compare import similarity
from esec.consistency import chain_problems
from esec.library import load_library
from esec.params import MAVRE, Params
from esec.sim import ACTIONS, scene_for, simulate_action
from esec.symbols import Symbol


@pytest.fixture(scope="module")
def library() -> dict[str, Chain]:
    return {a: load_library()[a].chain for a in ACTIONS}


def _nearest(chain: Chain, library: dict[str, Chain]) -> str:
    sims = {a: similarity(chain, c) for a, c in library.items()}
    return max(sims, key=lambda a: sims[a])


@pytest.mark.parametrize("action", ACTIONS)
def test_sec_equals_library(action: str, library: dict[str, Chain]) -> None:
    ideal = library[action]
    for index in range(3):
        chain = chain_from_recording(simulate_action(action, seed=21, index=index), MAVRE)
        assert sec_from_chain(chain).equals(sec_from_chain(ideal)), (action, index)


@pytest.mark.parametrize("action", ACTIONS)
def test_esec_first_and_last_columns_and_consistency(
    action: str, library: dict[str, Chain]
) -> None:
    ideal = library[action].matrix
    chain = chain_from_recording(simulate_action(action, seed=22), MAVRE)
    assert np.array_equal(chain.matrix[:, 0], ideal[:, 0])
    assert np.array_equal(chain.matrix[:, -1], ideal[:, -1])
    assert chain_problems(chain) == []


@pytest.mark.parametrize("action", ACTIONS)
def test_nearest_library_chain_is_the_own_class(action: str, library: dict[str, Chain]) -> None:
    """Issue 4: the nearest theoretical chain is the own class (checked here on a few
    scenes of one seed per class; the benchmark checks 30 per class)."""
    for index in range(4):
        chain = chain_from_recording(simulate_action(action, seed=26, index=index), MAVRE)
        assert _nearest(chain, library) == action, (action, index)


def test_push_equals_the_library_matrix_exactly(library: dict[str, Chain]) -> None:
    for index in range(6):
        chain = chain_from_recording(simulate_action("push", seed=27, index=index), MAVRE)
        assert chain.equals(library["push"]), index


def test_most_shakes_equal_the_library_matrix_exactly(library: dict[str, Chain]) -> None:
    exact = sum(
        chain_from_recording(simulate_action("shake", seed=27, index=k), MAVRE).equals(
            library["shake"]
        )
        for k in range(8)
    )
    assert exact >= 4, exact


def test_the_profile_matters(library: dict[str, Chain]) -> None:
    """With the plain thesis defaults (no event window, centre distances) the same scenes
    give many more columns than the ideal chains; MAVRE brings them to the library's."""
    rec = simulate_action("push", seed=27, index=0)
    thesis = chain_from_recording(rec, Params())
    assert thesis.n_columns > library["push"].n_columns
    assert chain_from_recording(rec, MAVRE).n_columns == library["push"].n_columns


@pytest.mark.parametrize("action", ACTIONS)
def test_fundamental_objects_are_the_cast(action: str) -> None:
    """Distractors never become fundamental: 1 is the tool, 2 the target, 3 a piece."""
    scene = scene_for(action, seed=23)
    ex = extraction_from_recording(simulate_action(action, seed=23), MAVRE)
    cast = {o.id: o.cast for o in scene.objects}
    ids = ex.roles.as_ids()
    assert cast[ids["1"] or ""] == "tool"
    expect2 = "target" if action not in ("lay", "push", "shake") else None
    assert (cast.get(ids["2"] or "") if ids["2"] else None) == expect2
    expect3 = "piece" if action in ("chop", "cut") else None
    assert (cast.get(ids["3"] or "") if ids["3"] else None) == expect3


def _row(label: str) -> int:
    from esec.chain import ROW_LABELS

    return ROW_LABELS.index(label)


@pytest.mark.parametrize(
    ("action", "pair"),
    [("put_on_top", "1,2"), ("take_down", "1,G"), ("shake", "1,G"), ("uncover", "1,G")],
)
def test_puts_begin_halting_together(action: str, pair: str) -> None:
    """The column in which the carried cube lands has the new pair and the hand's pair
    Halting Together (the settle is timed against the 0.5 s window; Fig. 5.23 column 5).
    The timing search finds such a landing in most puts; demand 8 in 10."""
    good = 0
    for index in range(10):
        m = chain_from_recording(simulate_action(action, seed=24, index=index), MAVRE).matrix
        touch = m[_row(f"tn:{pair}")]
        landed = [
            c for c in range(1, m.shape[1]) if touch[c] == Symbol.T and touch[c - 1] != Symbol.T
        ]
        assert landed, (action, index)
        c = landed[-1]
        got = (Symbol(m[_row(f"dsr:{pair}"), c]).name, Symbol(m[_row("dsr:H,1"), c]).name)
        good += got == ("HT", "HT")
    assert good >= 8, (action, good)


@pytest.mark.parametrize("action", ["put_on_top", "shake", "hide", "chop"])
def test_lifts_move_together_and_apart_from_the_ground_at_once(action: str) -> None:
    """The column in which the tool leaves the table has H,1 Moving Together and, with the
    gap distance of MAVRE, 1,G Moving apart (Fig. 5.19, 5.21, 5.23, 5.27 column 4)."""
    for index in range(3):
        m = chain_from_recording(simulate_action(action, seed=25, index=index), MAVRE).matrix
        touch = m[_row("tn:1,G")]
        lifted = [
            c for c in range(1, m.shape[1]) if touch[c] == Symbol.N and touch[c - 1] == Symbol.T
        ]
        assert lifted, (action, index)
        assert m[_row("dsr:H,1"), lifted[0]] == Symbol.MT, (action, index)
        assert m[_row("dsr:1,G"), lifted[0]] == Symbol.MA, (action, index)

"""Simulated scenes through the extractor against the thesis' matrices (thesis ch. 5,
Fig. 5.19-5.28), with the default profile.

What the simulator is responsible for is checked exactly: the pairs that touch in a clean
scene are the pairs that touch in the action's matrix, and the fundamental objects the
extractor finds are the tool, the target and the larger piece. The recognition targets
(the nearest of the ten matrices is the own class in every clean scene, and the mean
similarity to it is at least 90 %) are those of the robust-relations work; until the
default profile meets them they are expected failures, strict, so that the marker must go
when it does.
"""

from __future__ import annotations

import numpy as np
import pytest

from esec.chain import ROW_LABELS, Chain, chain_from_recording, extraction_from_recording
from esec.compare import similarity
from esec.library import load_library
from esec.params import DEFAULT_PROFILE, PROFILES, Params
from esec.sim import ACTIONS, Cast, scene_for, simulate_action
from esec.symbols import Symbol


@pytest.fixture(scope="module")
def library() -> dict[str, Chain]:
    return {a: load_library()[a].chain for a in ACTIONS}


def _touching_rows(m: np.ndarray) -> set[str]:
    return {ROW_LABELS[r] for r in range(10) if np.any(m[r] == Symbol.T)}


@pytest.mark.parametrize("action", ACTIONS)
def test_the_pairs_that_touch_are_the_matrix_pairs(action: str, library: dict[str, Chain]) -> None:
    want = _touching_rows(library[action].matrix)
    for style in ("a", "b"):
        for index in range(2):
            rec = simulate_action(action, seed=21, index=index, style=style)
            got = _touching_rows(chain_from_recording(rec, Params()).matrix)
            assert got == want, (style, index)


@pytest.mark.parametrize("action", ACTIONS)
def test_fundamental_objects_are_the_cast(action: str) -> None:
    """Distractors never become fundamental: 1 is the tool, 2 the target, 3 a piece."""
    for style in ("a", "b"):
        scene = scene_for(action, seed=23, style=style)
        ex = extraction_from_recording(simulate_action(action, seed=23, style=style), Params())
        cast = {o.id: o.cast for o in scene.objects}
        ids = ex.roles.as_ids()
        assert cast[ids["1"] or ""] == Cast.TOOL
        expect2 = Cast.TARGET if action not in ("lay", "push", "shake") else None
        assert (cast.get(ids["2"] or "") if ids["2"] else None) == expect2
        expect3 = Cast.PIECE if action in ("chop", "cut") else None
        assert (cast.get(ids["3"] or "") if ids["3"] else None) == expect3


@pytest.mark.parametrize("alignment", [
    "dtw",
    # The thesis' eq. 3-5 pairs columns by position: an extra column shifts every later
    # one (82.7 % mean, 8 of these 20 scenes named wrong on 17 Dec 2026).
    pytest.param("position", marks=pytest.mark.xfail(
        strict=True, reason="by position the default profile does not yet hold on these scenes")),
])
def test_nearest_matrix_is_the_own_class_with_similarity_90(
        library: dict[str, Chain], alignment: str) -> None:
    """Clean scenes of both styles with the default profile: the nearest of the ten
    printed matrices is the scene's own action, at a mean similarity of at least 90 %,
    under the default similarity (columns aligned by dynamic time warping)."""
    own: list[float] = []
    for action in ACTIONS:
        for style in ("a", "b"):
            rec = simulate_action(action, seed=26, style=style)
            chain = chain_from_recording(rec, PROFILES[DEFAULT_PROFILE])
            sims = {a: similarity(chain, c, alignment=alignment) for a, c in library.items()}
            assert max(sims, key=lambda a: sims[a]) == action, (action, style)
            own.append(sims[action])
    assert float(np.mean(own)) >= 90.0

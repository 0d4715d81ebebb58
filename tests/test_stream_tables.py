"""The stream's table lookups give the codes of the decision functions they stand for:
the static relation's conditions of one shape (a table of them), and the robust stream's
end of a frame (static conditions, motion and contact rules as bits of one buffer, the
answers looked up in tables built by the decision functions themselves), compared as
properties over random pairs with the expressions they replace."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from esec.params import PROFILES, ROBUST, Params
from esec.relations import static_from_planes


@pytest.mark.parametrize("profile", sorted(PROFILES))
def test_static_table_agrees_with_the_masks_path(profile: str) -> None:
    """Conditions of one shape take the decision from its table of their combinations,
    broadcasting ones the masks' path (here: the pairs on an extra axis, the neighbour
    test without it); both give the same codes."""
    params = PROFILES[profile]
    rng = np.random.default_rng(3)
    n = 2000
    lo = rng.integers(0, 5, (3, n)) * 0.1
    a = np.concatenate((lo, lo + rng.integers(0, 4, (3, n)) * 0.1))
    lo = rng.integers(0, 5, (3, n)) * 0.1
    b = np.concatenate((lo, lo + rng.integers(0, 4, (3, n)) * 0.1))
    b[:, ::7] = a[:, ::7]  # equal boxes
    a[0, ::11] = np.nan  # an invisible object
    touch = rng.random(n) < 0.3
    near = rng.random(n) < 0.8
    masks = static_from_planes(a[:, None], b[:, None], touch[None], params, 0.01, near=near)
    assert masks.shape == (1, n)
    table = static_from_planes(a, b, touch, params, 0.01, near=near)
    np.testing.assert_array_equal(table, masks[0])
    assert len(set(table.tolist())) >= 5  # several relations occur


def _grid_planes(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Planes ``(6, n)`` of two boxes per pair on a coarse grid (equal bounds, shared
    faces, nested and equal boxes are common), some of them NaN (an unseen object)."""
    lo = rng.integers(0, 6, (2, n, 3)) * 0.1
    boxes = np.concatenate([lo, lo + rng.integers(0, 5, (2, n, 3)) * 0.1], axis=-1)
    a, b = boxes
    same = rng.random(n) < 0.2
    b[same] = a[same]
    a[rng.random(n) < 0.05] = np.nan
    b[rng.random(n) < 0.05] = np.nan
    return np.ascontiguousarray(a.T), np.ascontiguousarray(b.T)


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([1, 2, 7, 40, 5000]),
       st.sampled_from(["faces", "lateral"]))
def test_static_bits_give_the_codes_of_static_from_planes(seed: int, n: int, around: str
                                                          ) -> None:
    """The stream's static codes by table (the conditions as bits, their category, then
    the neighbour test and the touch state) are those of the expressions (whose seven
    conditions take a table of their own), at a frame's few pairs and a block's many."""
    from esec.evidence import _overlap
    from esec.relations import (
        STATIC_BITS,
        static_bits,
        static_category_table,
        static_from_planes,
        static_of_category,
    )

    rng = np.random.default_rng(seed)
    params = Params(around=around)
    a, b = _grid_planes(rng, n)
    touch = rng.random(n) < 0.3
    near = rng.random(n) < 0.8
    # Margins that the grid's height differences meet exactly, none, and any.
    margin = rng.choice([0.0, 0.1, 0.2, 0.005], n) if seed % 2 else rng.random(n) * 0.05
    ov = _overlap(a, b)
    bits = np.zeros((STATIC_BITS, n), dtype=np.bool_)
    static_bits(np.stack((a, b), axis=1), ov, margin, bits)
    index = (1 << np.arange(STATIC_BITS)) @ bits
    got = static_of_category(static_category_table()[index], near, touch, around)
    want = static_from_planes(a, b, touch, params, margin, overlap=ov, near=near)
    assert np.array_equal(got, want)


@settings(max_examples=150, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 60), st.sampled_from(["faces", "lateral"]),
       st.booleans(), st.booleans())
def test_pair_coder_gives_the_contact_and_triples_of_the_expressions(
        seed: int, n: int, around: str, evidence: bool, reach: bool) -> None:
    """The stream's end of a frame, from one buffer of conditions and table lookups,
    gives what the expressions give pair for pair: the touch, hold and arrival token of
    _contact (near given), and the packed (touch, static, dynamic) triple of
    static_from_planes, the dynamic codes and the packing. Distances on the thresholds,
    just below and just above them; the buffer is reused from frame to frame (three
    frames, each starting from the states of the last)."""
    from esec.evidence import (
        _codes,
        _contact,
        _free_step,
        _Held,
        _overlap,
        _packed_step,
        _PairCoder,
        _Step,
        _tolerances,
    )
    from esec.relations import static_from_planes

    rng = np.random.default_rng(seed)
    params = Params(around=around)
    coder = _PairCoder(around)
    tol = _tolerances(np.float64(rng.choice([0.0, 0.002])), np.bool_(evidence),  # type: ignore[arg-type]
                      dataclasses.replace(ROBUST, around=around))
    n_obj = 6
    ic, jc = rng.integers(0, n_obj, (2, n))

    def near_and_off(*levels: float) -> np.ndarray:
        at = np.array(levels)
        pool = np.concatenate([at, at - 1e-4, at + 1e-4, rng.random(4) * 0.3])
        return rng.choice(pool, n)

    state = _Held(*(rng.random((3, n)) < 0.4))
    for _ in range(3):
        a, b = _grid_planes(rng, n)
        ov = _overlap(a, b)
        gap = near_and_off(float(tol.enter), float(tol.leave), float(tol.far),
                           float(tol.hold), float(tol.comove))
        rel = near_and_off(float(tol.move_on))
        dist = rng.random(n)
        dist_r = dist - near_and_off(float(tol.depart))
        enter, keep = gap <= tol.enter, gap <= tol.leave
        support, together, still, both, may_arrive, at_rest_only, within, gc, ma = (
            rng.random((9, n)) < [[0.3], [0.3], [0.5], [0.9], [0.5], [0.5], [0.8], [0.2],
                                  [0.2]])
        moving = rng.random(n_obj) < 0.5
        free = _free_step(ic, jc, n_obj) if reach else None
        touch, want = _contact(_Step, state, tol, enter, keep, gap, support, dist, dist_r,
                               rel, together, still, both, may_arrive, free, at_rest_only)
        got, held = coder(np.stack((a, b), axis=1), ov, tol, within, gc, ma, moving, ic, jc,
                          want.near, rel, dist - dist_r, gap,
                          None if free is None else free(want.near), support, together,
                          still, both, may_arrive, at_rest_only, state)
        for x, y in ((held.near, want.near), (held.held, want.held),
                     (held.token, want.token)):
            assert np.array_equal(x, y)
        nb = within | touch
        static = static_from_planes(a, b, touch, params, tol.inside, overlap=ov, near=nb)
        triples = _packed_step(touch, static, _codes(touch, gc, ma, moving[ic], moving[jc],
                                                     nb))
        assert got.dtype == np.int16
        assert np.array_equal(got, triples)
        state = want

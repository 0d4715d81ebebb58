"""The batch chain builder on hand-made relation codes: role rows, converse, U, event
columns, the temporal filter (thesis §4.2-4.3; spec-notes "Roles and chains")."""

from __future__ import annotations

import json
from collections.abc import Sequence

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from esec.chain import (
    N_PAIRS,
    ROW_LABELS,
    Chain,
    HoldFilter,
    chain_from_json,
    esec_from_relations,
    hold_filter,
    row_index,
    sec_from_chain,
)
from esec.errors import ChainError
from esec.params import Params
from esec.recording import ObjectInfo
from esec.symbols import Aspect, Symbol

S = Symbol


def reference_filter(raw: Sequence[int], m: int) -> list[int]:
    """The rule written out literally: accept a change once the last m raw values agree."""
    out: list[int] = []
    for f, v in enumerate(raw):
        if f == 0 or (f + 1 >= m and all(raw[g] == v for g in range(f - m + 1, f + 1))):
            out.append(v)
        else:
            out.append(out[-1])
    return out


def test_hold_filter_example() -> None:
    raw = [S.N, S.N, S.T, S.N, S.T, S.T, S.T, S.N, S.N]
    got = hold_filter(np.array(raw, dtype=np.int8), 3).tolist()
    assert got == [S.N] * 6 + [S.T] * 3  # T accepted at 6 (held 4..6); N at 7-8 not yet
    assert hold_filter(np.array(raw, dtype=np.int8), 1).tolist() == raw


@settings(max_examples=200, deadline=None)
@given(
    hnp.arrays(np.int8, st.tuples(st.integers(1, 25), st.integers(1, 4)),
               elements=st.integers(0, 3)),
    st.integers(1, 5),
)
def test_hold_filter_matches_rule_and_streaming(raw: np.ndarray, m: int) -> None:
    got = hold_filter(raw, m)
    for c in range(raw.shape[1]):
        assert got[:, c].tolist() == reference_filter(raw[:, c].tolist(), m)
    stream = HoldFilter(m)
    assert np.array_equal(np.stack([stream.push(r) for r in raw]), got)


OBJS = [ObjectInfo("hand", "hand"), ObjectInfo("table", "ground"), ObjectInfo("c1")]
# Pairs of 3 objects: (hand,table)=0, (hand,c1)=1, (table,c1)=2.


Row = tuple[Sequence[int], Sequence[int], Sequence[int]]


def codes(rows: Sequence[Row]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = np.array([r[0] for r in rows], dtype=np.int8)
    s = np.array([r[1] for r in rows], dtype=np.int8)
    d = np.array([r[2] for r in rows], dtype=np.int8)
    return t, s, d


def cell(chain: Chain, aspect: Aspect, pair: tuple[str, str], c: int) -> Symbol:
    return Symbol(int(chain.matrix[row_index(aspect, pair), c]))


def test_rows_undefined_until_roles_and_columns_on_change() -> None:
    far = ((S.N, S.N, S.T), (S.O, S.O, S.To), (S.Q, S.Q, S.HT))
    near = ((S.N, S.N, S.T), (S.Ab, S.Ab, S.To), (S.S, S.GC, S.HT))
    grasp = ((S.N, S.T, S.T), (S.Ab, S.ArT, S.To), (S.S, S.HT, S.HT))
    rows = [far, far, near, near, near, grasp, grasp]
    t, s, d = codes(rows)
    chain, roles = esec_from_relations(t, s, d, np.ones((7, 3), bool), OBJS, params=Params())
    assert chain.n_columns == 3 and chain.frames == (0, 2, 5)
    assert chain.accepted_frames == chain.frames
    assert roles.as_ids()["1"] == "c1" and roles.starts["1"] == 5
    # H,G is known from the first column; H,1 and 1,G are U until c1 becomes object 1.
    assert cell(chain, Aspect.TOUCH, ("H", "G"), 0) == S.N
    assert cell(chain, Aspect.STATIC, ("H", "G"), 1) == S.Ab
    for aspect in Aspect:
        assert cell(chain, aspect, ("H", "1"), 1) == S.U
        assert cell(chain, aspect, ("1", "G"), 1) == S.U
    assert cell(chain, Aspect.TOUCH, ("H", "1"), 2) == S.T
    assert cell(chain, Aspect.DYNAMIC, ("H", "1"), 2) == S.HT
    # (table, c1) is stored from the table's point of view (To = table on top of c1 here);
    # the row (1, G) reads it from c1's: Bo.
    assert cell(chain, Aspect.STATIC, ("1", "G"), 2) == S.Bo
    # Rows of pairs whose roles never exist stay U.
    assert np.all(chain.matrix[row_index(Aspect.TOUCH, ("2", "3"))] == S.U)
    assert chain.roles == {"hand": "hand", "ground": "table", "1": "c1", "2": None, "3": None}
    # to_dict() is the esec.chain/1 document, to_json() its text; both read back the same.
    doc = chain.to_dict()
    assert isinstance(doc, dict) and json.loads(chain.to_json()) == doc
    assert chain_from_json(json.loads(chain.to_json(indent=1))).equals(chain)


def test_converse_applies_only_to_reversed_pairs() -> None:
    # Order c1, hand, table: pair (c1, hand) is stored from c1's view; row (H, 1) from H's.
    objs = [ObjectInfo("c1"), ObjectInfo("hand", "hand"), ObjectInfo("table", "ground")]
    # Pairs: (c1,hand)=0, (c1,table)=1, (hand,table)=2.
    row = ((S.T, S.T, S.N), (S.Be, S.To, S.Ab), (S.HT, S.HT, S.S))
    t, s, d = codes([row])
    chain, _ = esec_from_relations(t, s, d, np.ones((1, 3), bool), objs, params=Params())
    assert cell(chain, Aspect.STATIC, ("H", "1"), 0) == S.Ab    # converse of Be
    assert cell(chain, Aspect.STATIC, ("1", "G"), 0) == S.To    # c1 first: as stored
    assert cell(chain, Aspect.STATIC, ("H", "G"), 0) == S.Ab    # hand first: as stored


def test_filter_delays_columns_and_records_both_frames() -> None:
    a = ((S.N, S.N, S.T), (S.Ab, S.Ab, S.To), (S.S, S.S, S.HT))
    b = ((S.N, S.T, S.T), (S.Ab, S.ArT, S.To), (S.S, S.HT, S.HT))
    rows = [a, a, b, a, b, b, b, b, a, b]  # one-frame flicker at 2 and 8
    t, s, d = codes(rows)
    vis = np.ones((10, 3), bool)
    off, _ = esec_from_relations(t, s, d, vis, OBJS, params=Params())
    assert off.n_columns == 6  # every flicker is an event without the filter
    on, roles = esec_from_relations(t, s, d, vis, OBJS, params=Params(min_hold_frames=3))
    assert on.n_columns == 2
    assert on.frames == (0, 4) and on.accepted_frames == (0, 6)
    # Roles saw the filtered touch: c1 became 1 when the touch was accepted.
    assert roles.starts["1"] == 6


def test_sec_is_the_touch_rows_with_their_own_columns() -> None:
    a = ((S.N, S.N, S.T), (S.Ab, S.Ab, S.To), (S.S, S.S, S.HT))
    b = ((S.N, S.N, S.T), (S.Ab, S.Ab, S.To), (S.GC, S.S, S.HT))
    c = ((S.N, S.T, S.T), (S.Ab, S.ArT, S.To), (S.S, S.HT, S.HT))
    t, s, d = codes([a, b, c])
    chain, _ = esec_from_relations(t, s, d, np.ones((3, 3), bool), OBJS, params=Params())
    sec = sec_from_chain(chain)
    assert chain.n_columns == 3 and sec.n_columns == 2 and sec.frames == (0, 2)
    assert sec.row_labels == ROW_LABELS[:N_PAIRS]


def test_roles_given_by_caller_override_declared() -> None:
    objs = [ObjectInfo("a"), ObjectInfo("b"), ObjectInfo("c")]
    row = ((S.N, S.T, S.T), (S.O, S.Ab, S.To), (S.Q, S.HT, S.HT))
    t, s, d = codes([row])
    chain, roles = esec_from_relations(
        t, s, d, np.ones((1, 3), bool), objs, roles={"hand": "b", "ground": "a"}, params=Params())
    assert chain.roles["hand"] == "b" and roles.how["hand"] == "given by the caller"
    assert chain.roles["1"] == "c"


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"roles": {"hand": "nobody"}}, "unknown object id 'nobody'"),
        ({"roles": {"chef": "hand"}}, "unknown role 'chef'"),
        ({"roles": {"hand": "table"}}, "same object"),
    ],
)
def test_bad_roles_are_errors(kwargs: dict[str, object], match: str) -> None:
    t, s, d = codes([((S.N,) * 3, (S.O,) * 3, (S.Q,) * 3)])
    with pytest.raises(ChainError, match=match):
        esec_from_relations(t, s, d, np.ones((1, 3), bool), OBJS, source="x.json",
                            **kwargs, params=Params())  # type: ignore[arg-type]


def test_shape_errors_name_the_source() -> None:
    t, s, d = codes([((S.N,) * 3, (S.O,) * 3, (S.Q,) * 3)])
    with pytest.raises(ChainError, match=r"x\.json: static: expected shape"):
        esec_from_relations(t, s[:, :2], d, np.ones((1, 3), bool), OBJS, source="x.json",
                            params=Params())
    with pytest.raises(ChainError, match=r"x\.json: visible"):
        esec_from_relations(t, s, d, np.ones((1, 2), bool), OBJS, source="x.json",
                            params=Params())


def test_inference_without_boxes_is_an_error() -> None:
    objs = [ObjectInfo("a"), ObjectInfo("b"), ObjectInfo("c")]
    t, s, d = codes([((S.N,) * 3, (S.O,) * 3, (S.Q,) * 3)])
    with pytest.raises(ChainError, match="not declared"):
        esec_from_relations(t, s, d, np.ones((1, 3), bool), objs, params=Params())


def test_chop_like_recording_destroys_2_and_hands_3_to_the_larger_fragment() -> None:
    # Hand (cube) holds a knife (1) on a cucumber (2) lying on the table; at frame 4 the
    # cucumber is gone and two halves (its fragments) lie there, the knife touching both.
    from esec.chain import extraction_from_recording
    from esec.recording import recording_from_boxes

    n_frames = 7
    nan6 = [np.nan] * 6
    boxes = np.full((n_frames, 6, 6), np.nan)
    for f in range(n_frames):
        boxes[f, 0] = [-1, -1, -0.05, 1, 1, 0]                       # table
        boxes[f, 1] = [0.0, 0.0, 0.20, 0.08, 0.08, 0.28]             # hand
        boxes[f, 2] = [0.02, 0.02, 0.06, 0.06, 0.06, 0.20]           # knife under the hand
        boxes[f, 3] = [-0.1, 0.0, 0.0, 0.2, 0.08, 0.06] if f < 4 else nan6  # cucumber
        boxes[f, 4] = [-0.1, 0.0, 0.0, 0.02, 0.08, 0.06] if f >= 4 else nan6  # small half
        boxes[f, 5] = [0.06, 0.0, 0.0, 0.2, 0.08, 0.06] if f >= 4 else nan6   # large half
    boxes[:2, 2, 2] = 0.07  # the knife is lowered onto the cucumber at frame 2
    ids = ["table", "hand", "knife", "cuc", "half_a", "half_b"]
    rec = recording_from_boxes(ids, boxes, fps=10.0, roles={"hand": "hand", "ground": "table"},
                               parents={"half_a": "cuc", "half_b": "cuc"})
    ex = extraction_from_recording(rec)
    assert ex.chain.roles == {"hand": "hand", "ground": "table", "1": "knife", "2": "cuc",
                              "3": "half_b"}
    c = ex.chain.frames.index(4)
    for pair in (("H", "2"), ("1", "2"), ("2", "3"), ("2", "G")):
        assert all(cell(ex.chain, a, pair, c) == S.X for a in Aspect)
    assert cell(ex.chain, Aspect.TOUCH, ("3", "G"), c) == S.T
    assert cell(ex.chain, Aspect.TOUCH, ("H", "3"), c) == S.N
    assert cell(ex.chain, Aspect.TOUCH, ("H", "3"), c - 1) == S.U
    assert "largest box" in ex.roles.how["3"]


def test_a_chains_roles_are_read_only_so_a_shared_chain_cannot_be_changed() -> None:
    import pickle

    import esec

    chain = esec.chain_from_recording(esec.simulate_action("push", seed=2, index=0))
    with pytest.raises(TypeError):
        chain.roles["hand"] = "ghost"
    assert dict(chain.roles) == chain.roles and chain.roles["hand"] is not None
    assert pickle.loads(pickle.dumps(chain)).roles == chain.roles
    # the packaged library is cached: a user's attempt on one copy never reaches the next
    with pytest.raises(TypeError):
        esec.load_library()["push"].chain.roles["hand"] = "ghost"
    assert esec.load_library()["push"].chain.roles.get("hand") != "ghost"


def test_value_types_print_a_summary_not_their_arrays() -> None:
    import esec

    rec = esec.simulate_action("push", seed=2, index=0)
    chain = esec.chain_from_recording(rec)
    method = esec.chain_method("esec", rule="thesis").fit(
        [esec.simulate_action(a, seed=2, index=i) for a in ("push", "take_down")
         for i in range(2)])
    prediction = method.predict_early(rec)
    for value, must in ((rec, f"{rec.n_frames} frames"), (chain, f"{chain.n_columns} columns"),
                        (prediction, f"label={prediction.label!r}")):
        text = repr(value)
        assert must in text and len(text) < 400 and "array(" not in text, text

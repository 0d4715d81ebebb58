"""The maniac-graph reader and the chains of key-frame graphs, on synthetic fixtures that
reproduce the quirks of the published files (tests/maniac_graphs.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from esec.chain import N_PAIRS, row_index
from esec.compare import similarity
from esec.errors import DatasetError, RecordingError
from esec.keyframes import extraction_from_graph, samples_from_graph_dataset
from esec.readers.maniac_graph import demonstration_folders, read_keyframe_graph
from esec.symbols import Aspect, Symbol
from maniac_graphs import chop, graph_xml, put_on_top, write_demo


def _row(chain, aspect: Aspect, pair: tuple[str, str]) -> list[str]:
    return [Symbol(int(v)).name for v in chain.matrix[row_index(aspect, pair)]]


def test_several_hand_ids_are_one_hand_track(tmp_path: Path) -> None:
    g = read_keyframe_graph(write_demo(tmp_path / "PUT_ON_TOP_SECs" / "D_01", *put_on_top()))
    assert g.label == "put_on_top"
    ext = extraction_from_graph(g)
    assert ext.graph_roles.hand == ("13", "16")
    assert "merged" in ext.graph_roles.hand_how
    # The hand holds the cup across the renumbering (13 -> 16): touching, never absent.
    assert _row(ext.chain, Aspect.TOUCH, ("H", "1")) == ["U", "T", "T", "T", "N"]
    assert ext.chain.roles["1"] == "4" and ext.chain.roles["2"] == "5"
    # The arm rests on the table throughout but is the hand's side, not an object.
    assert "20" not in ext.roles.ids and ext.graph_roles.parts == ("20",)
    # The hand is seen from the first key frame to the last (eq. 7), in video frames.
    assert (ext.first, ext.last) == (0, 170)
    assert ext.chain.frames[0] == 0 and ext.chain.frames[-1] == 130


def test_no_hand_class_infers_the_hand_and_says_so(tmp_path: Path) -> None:
    classes, kfs = put_on_top(hands=("13", "13"), hand_class="null")
    g = read_keyframe_graph(write_demo(tmp_path / "PUT_ON_TOP_SECs" / "D_02", classes, kfs))
    ext = extraction_from_graph(g)
    assert ext.graph_roles.hand == ("13",)
    assert ext.graph_roles.hand_how.startswith("inferred")
    assert "inferred" in ext.roles.how["hand"]
    assert ext.chain.roles["1"] == "4"


def test_ground_is_the_null_segment_the_most_objects_touch_longest(tmp_path: Path) -> None:
    classes, kfs = put_on_top()
    # A second null segment (a wall) that only the cup touches, once.
    classes = {**classes, "7": "null"}
    kfs = [(f, {**nodes, "7": (0.0, 0.0, 1.5)}, [*touch, *([("4", "7")] if f == 100 else [])])
           for f, nodes, touch in kfs]
    ext = extraction_from_graph(read_keyframe_graph(
        write_demo(tmp_path / "PUT_ON_TOP_SECs" / "D_03", classes, kfs)))
    assert ext.graph_roles.ground == "3"
    assert "inferred among the null segments" in ext.roles.how["ground"]


def test_vanishing_segment_is_absent_in_that_key_frame(tmp_path: Path) -> None:
    g = read_keyframe_graph(write_demo(tmp_path / "PUT_ON_TOP_SECs" / "D_04",
                                       *put_on_top(vanish=True)))
    assert not g.present[2, g.index("4")]
    ext = extraction_from_graph(g)
    for aspect in Aspect:
        assert "A" in _row(ext.chain, aspect, ("H", "1"))


@pytest.mark.parametrize("fragment", ["Slice", "Cucumber"])
def test_fragments_destroy_the_cut_object_and_take_role_3(tmp_path: Path, fragment: str) -> None:
    ext = extraction_from_graph(read_keyframe_graph(
        write_demo(tmp_path / "CHOPPING_SECs" / "D_01", *chop(fragment))))
    roles = ext.chain.roles
    assert (roles["1"], roles["2"], roles["3"]) == ("6", "4", "9")  # knife, cucumber, piece
    assert ext.graph_roles.fragments == {"9": "4"}
    # As in the chop matrix (Fig. 5.19): object 2 is X from the cut on, in all aspects.
    touch_12 = _row(ext.chain, Aspect.TOUCH, ("1", "2"))
    cut = touch_12.index("X")
    assert touch_12[cut - 1] == "T" and set(touch_12[cut:]) == {"X"}
    assert set(_row(ext.chain, Aspect.DYNAMIC, ("2", "G"))[cut:]) == {"X"}
    assert _row(ext.chain, Aspect.TOUCH, ("3", "G"))[cut] == "T"


def test_a_later_segment_of_another_class_is_no_fragment(tmp_path: Path) -> None:
    ext = extraction_from_graph(read_keyframe_graph(
        write_demo(tmp_path / "CHOPPING_SECs" / "D_02", *chop("Plate"))))
    assert ext.graph_roles.fragments == {}
    assert "X" not in _row(ext.chain, Aspect.TOUCH, ("1", "2"))


def test_sec_dat_with_a_column_more_is_noted_and_the_edges_win(tmp_path: Path) -> None:
    classes, kfs = put_on_top()
    plain = read_keyframe_graph(write_demo(tmp_path / "A_SECs" / "D_1", classes, kfs))
    # Rows "id1 id2 v1 .. vK", tab-separated, each ending with a tab; one value too many.
    sec = "4\t3\t1\t1\t0\t0\t0\t0\t0\t\n5\t3\t1\t1\t1\t1\t1\t1\t1\t\n"
    extra = read_keyframe_graph(write_demo(tmp_path / "A_SECs" / "D_2", classes, kfs, sec))
    assert extra.sec_dat is not None and len(extra.sec_dat[("4", "3")]) == 7
    assert any("SEC.dat has 7 columns for 6 key frames" in n for n in extra.notes)
    assert not any("disagrees" in n for n in extra.notes)  # the common columns agree
    assert extraction_from_graph(extra).chain.equals(extraction_from_graph(plain).chain)


def test_sec_dat_that_disagrees_is_noted(tmp_path: Path) -> None:
    classes, kfs = put_on_top()
    sec = "4\t3\t0\t1\t0\t0\t0\t0\t\n"
    g = read_keyframe_graph(write_demo(tmp_path / "A_SECs" / "D_1", classes, kfs, sec))
    assert any("disagrees with the GraphML edges in 1 of 6" in n for n in g.notes)


def test_static_rows_do_not_count_in_similarity(tmp_path: Path) -> None:
    ext = extraction_from_graph(read_keyframe_graph(
        write_demo(tmp_path / "PUT_ON_TOP_SECs" / "D_01", *put_on_top())))
    chain = ext.chain
    assert chain.kind == "sec+dsr"
    m = chain.matrix.copy()
    m[N_PAIRS:2 * N_PAIRS] = np.where(m[N_PAIRS:2 * N_PAIRS] == Symbol.O, Symbol.Ab,
                                      m[N_PAIRS:2 * N_PAIRS])
    other = type(chain)(m, chain.frames, chain.accepted_frames, chain.roles, "x",
                        static_rows=False)
    assert similarity(chain, other) == 100.0
    m2 = chain.matrix.copy()
    m2[2 * N_PAIRS + 3, -1] = Symbol.GC  # one dynamic cell differs: counted
    assert similarity(chain, type(chain)(m2, static_rows=False)) < 100.0


def test_json_round_trip_keeps_the_kind(tmp_path: Path) -> None:
    from esec.chain import chain_from_json

    ext = extraction_from_graph(read_keyframe_graph(
        write_demo(tmp_path / "PUT_ON_TOP_SECs" / "D_01", *put_on_top())))
    back = chain_from_json(ext.chain.to_dict())
    assert back.kind == "sec+dsr" and back.equals(ext.chain)


def test_data_set_folders_at_any_depth(tmp_path: Path) -> None:
    write_demo(tmp_path / "training" / "PUT_ON_TOP_SECs" / "Demo_01", *put_on_top())
    write_demo(tmp_path / "test" / "CHOPPING_SECs" / "Demo_07", *chop())
    (tmp_path / "test" / "CHOPPING_SECs" / "Demo_07" / "KeyFrame_000010.png").write_bytes(b"")
    (tmp_path / "other" / "notes").mkdir(parents=True)
    folders = demonstration_folders(tmp_path)
    assert [f.name for f in folders] == ["Demo_07", "Demo_01"]
    samples = samples_from_graph_dataset(tmp_path)
    assert sorted(s.label for s in samples) == ["chopping", "put_on_top"]
    with pytest.raises(DatasetError, match="no <ACTION>_SECs"):
        demonstration_folders(tmp_path / "other")


# ------------------------------------------------------------------- malformed GraphML

_OK = graph_xml({"3": "null", "4": "Cup"}, [(5, {"3": (0, 0, 1), "4": (0, 0.1, 1)},
                                             [("3", "4")])])


@pytest.mark.parametrize(("text", "where", "what"), [
    ("<GraphML><KeyFrame ID='1'>", "line 1, column", "not XML"),
    (_OK.replace('type="Unknown" id="4"', 'type="Unknown"'), "line 9 (KeyFrame 5): <Node>",
     "no id attribute"),
    (_OK.replace('source="3"', 'source="8"'), "line 10 (KeyFrame 5): <Edge>",
     "source '8' is not a Node of this key frame"),
    (_OK.replace('pos_Y="0.1"', 'pos_Y="0,1"'), "line 9 (KeyFrame 5): <Node>",
     "pos_Y: expected a number, got '0,1'"),
    (_OK.replace('pos_Y="0.1"', 'pos_Y="nan"'), "line 9 (KeyFrame 5): <Node>",
     "pos_Y: expected a finite number"),
    (_OK.replace("Touching", "Above"), "line 10 (KeyFrame 5): <Edge>",
     "relation: expected Touching or NoConnection, got 'Above'"),
    (_OK.replace('ID="5"', 'ID="five"'), "line 7: <KeyFrame>", "ID: expected a frame number"),
    ("<Graph/>", "line 1", "expected a <GraphML> document"),
])
def test_malformed_graphml_names_file_and_place(
    tmp_path: Path, text: str, where: str, what: str
) -> None:
    demo = tmp_path / "CUTTING_SECs" / "D_1"
    demo.mkdir(parents=True)
    (demo / "GraphML.xml").write_text(text, encoding="utf-8")
    with pytest.raises(RecordingError) as info:
        read_keyframe_graph(demo)
    msg = str(info.value)
    assert msg.startswith(f"{demo / 'GraphML.xml'}: {where}")
    assert what in msg


def test_the_fixture_itself_reads(tmp_path: Path) -> None:
    demo = tmp_path / "CUTTING_SECs" / "D_1"
    demo.mkdir(parents=True)
    (demo / "GraphML.xml").write_text(_OK, encoding="utf-8")
    g = read_keyframe_graph(demo)
    assert g.ids == ("3", "4") and g.touching[0, 0, 1] and g.frames == (5,)


def test_missing_graph_file(tmp_path: Path) -> None:
    with pytest.raises(RecordingError, match=r"no GraphML\.xml in it"):
        read_keyframe_graph(tmp_path)

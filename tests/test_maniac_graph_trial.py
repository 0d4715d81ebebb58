"""Key-frame graphs (``--from maniac-graph``) after the new-user trial of issue 12
(newuser5): --hand/--ground work and options that do not apply are refused; an unlabelled,
renumbered hand is one track; role frames are video frames; the coordinate limit, no raw
numpy warning, no untouched null ground, a one-class evaluation, skipped folders, SEC.dat
strangers, the key frame of missing edges; "changes" and --explain of a key-frame chain."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import pytest

from esec.cli import main
from esec.errors import LimitError, RecordingError
from esec.keyframes import extraction_from_graph
from esec.readers.maniac_graph import read_keyframe_graph
from maniac_graphs import KeyFrame, chop, put_on_top, write_demo


def _run(capsys: pytest.CaptureFixture[str], *argv: str | Path) -> tuple[int, str, str]:
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def _one_error(capsys: pytest.CaptureFixture[str], *argv: str | Path) -> str:
    code, out, err = _run(capsys, *argv)
    assert code == 2, err
    assert out == "" and "Traceback" not in err
    assert len(err.splitlines()) == 1, err
    return err


def _unlabelled_renumbered() -> tuple[dict[str, str], list[KeyFrame]]:
    """put_on_top with the hand as two null segments (13 until the lift, then 16), both
    seen at the switch key frame, and no Arm: the hand is nowhere labelled."""
    classes, kfs = put_on_top(hand_class="null")
    del classes["20"]
    out: list[KeyFrame] = []
    for k, (fid, nodes, touching) in enumerate(kfs):
        nodes = {i: p for i, p in nodes.items() if i != "20"}
        touching = [t for t in touching if "20" not in t]
        if k == 2:  # the switch: the old id is still there, where the new one starts
            nodes = {**nodes, "13": nodes["16"]}
            touching = [*touching, ("13", "4")]
        out.append((fid, nodes, touching))
    return classes, out


@pytest.fixture()
def demo(tmp_path: Path) -> Path:
    return write_demo(tmp_path / "PUT_ON_TOP_SECs" / "Put_01", *put_on_top())


# ------------------------------------------------------------------ finding 2: options


def test_hand_and_ground_options_work_for_key_frame_graphs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    d = write_demo(tmp_path / "PUT_ON_TOP_SECs" / "P_01", *_unlabelled_renumbered())
    code, out, err = _run(capsys, "extract", d, "--from", "maniac-graph", "--json",
                          "--hand", "13,16", "--ground", "3")
    assert code == 0, err
    doc = json.loads(out)
    assert doc["hand_segments"] == ["13", "16"]
    assert doc["how"]["hand"].startswith("given: segments 13, 16")
    assert doc["roles"]["1"] == "4" and doc["roles"]["ground"] == "3"
    code, out, err = _run(capsys, "extract", d, "--from", "maniac-graph", "--json",
                          "--hand", "4")  # the user's word wins, even a strange one
    assert code == 0 and json.loads(out)["hand_segments"] == ["4"]
    err = _one_error(capsys, "extract", d, "--from", "maniac-graph", "--hand", "999")
    assert str(d) in err and "no segment '999'" in err
    write_demo(tmp_path / "CHOPPING_SECs" / "C_0", *chop())  # two classes to train on
    err = _one_error(capsys, "classify", d, "--from", "maniac-graph", "--train", tmp_path,
                     "--hand", "13,999")
    assert str(d) in err and "999" in err
    err = _one_error(capsys, "extract", d, "--from", "maniac-graph", "--ground", "77")
    assert "ground: no segment '77'" in err


@pytest.mark.parametrize("argv", [
    ("extract", "--fps", "25"), ("extract", "--units", "mm"), ("extract", "--up", "+z"),
    ("extract", "--classes", "nonexistent.json"), ("extract", "--exclude-other-hand"),
    ("extract", "--min-hold", "3"), ("extract", "--esec"), ("extract", "--profile", "thesis"),
    ("classify", "--train", "TRAIN", "--fps", "25"),
    ("predict", "--train", "TRAIN", "--strict"),
    ("evaluate", "--cv", "2", "--units", "mm"), ("evaluate", "--cv", "2", "--workers", "2"),
    ("convert", "--out", "OUT", "--up", "+z"),
])
def test_options_that_do_not_apply_to_key_frame_graphs_are_refused(
    demo: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: tuple[str, ...]
) -> None:
    command, *rest = argv
    rest = [str(demo.parent.parent) if a == "TRAIN" else str(tmp_path / "o") if a == "OUT"
            else a for a in rest]
    target = demo.parent.parent if command == "evaluate" else demo
    err = _one_error(capsys, command, target, "--from", "maniac-graph", *rest)
    option = next(a for a in rest if a.startswith("--") and a not in ("--train", "--cv",
                                                                         "--out"))
    assert f"{option} does not apply with --from maniac-graph" in err
    assert not (tmp_path / "o").exists()


def test_episodes_of_a_key_frame_graph_is_one_error(
    demo: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert "not a stream to cut into episodes" in _one_error(
        capsys, "episodes", demo, "--from", "maniac-graph")


# ------------------------------------------------------------------ finding 1: the hand


def test_an_unlabelled_renumbered_hand_is_one_track_not_the_carried_object(
    tmp_path: Path
) -> None:
    g = read_keyframe_graph(write_demo(tmp_path / "PUT_ON_TOP_SECs" / "P_01",
                                       *_unlabelled_renumbered()))
    ext = extraction_from_graph(g)
    # Each hand id alone changes contact once; the cup (4) changes more. Joined, the two
    # ids move by themselves, which the cup never does.
    assert ext.graph_roles.hand == ("13", "16")
    assert "one track renumbered" in ext.graph_roles.hand_how
    assert "next segment 4 (Cup)" in ext.graph_roles.hand_how
    assert ext.chain.roles["1"] == "4" and ext.chain.roles["2"] == "5"
    assert ext.warnings == ()


def test_far_apart_unlabelled_segments_are_not_joined(tmp_path: Path) -> None:
    from esec.params import default_params

    g = read_keyframe_graph(write_demo(tmp_path / "PUT_ON_TOP_SECs" / "P_01",
                                       *_unlabelled_renumbered()))
    # Joining needs the next id to start where the last one was: with no distance
    # allowed, the two hand ids stay two candidates.
    ext = extraction_from_graph(g, default_params().with_(hand_join_distance=-1.0))
    assert len(ext.graph_roles.hand) == 1


def test_hand_segments_never_visible_are_an_error_not_an_inference(tmp_path: Path) -> None:
    classes, kfs = put_on_top()
    hidden = [(f, {i: p for i, p in n.items() if i not in ("13", "16")},
               [t for t in ts if "13" not in t and "16" not in t]) for f, n, ts in kfs]
    g = read_keyframe_graph(write_demo(tmp_path / "PUSHING_SECs" / "P_01", classes, hidden))
    with pytest.raises(RecordingError, match=r"hand: never seen: the segments of class "
                       r"Hand \(13, 16\) have no Node"):
        extraction_from_graph(g)


def test_an_inferred_hand_that_never_changes_contact_is_warned(tmp_path: Path) -> None:
    table, a, b = (0.0, 0.3, 1.0), (0.0, 0.25, 1.0), (0.3, -0.2, 0.9)
    kfs: list[KeyFrame] = [(f, {"3": table, "4": a, "5": (b[0] + 0.1 * k, *b[1:])},
                            [("3", "4")]) for k, f in enumerate((10, 40, 70))]
    g = read_keyframe_graph(write_demo(tmp_path / "PUSHING_SECs" / "P_01",
                                       {"3": "null", "4": "Box", "5": "null"}, kfs))
    ext = extraction_from_graph(g)
    assert any("no hand seems to be visible" in w for w in ext.warnings)


# ------------------------------------------------------------------ finding 5: frames


def test_role_frames_are_video_frames_like_the_columns(demo: Path) -> None:
    ext = extraction_from_graph(read_keyframe_graph(demo))
    # The hand first touches the cup in key frame 1 (ID 130): video frame 30 from ID 100.
    assert ext.first_keyframe == 100
    assert ext.roles.starts["1"] == 30 and "at frame 30" in ext.roles.how["1"]
    assert ext.roles.starts["2"] == 100  # the cup on the bowl: key frame 3, ID 200
    assert 30 in ext.chain.frames and 100 in ext.chain.frames


# ------------------------------------------------------------------ findings 7, 8, 10


def test_a_coordinate_beyond_the_limit_is_refused_at_its_node(demo: Path) -> None:
    path = demo / "GraphML.xml"
    text = path.read_text()
    path.write_text(text.replace('pos_X="0.2"', 'pos_X="5e6"', 1))
    with pytest.raises(LimitError, match=r"GraphML.xml: line \d+ \(KeyFrame \d+\): <Node>: "
                       r"pos_X: coordinate 5000000 m is beyond the limit max_coordinate"):
        read_keyframe_graph(demo)


def test_a_key_frame_without_the_hand_raises_no_numpy_warning(tmp_path: Path) -> None:
    classes, kfs = put_on_top()
    fid, nodes, touching = kfs[-1]
    kfs[-1] = (fid, {i: p for i, p in nodes.items() if i != "16"}, touching)
    g = read_keyframe_graph(write_demo(tmp_path / "PUT_ON_TOP_SECs" / "P_01", classes, kfs))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ext = extraction_from_graph(g)
    assert ext.last == 130  # the hand's last key frame, ID 230


def test_a_null_segment_touched_by_no_object_is_no_ground(tmp_path: Path) -> None:
    classes, kfs = put_on_top()
    classes = {**classes, "3": "Table", "30": "null"}  # the support has a class
    kfs = [(f, {**n, "30": (0.0, -0.4, 1.6)}, ts) for f, n, ts in kfs]  # a wall
    ext = extraction_from_graph(read_keyframe_graph(
        write_demo(tmp_path / "PUT_ON_TOP_SECs" / "P_01", classes, kfs)))
    # The wall, the only null segment, supports nothing: the objects are the candidates
    # (as with no null segment at all), and one of the two supports wins.
    assert ext.graph_roles.ground in ("3", "5")
    assert "among all objects (no null segment touches an object)" in \
        ext.graph_roles.ground_how


# ------------------------------------------------------------------ findings 12, 14


def test_evaluate_of_one_class_warns(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                     ) -> None:
    for k in range(3):
        write_demo(tmp_path / "CHOPPING_SECs" / f"C_{k}", *chop())
    code, _, err = _run(capsys, "evaluate", tmp_path, "--from", "maniac-graph", "--cv", "2")
    assert code == 0, err
    assert "one class only (chopping)" in err


def test_skipped_folders_and_sec_dat_strangers_and_missing_edges_are_named(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    for k in range(3):
        write_demo(tmp_path / "CHOPPING_SECs" / f"C_{k}", *chop(),
                   sec_dat="4\t3\t1\t1\t1\t1\t1\t1\t1\t\n4\t77\t0\t0\t0\t0\t0\t0\t0\t\n")
        write_demo(tmp_path / "PUT_ON_TOP_SECs" / f"P_{k}", *put_on_top())
    (tmp_path / "CHOPPING_SECs" / "C_98").mkdir()  # half unpacked
    (tmp_path / "STIRRING_SECs" / "S_01").mkdir(parents=True)
    code, _, err = _run(capsys, "evaluate", tmp_path, "--from", "maniac-graph", "--cv", "2")
    assert code == 0, err
    skipped = [line for line in err.splitlines() if "skipped" in line]
    assert len(skipped) == 1
    assert "2 folder(s)" in skipped[0] and "C_98" in skipped[0] and "STIRRING_SECs" in skipped[0]
    g = read_keyframe_graph(tmp_path / "CHOPPING_SECs" / "C_0")
    assert any("SEC.dat names segment(s) in no key frame, ignored: 77" in n for n in g.notes)
    path = tmp_path / "PUT_ON_TOP_SECs" / "P_0" / "GraphML.xml"
    lines = path.read_text().splitlines()
    at = lines.index('  <KeyFrame ID="160">')
    end = lines.index("  </KeyFrame>", at)
    path.write_text("\n".join(lines[:at] + [x for x in lines[at:end] if "<Edge" not in x]
                              + lines[end:]) + "\n")
    notes = read_keyframe_graph(path.parent).notes
    assert any("without an Edge" in n and "in KeyFrame 160" in n for n in notes)


# ------------------------------------------------------------------ finding 3


def test_extract_json_of_a_key_frame_chain_carries_changes_and_explain_works(
    demo: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, out, err = _run(capsys, "extract", demo, "--from", "maniac-graph", "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert len(doc["changes"]) == len(doc["frames"])
    assert doc["first_keyframe"] == 100
    assert any("hand" in c["sentence"] for c in doc["changes"][1:])
    code, out, err = _run(capsys, "extract", demo, "--from", "maniac-graph", "--explain")
    assert code == 0, err
    assert "frames: video frames from the first key frame, KeyFrame ID 100" in out
    assert "tn H,1" in out and "→" in out


# ------------------------------------------------------------------ findings 4, 9, 13, 16


@pytest.fixture()
def dataset(tmp_path: Path) -> Path:
    root = tmp_path / "data"
    for k in range(3):
        write_demo(root / "PUT_ON_TOP_SECs" / f"P_{k}", *put_on_top(shift=0.05 * k))
        write_demo(root / "CHOPPING_SECs" / f"C_{k}", *chop())
    return root


def test_key_frame_chains_against_the_library_say_so_in_user_terms(
    dataset: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    demo = dataset / "CHOPPING_SECs" / "C_0"
    for argv in (("classify", "--library"), ("predict", "--library", "--rule", "thesis"),
                 ("classify", "--train", str(dataset), "--library")):
        err = _one_error(capsys, argv[0], demo, "--from", "maniac-graph", *argv[1:])
        assert "--library holds full ESECs" in err and "add --sec" in err
    code, out, err = _run(capsys, "classify", demo, "--from", "maniac-graph", "--library",
                          "--sec")
    assert code == 0, err
    assert f"{demo} [hand 13]: " in out


def test_converted_chains_train_and_test_like_the_demonstrations(
    dataset: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "conv"
    code, text, err = _run(capsys, "convert", dataset, "--from", "maniac-graph", "--out", out)
    assert code == 0, err
    assert f"--train {out}" in text
    direct = _run(capsys, "evaluate", dataset, "--from", "maniac-graph", "--cv", "2",
                  "--method", "sec,esec", "--json")
    converted = _run(capsys, "evaluate", out, "--cv", "2", "--method", "sec,esec", "--json")
    assert direct[0] == 0 and converted[0] == 0, converted[2]
    a, b = json.loads(direct[1]), json.loads(converted[1])
    for m in ("sec", "esec"):
        assert b["methods"][m]["per_class"] == a["methods"][m]["per_class"]
    chain = next((out / "chopping").glob("*.chain.json"))
    code, text, err = _run(capsys, "classify", chain, "--train", out)
    assert code == 0, err
    assert text.startswith(f"{chain} [hand 13]: chopping")


def test_every_bad_demonstration_of_a_data_set_is_named(
    dataset: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    for name in ("P_0", "P_2"):
        path = dataset / "PUT_ON_TOP_SECs" / name / "GraphML.xml"
        path.write_text(path.read_text().replace('relation="Touching"', "", 1))
    for argv in (("evaluate", dataset, "--from", "maniac-graph", "--cv", "2"),
                 ("convert", dataset, "--from", "maniac-graph", "--out", tmp_path / "o")):
        code, out, err = _run(capsys, *argv)
        assert code == 2 and out == ""
        lines = err.splitlines()
        assert len(lines) == 2 and "Traceback" not in err
        assert "P_0" in lines[0] and "P_2" in lines[1]
        assert all("<Edge>: no relation attribute" in line for line in lines)
    assert not (tmp_path / "o").exists()


def test_sec_dat_names_the_cell_that_is_no_number(tmp_path: Path) -> None:
    d = write_demo(tmp_path / "CHOPPING_SECs" / "C_0", *chop(),
                   sec_dat="4\t3\t1\t1\tx\t1\t1\t1\t1\t\n")
    with pytest.raises(RecordingError, match=r"SEC.dat: line 1, column 5: expected an "
                       r"integer value 0, 1 or 9, got 'x'"):
        read_keyframe_graph(d)
    (d / "SEC.dat").write_text("4\t3\t1\t1\t1\t2\t1\t1\t1\t\n", encoding="ascii")
    with pytest.raises(RecordingError, match=r"SEC.dat: line 1, column 6: expected values "
                       r"0, 1 or 9, got 2"):
        read_keyframe_graph(d)


def test_a_maniac_tree_without_from_hints_at_it(dataset: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    assert "read them with --from maniac-graph" in _one_error(
        capsys, "evaluate", dataset, "--cv", "2")


def test_evaluate_setup_of_key_frames_lists_only_the_param_overrides(
    dataset: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, out, err = _run(capsys, "evaluate", dataset, "--from", "maniac-graph", "--cv", "2",
                          "--param", "movement_threshold=0.03", "--json")
    assert code == 0, err
    setup = json.loads(out)["setup"]
    assert setup["profile"] is None
    assert setup["parameters"] == {"movement_threshold": 0.03}


def test_chain_from_json_takes_the_text_too(demo: Path) -> None:
    from esec import ChainError, chain_from_json

    chain = extraction_from_graph(read_keyframe_graph(demo)).chain
    again = chain_from_json(chain.to_json())
    assert (again.matrix == chain.matrix).all() and again.static_rows is False
    with pytest.raises(ChainError, match="expected a JSON object"):
        chain_from_json("[1, 2]")


def test_classify_says_tie_and_predict_without_training_data_says_what_is_missing(
    dataset: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    demo = dataset / "CHOPPING_SECs" / "C_0"
    code, out, err = _run(capsys, "classify", demo, "--from", "maniac-graph", "--library",
                          "--sec", "--json")
    assert code == 0, err
    scores = json.loads(out)[0]["scores"]
    best = max(scores.values())
    tied = sorted(k for k, v in scores.items() if v == best)
    assert len(tied) > 1  # the SECs of cut and scratch are alike: equal scores
    code, out, err = _run(capsys, "classify", demo, "--from", "maniac-graph", "--library",
                          "--sec")
    assert f"a tie with {', '.join(tied[1:])}" in out and "next" not in out
    err = _one_error(capsys, "predict", demo, "--from", "maniac-graph")
    assert "expected training data: --train DIR" in err and "--library/--library-dir give" \
        not in err


def test_hand_segments_seen_far_apart_at_once_are_noted(tmp_path: Path) -> None:
    classes, kfs = chop()
    classes["40"] = "Hand"  # a second hand holding the cucumber throughout
    kfs = [(f, {**n, "40": (-0.3, 0.2, 1.0)}, [*ts, ("40", "4")]) for f, n, ts in kfs]
    ext = extraction_from_graph(read_keyframe_graph(
        write_demo(tmp_path / "CHOPPING_SECs" / "C_0", classes, kfs)))
    assert any("hand segments 13 and 40 are seen" in n and "two hands?" in n
               for n in ext.notes)
    # One hand renumbered (both ids where the switch happens) gives no such note.
    g = read_keyframe_graph(write_demo(tmp_path / "PUT_ON_TOP_SECs" / "P_0",
                                       *_unlabelled_renumbered()))
    assert not any("two hands" in n for n in extraction_from_graph(g, hand=["13", "16"]).notes)


def test_explain_of_a_demonstration_folder_points_to_extract_from(
    demo: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    err = _one_error(capsys, "explain", demo)
    assert "esec extract DEMO --from maniac-graph --explain" in err


def test_extraction_options_on_converted_chains_are_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # newuser7: a converted folder's chains were extracted when converted; --param
    # movement_threshold there changed nothing, silently.
    for k in range(3):
        write_demo(tmp_path / "src" / "CHOPPING_SECs" / f"C_{k}", *chop())
        write_demo(tmp_path / "src" / "PUT_ON_TOP_SECs" / f"P_{k}", *put_on_top())
    conv = tmp_path / "conv"
    code, _, err = _run(capsys, "convert", tmp_path / "src", "--from", "maniac-graph",
                        "--out", conv)
    assert code == 0, err
    for extra in (["--param", "movement_threshold=0.04"], ["--min-hold", "3"],
                  ["--profile", "thesis"]):
        err = _one_error(capsys, "evaluate", conv, "--cv", "2", *extra)
        assert "converted chains" in err and "convert again" in err, err
    # Prediction parameters act on chains: accepted, and the setup says what was used.
    code, out, err = _run(capsys, "evaluate", conv, "--cv", "2", "--json",
                          "--param", "floor_quantile=0")
    assert code == 0, err
    setup = json.loads(out)["setup"]
    assert setup["profile"] is None and setup["parameters"] == {"floor_quantile": 0.0}

"""The commands that take a bimacs take folder: episodes, convert, extract, classify,
predict and evaluate with ``--from kit-bimanual`` (in process, plus real processes for the
error paths and the JSON output). The synthetic take's known answers are those of the
printed rules (``--profile thesis``); the robust default on such takes is tested in
test_kit_quirks.py."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from esec.cli import main
from test_kit_synth import write_take, write_truth


@pytest.fixture(scope="module")
def data(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("cli")
    write_take(root / "takes" / "subject_1" / "take_0")
    write_take(root / "takes" / "subject_2" / "take_0")
    write_truth(root / "gt" / "subject_1" / "take_0.json")
    write_truth(root / "gt" / "subject_2" / "take_0.json")
    return root


def esec(*args: str | Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "esec", *map(str, args)],
                          capture_output=True, text=True, timeout=120,
                          stdin=subprocess.DEVNULL)


def test_episodes_json_in_a_real_process(data: Path) -> None:
    take = data / "takes" / "subject_1" / "take_0"
    proc = esec("episodes", "--profile", "thesis",
        take, "--ground-truth", data / "gt" / "subject_1" / "take_0.json",
                "--json")
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    assert [(d["hand"], d["true_label"]) for d in doc] == [
        ("right_hand", "pour"), ("right_hand", "pick_and_place"), ("left_hand", "hold")]
    for d in doc:
        assert {"hand", "start_frame", "end_frame", "label", "true_label", "decision_frame",
                "prediction_power"} <= set(d)
    assert "inferred" in proc.stderr and "Traceback" not in proc.stderr


def test_broken_take_is_one_error_line(data: Path, tmp_path: Path) -> None:
    take = write_take(tmp_path / "broken")
    bad = take / "3d_objects" / "frame_12.json"
    bad.write_text('[{"instance_name": "cup_1", "bounding_box": {"x0": 1}}]')
    cmds: list[list[str | Path]] = [
        ["episodes", take], ["extract", take, "--from", "kit-bimanual"],
        ["convert", take, "--from", "kit-bimanual", "--out", tmp_path / "out"],
    ]
    for cmd in cmds:
        proc = esec(*cmd)
        assert proc.returncode == 2 and "Traceback" not in proc.stderr
        lines = proc.stderr.splitlines()
        assert len(lines) == 1 and str(bad) in lines[0] and "[0].bounding_box.y0" in lines[0]
    assert not (tmp_path / "out").exists()  # nothing half written
    good = data / "takes" / "subject_1" / "take_0"
    proc = esec("episodes", good, "--ground-truth", tmp_path / "nope.json")
    assert proc.returncode == 2 and "nope.json" in proc.stderr and "no such file" in proc.stderr
    assert len(proc.stderr.splitlines()) == 1


def test_episodes_text_and_evaluation(data: Path, capsys: pytest.CaptureFixture[str]) -> None:
    take = data / "takes" / "subject_1" / "take_0"
    gt = data / "gt" / "subject_1" / "take_0.json"
    assert main(["episodes", "--profile", "thesis", str(take), "--ground-truth", str(gt)]) == 0
    out = capsys.readouterr().out
    assert "ground: inferred: support plane" in out
    assert "3 episode(s):" in out and "[true: pour]" in out
    assert "episodes with a true class: 3" in out
    # the library alone has one chain per class: the thesis' rule predicts, and says so
    assert "predicted by the thesis rule (the library has one chain per class" in out
    assert main(["episodes", "--profile", "thesis", str(take), "--rule", "calibrated"]) == 2
    assert "--rule thesis" in capsys.readouterr().err


def test_convert_episodes_train_and_evaluate(data: Path, tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    train = tmp_path / "train"
    assert main(["convert", str(data / "takes"), "--from", "kit-bimanual", "--episodes",
                 "--ground-truth", str(data / "gt"), "--out", str(train)]) == 0
    assert "wrote 6 recording(s) from 2 take(s)" in capsys.readouterr().out
    assert sorted(p.name for p in (train / "pour").iterdir()) == [
        "subject_1_take_0_right_0.json", "subject_2_take_0_right_0.json"]
    assert main(["evaluate", "--profile", "thesis", str(data / "takes"), "--from", "kit-bimanual",
                 "--ground-truth", str(data / "gt"), "--train", str(train), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["takes"] == 2 and doc["episodes"] == 6 and doc["accuracy"] == 1.0
    assert set(doc["per_class"]) == {"pour", "pick_and_place", "hold"}
    assert all(0 <= c["prediction_power_mean"] <= 1 for c in doc["per_class"].values())
    # every detected episode is listed with a test recording's keys, the take as recording
    assert "rule calibrated, alignment dtw" in doc["setup"]
    assert len(doc["recordings"]) == doc["episodes"] + doc["unmatched_episodes"]
    takes = {str(data / "takes" / s / "take_0") for s in ("subject_1", "subject_2")}
    assert {r["recording"] for r in doc["recordings"]} == takes
    assert all(r["label"] == r["true_label"] and r["predicted"] in (r["label"], "unknown")
               for r in doc["recordings"])
    assert all(r["start_frame"] <= r["decision_frame"] <= r["end_frame"]
               for r in doc["recordings"])
    # one ideal chain per class cannot calibrate: the error names the thesis' rule
    lib = ["evaluate", "--profile", "thesis", str(data / "takes"), "--from", "kit-bimanual",
           "--ground-truth", str(data / "gt"), "--library"]
    assert main(lib) == 2
    assert "--rule thesis" in capsys.readouterr().err
    assert main([*lib, "--rule", "thesis"]) == 0
    assert "episodes with a true class: 6" in capsys.readouterr().out
    # neither --train nor --library: leave-one-take-out on the takes' own ground truth; two
    # takes leave one episode per class to train on, too few for the calibrated rule
    loto = ["evaluate", "--profile", "thesis", str(data / "takes"), "--from", "kit-bimanual",
            "--ground-truth", str(data / "gt"), "--json"]
    assert main(loto) == 2
    assert "--rule thesis" in capsys.readouterr().err
    assert main([*loto, "--rule", "thesis", "--alignment", "position"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["setup"].startswith("leave-one-take-out") and doc["accuracy"] == 1.0
    assert "rule thesis, alignment position" in doc["setup"]
    one = data / "takes" / "subject_1"
    for gt in (data / "gt", data / "gt" / "subject_1"):  # the root or the subject's folder
        assert main(["evaluate", "--profile", "thesis", str(one), "--from", "kit-bimanual",
                     "--ground-truth", str(gt)]) == 2
        assert "at least two takes" in capsys.readouterr().err
    assert main(["evaluate", "--profile", "thesis", str(one), "--from", "kit-bimanual",
                 "--ground-truth", str(data / "takes")]) == 2
    assert "no ground-truth file" in capsys.readouterr().err
    # episodes with --train on the converted folder
    assert main(["episodes", "--profile", "thesis", str(data / "takes" / "subject_2" / "take_0"),
                 "--train", str(train), "--json"]) == 0
    labels = [d["label"] for d in json.loads(capsys.readouterr().out)]
    assert labels == ["pour", "pick_and_place", "hold"]
    assert main(["episodes", "--profile", "thesis", str(data / "takes" / "subject_2" / "take_0"),
                 "--train", str(train)]) == 0
    assert "predicted by the calibrated rule\n" in capsys.readouterr().out


def test_convert_take_extract_classify_predict(data: Path, tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    take = data / "takes" / "subject_1" / "take_0"
    assert main(["convert", str(take), "--from", "kit-bimanual", "--out", str(tmp_path),
                 "--hand", "left"]) == 0
    capsys.readouterr()
    written = json.loads((tmp_path / "subject_1_take_0.json").read_text())
    roles = {o["id"]: o.get("role") for o in written["objects"]}
    assert roles["left_hand"] == "hand" and roles["inferred_table"] == "ground"
    assert roles["right_hand"] is None
    assert main(["extract", str(take), "--from", "kit-bimanual", "--hand", "left"]) == 0
    out = capsys.readouterr().out
    assert "hand: left_hand" in out and "inferred: support plane" in out
    assert main(["classify", str(take), "--from", "kit-bimanual", "--library"]) == 0
    assert "% similar" in capsys.readouterr().out
    # One ideal chain per class cannot calibrate the belief: an error naming the way out.
    assert main(["predict", str(take), "--from", "kit-bimanual", "--library", "--json"]) == 2
    assert "--rule thesis" in capsys.readouterr().err
    assert main(["predict", str(take), "--from", "kit-bimanual", "--library", "--json",
                 "--rule", "thesis"]) == 0
    assert "decision_frame" in json.loads(capsys.readouterr().out)


def test_convert_without_hand_gives_the_chain_extract_from_gives(
        data: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # Without --hand, convert declares the hand every take-reading command uses (the right
    # one), so the converted file's chain is extract --from's, not one of an inferred hand.
    take = data / "takes" / "subject_1" / "take_0"
    assert main(["convert", str(take), "--from", "kit-bimanual", "--out", str(tmp_path)]) == 0
    assert "each take's right hand" in capsys.readouterr().out
    written = tmp_path / "subject_1_take_0.json"
    roles = {o["id"]: o.get("role") for o in json.loads(written.read_text())["objects"]}
    assert roles["right_hand"] == "hand" and roles["left_hand"] is None
    assert main(["extract", str(written), "--json"]) == 0
    from_file = json.loads(capsys.readouterr().out)
    assert main(["extract", str(take), "--from", "kit-bimanual", "--json"]) == 0
    from_take = json.loads(capsys.readouterr().out)
    assert from_file["columns"] and from_file["columns"] == from_take["columns"]


def test_wrong_options_are_errors(data: Path, capsys: pytest.CaptureFixture[str]) -> None:
    take = data / "takes" / "subject_1" / "take_0"
    assert main(["extract", str(take), "--from", "kit-bimanual", "--hand", "third"]) == 2
    err = capsys.readouterr().err
    assert "--hand 'third'" in err and len(err.splitlines()) == 1  # no repair notes
    assert main(["convert", str(take), "--from", "kit-bimanual", "--episodes",
                 "--out", "x"]) == 2
    assert "--ground-truth" in capsys.readouterr().err
    assert main(["evaluate", "--profile", "thesis",
        str(data / "takes"), "--from", "kit-bimanual"]) == 2
    assert "--ground-truth" in capsys.readouterr().err
    assert main(["episodes", "--profile", "thesis", str(take), "--up", "sideways"]) == 2
    assert "up" in capsys.readouterr().err


def test_classes_option(data: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    take = data / "takes" / "subject_1" / "take_0"
    bad = tmp_path / "classes.json"
    bad.write_text('{"0": "bowl"}')
    assert main(["episodes", "--profile", "thesis", str(take), "--classes", str(bad)]) == 2
    assert "expected a JSON list of class names" in capsys.readouterr().err
    bad.write_text("[")
    assert main(["episodes", "--profile", "thesis", str(take), "--classes", str(bad)]) == 2
    assert "line 1, column 2" in capsys.readouterr().err
    good = tmp_path / "variant.json"
    good.write_text(json.dumps(["bowl", "bottle", "cup"]))
    assert main(["episodes", "--profile", "thesis",
        str(take), "--classes", str(good), "--json"]) == 0
    assert len(json.loads(capsys.readouterr().out)) == 3


def test_json_keys_of_episodes_and_take_evaluation(data: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    """The keys scripts read, written out by hand."""
    take = data / "takes" / "subject_1" / "take_0"
    assert main(["episodes", "--profile", "thesis", str(take), "--json"]) == 0
    for d in json.loads(capsys.readouterr().out):
        assert set(d) == {"hand", "start_frame", "end_frame", "label", "true_label",
                          "decision_frame", "prediction_power", "touch_frame",
                          "release_frame", "objects", "predicted_label", "model_label",
                          "similarity", "columns", "take"}
    assert main(["evaluate", "--profile", "thesis", str(data / "takes"), "--from", "kit-bimanual",
                 "--ground-truth", str(data / "gt"), "--library", "--json",
                 "--rule", "thesis"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert set(doc) == {"takes", "setup", "episodes", "accuracy", "predicted_correctly",
                        "unmatched_episodes", "per_class", "recordings"}
    for r in doc["recordings"]:
        assert set(r) == {"recording", "true_label", "label", "predicted", "decision_frame",
                          "prediction_power", "hand", "start_frame", "end_frame",
                          "touch_frame", "release_frame", "objects", "model_label",
                          "similarity", "columns"}


def test_another_takes_ground_truth_is_named(data: Path, tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    from test_kit_synth import LEFT_TRUTH, N_FRAMES, RIGHT_TRUTH

    take = data / "takes" / "subject_1" / "take_0"
    longer = tmp_path / "longer.json"  # a take of 300 frames: its segments run past ours
    longer.write_text(json.dumps({"right_hand": [*RIGHT_TRUTH[:-1], 300],
                                  "left_hand": [*LEFT_TRUTH[:-1], 300]}))
    assert main(["episodes", str(take), "--ground-truth", str(longer)]) == 2
    out = capsys.readouterr()
    assert out.out == "" and out.err.count("\n") == 1
    assert f"{longer}: the ground truth runs to frame 300" in out.err
    assert f"ends at frame {N_FRAMES - 1}" in out.err
    shorter = tmp_path / "shorter.json"  # ends 2 s (60 frames) before our take
    end = N_FRAMES - 1 - 60
    shorter.write_text(json.dumps({"right_hand": [0, [0, None, None], end],
                                   "left_hand": [0, [0, None, None], end]}))
    assert main(["episodes", str(take), "--ground-truth", str(shorter)]) == 0
    err = capsys.readouterr().err
    assert f"{shorter}: the ground truth ends at frame {end}, 2.0 s before" in err
    # The take's own file: neither.
    assert main(["episodes", str(take), "--ground-truth",
                 str(data / "gt" / "subject_1" / "take_0.json")]) == 0
    assert "is it this take's file" not in capsys.readouterr().err


def test_extract_from_a_take_says_which_hand_it_chose(
        data: Path, capsys: pytest.CaptureFixture[str]) -> None:
    take = data / "takes" / "subject_1" / "take_0"
    for extra, said in (([], "the take's right hand (--hand right, the default)"),
                        (["--hand", "left"], "the take's left hand (--hand left)")):
        assert main(["extract", str(take), "--from", "kit-bimanual", *extra]) == 0
        out = capsys.readouterr().out
        line = next(ln for ln in out.splitlines() if ln.strip().startswith("hand:"))
        assert said in line and "declared" not in line


def test_a_take_read_in_python_gives_the_chain_extract_from_gives(
        data: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import esec
    from esec.episodes import recording_of_take
    from esec.readers.kit import read_kit_take

    take_dir = data / "takes" / "subject_1" / "take_0"
    take = read_kit_take(take_dir)
    for side in ("right", "left"):
        rec = recording_of_take(take, side)
        assert [o.id for o in rec.objects if o.role == "hand"] == [take.hands[side]]
        assert main(["extract", str(take_dir), "--from", "kit-bimanual", "--hand", side,
                     "--json"]) == 0
        columns = json.loads(capsys.readouterr().out)["columns"]
        chain = esec.chain_from_recording(rec)
        assert [list(chain.column(c)) for c in range(chain.n_columns)] == columns
    with pytest.raises(esec.ParameterError, match=r"hand 'third': expected right, left"):
        recording_of_take(take, "third")


def test_every_command_reading_takes_notes_the_readers_repairs(
        data: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from esec.readers.kit import read_kit_take

    take_dir = data / "takes" / "subject_1" / "take_0"
    notes = read_kit_take(take_dir).notes
    assert notes  # the fixture's takes need repairs (units, at least)
    assert main(["extract", str(take_dir), "--from", "kit-bimanual", "--json"]) == 0
    err = capsys.readouterr().err
    for n in notes:
        assert f"esec: note: {take_dir}: {n}" in err
    # many takes: each repair once, counted
    assert main(["convert", str(data / "takes"), "--from", "kit-bimanual", "--out",
                 str(tmp_path / "out")]) == 0
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("esec: note:")]
    assert lines and all(ln.endswith(" of 2 takes)") for ln in lines)
    assert len(lines) == len(set(lines))


def test_classify_and_predict_of_a_take_say_which_hand(
        data: Path, capsys: pytest.CaptureFixture[str]) -> None:
    take = data / "takes" / "subject_1" / "take_0"
    for side in ("right", "left"):
        assert main(["classify", str(take), "--from", "kit-bimanual", "--hand", side,
                     "--library", "--json"]) == 0
        (row,) = json.loads(capsys.readouterr().out)
        assert row["hand"] == f"{side}_hand"
        assert main(["predict", str(take), "--from", "kit-bimanual", "--hand", side,
                     "--library", "--rule", "thesis"]) == 0
        assert capsys.readouterr().out.startswith(f"{take} [hand {side}_hand]: ")

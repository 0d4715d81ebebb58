"""The recognition commands: JSON shapes, answers on recordings outside the training set,
and clear errors."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import esec
from esec.cli import main
from esec.compare import aligned_similarity_to_many, similarity_to_many
from esec.params import DEFAULT_PROFILE, PROFILES
from esec.sim import simulate_dataset

ACTIONS = ("push", "put_on_top", "take_down")


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("ds")
    simulate_dataset(root, 3, seed=3, noise="none", actions=ACTIONS, show_progress=False)
    return root


@pytest.fixture(scope="module")
def queries(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Recordings of the same actions that are not in the training set (another seed)."""
    root = tmp_path_factory.mktemp("queries")
    simulate_dataset(root, 1, seed=4, noise="none", actions=ACTIONS, show_progress=False)
    return root


def _run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(args)
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize("alignment", ["position", "dtw"])
def test_classify_json_shape(dataset: Path, queries: Path, alignment: str,
                             capsys: pytest.CaptureFixture[str]) -> None:
    query = sorted((queries / "push").iterdir())[0]
    code, out, _ = _run(["classify", "--train", str(dataset), str(query), "--json",
                         "--workers", "1", "--alignment", alignment], capsys)
    assert code == 0
    doc = json.loads(out)
    assert isinstance(doc, list) and len(doc) == 1
    row = doc[0]
    assert set(row) == {"file", "label", "similarity", "scores"}
    assert set(row["scores"]) == set(ACTIONS)
    # Nearest chain: each class scores its most similar training chain (thesis §4.9), as a
    # fraction in the JSON (the library's similarity is in percent).
    # The CLI's default profile, not the thesis' literal Params().
    params = PROFILES[DEFAULT_PROFILE]
    chain = esec.chain_from_recording(esec.read_recording(query), params)
    train = {label: [esec.chain_from_recording(r, params) for r in recs]
             for label, recs in _by_label(esec.read_dataset(dataset)).items()}
    for label, chains in train.items():
        # --alignment position is the thesis' eq. 5; dtw pairs the columns by warping. The
        # front door's similarity() with the same alignment gives the same figures.
        sims = [esec.similarity(chain, c, alignment=alignment) for c in chains]
        by_stack = (aligned_similarity_to_many(chain, chains) if alignment == "dtw"
                    else similarity_to_many(chain, chains))
        np.testing.assert_allclose(sims, by_stack, rtol=0, atol=1e-9)
        assert row["scores"][label] == pytest.approx(max(sims) / 100)
    assert row["label"] == "push" == max(row["scores"], key=row["scores"].get)
    assert row["similarity"] == pytest.approx(row["scores"]["push"])


def test_the_printed_similarity_is_the_front_doors_default_similarity(
        dataset: Path, queries: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A user who runs `esec classify` and then calls esec.similarity() on the same chains,
    with nothing named on either side, gets the same figure."""
    query = sorted((queries / "take_down").iterdir())[0]
    code, out, _ = _run(["classify", str(query), "--train", str(dataset), "--workers", "1"],
                        capsys)
    assert code == 0
    label, printed = re.fullmatch(r".*: (\w+) \((\d+\.\d)% similar; next \w+ \d+\.\d%\)\n",
                                  out).groups()
    params = esec.default_params()
    chain = esec.chain_from_recording(esec.read_recording(query), params)
    best = max(esec.similarity(chain, esec.chain_from_recording(r, params))
               for r in esec.read_dataset(dataset) if r.label == label)
    assert f"{best:.1f}" == printed
    by_position = max(esec.similarity(chain, esec.chain_from_recording(r, params),
                                      alignment="position")
                      for r in esec.read_dataset(dataset) if r.label == label)
    assert by_position != best  # the two alignments do differ on this query


def test_classify_against_the_library_only(dataset: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    query = sorted((dataset / "put_on_top").iterdir())[0]
    code, out, _ = _run(["classify", "--library", str(query), "--json"], capsys)
    assert code == 0
    row = json.loads(out)[0]
    assert len(row["scores"]) == 35
    assert 0 <= row["similarity"] <= 1


def test_classify_text_names_the_runner_up_and_warns_of_a_chain_without_events(
        dataset: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    query = sorted((dataset / "put_on_top").iterdir())[0]
    code, out, err = _run(["classify", "--library", str(query)], capsys)
    scores = json.loads(_run(["classify", "--library", str(query), "--json"], capsys)[1])[0]
    ranked = sorted(scores["scores"].items(), key=lambda kv: -kv[1])
    assert code == 0 and err == ""
    assert out.strip().endswith(f"; next {ranked[1][0]} {100 * ranked[1][1]:.1f}%)")
    # One frame: a chain of one column, the starting scene; the answer comes with a warning.
    assert query.suffix == ".json"
    one = tmp_path / "one.json"
    doc = json.loads(query.read_text())
    doc["frames"] = doc["frames"][:1]
    one.write_text(json.dumps(doc))
    code, out, err = _run(["classify", "--library", str(one)], capsys)
    assert code == 0 and out.startswith(f"{one}: ")
    assert "no event (the chain has one column)" in err and str(one) in err


def test_predict_json_shape(dataset: Path, queries: Path,
                            capsys: pytest.CaptureFixture[str]) -> None:
    # A push, 99.5 % like its training chains: the calibrated rule names a trained class
    # (a take down of this seed is 94.7 % like its own and is answered "unknown" by the
    # similarity floor fitted on three chains per class: spec-notes "The trade-off is in
    # the data").
    query = sorted((queries / "push").iterdir())[-1]
    code, out, _ = _run(["predict", "--train", str(dataset), str(query), "--json",
                         "--workers", "1"], capsys)
    assert code == 0
    doc = json.loads(out)
    for key in ("file", "label", "decision_frame", "decision_column", "prediction_power",
                "stable_from_frame"):
        assert key in doc
    # On the physical simulator an early decision from 3 chains per class can be wrong (its
    # accuracy is measured by `esec evaluate`); the command must still decide on a trained
    # class, and when the whole chain contradicts it the answer is the end's (the class
    # most similar to the whole chain, or "unknown") with the early decision kept.
    if doc["rule"] == "withdrawn":
        assert doc["withdrawn"] in ACTIONS and doc["label"] in (*ACTIONS, "unknown")
        assert doc["decision_frame"] == doc["last_frame"]
    else:
        assert doc["label"] in ACTIONS and doc["withdrawn"] is None
    assert 0 <= doc["prediction_power"] <= 1
    assert doc["first_frame"] <= doc["decision_frame"] <= doc["last_frame"]


def test_evaluate_json_shape_and_methods(dataset: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run(["evaluate", str(dataset), "--cv", "2", "--method", "esec,sec",
                         "--denoise", "none,greedy", "--json", "--workers", "1"], capsys)
    assert code == 0
    doc = json.loads(out)
    for key in ("accuracy", "predicted_correctly", "prediction_power_mean",
                "prediction_power_median", "per_class", "confusion", "methods"):
        assert key in doc
    assert set(doc["methods"]) == {"esec", "esec+greedy", "sec", "sec+greedy"}
    conf = doc["confusion"]
    assert conf["labels"] == sorted(ACTIONS)
    # 3 per class, 2 train / 1 test, 2 repetitions: 2 tests per class.
    assert [sum(r) for r in conf["matrix"]] == [2, 2, 2]
    assert doc["methods"]["esec"]["tests"] == 6


def test_evaluate_warns_of_test_classes_never_trained(
        dataset: Path, queries: Path, tmp_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    train = tmp_path / "train"
    shutil.copytree(dataset, train, ignore=shutil.ignore_patterns("take_down"))
    code, _, err = _run(["evaluate", "--train", str(train), "--test", str(queries),
                         "--rule", "thesis", "--workers", "1"], capsys)
    assert code == 0
    assert f"{queries}: test class(es) take_down not in the training data {train}" in err
    code, _, err = _run(["evaluate", "--train", str(dataset), "--test", str(queries),
                         "--rule", "thesis", "--workers", "1"], capsys)
    assert code == 0 and "not in the training data" not in err


def test_evaluate_with_train_and_test_folders_and_report(
    dataset: Path, queries: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    report = tmp_path / "r" / "report.md"
    report.parent.mkdir()  # esec makes no folders for an output file
    code, out, _ = _run(["evaluate", "--train", str(dataset), "--test", str(queries),
                         "--report", str(report), "--workers", "1"], capsys)
    assert code == 0
    assert "esec" in out and "report:" in out
    text = report.read_text()
    assert "Table 5.1" in text
    assert (report.parent / "report-power.png").stat().st_size > 1000
    assert (report.parent / "report-confusion-esec.png").exists()


@pytest.mark.parametrize("args, needle", [
    (["evaluate", "/nonexistent/folder"], "no such folder"),
    (["evaluate"], "expected a DATASET folder"),
    (["classify", "x.json"], "expected training data"),
])
def test_bad_input_is_one_clear_line(args: list[str], needle: str,
                                     capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = _run(args, capsys)
    assert code == 2
    assert needle in err
    assert len(err.strip().splitlines()) == 1


def test_wrong_option_values_exit_2_without_traceback(dataset: Path) -> None:
    # the error names the option the user typed, not the library's parameter
    for args, option in ((["evaluate", str(dataset), "--denoise", "smooth"], "--denoise"),
                         (["evaluate", str(dataset), "--method", "lstm"], "--method"),
                         (["evaluate", str(dataset), "--cv", "0"], "--cv")):
        r = subprocess.run([sys.executable, "-m", "esec", *args], capture_output=True,
                           text=True, timeout=120)
        assert r.returncode == 2, (args, r.stderr)
        assert "Traceback" not in r.stderr
        assert len(r.stderr.strip().splitlines()) == 1
        assert option in r.stderr, r.stderr


def test_noise_command_json_and_errors(dataset: Path, tmp_path: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    noisy = tmp_path / "noisy"
    simulate_dataset(noisy, 3, seed=3, noise="low", actions=ACTIONS, show_progress=False)
    code, out, _ = _run(["noise", "--clean", str(dataset), "--noisy", str(noisy), "--json",
                         "--denoise", "greedy"], capsys)
    assert code == 0
    doc = json.loads(out)
    assert doc["recordings"] == 9
    rates = doc["methods"]["greedy"]
    assert set(rates["per_class"]) == set(ACTIONS)
    assert 0 <= rates["detected"] <= rates["false_events"] <= rates["events"]
    # The same scene without noise has no false events against itself.
    code, out, _ = _run(["noise", "--clean", str(dataset), "--noisy", str(dataset), "--json",
                         "--denoise", "greedy"], capsys)
    assert json.loads(out)["methods"]["greedy"]["false_events"] == 0
    empty = tmp_path / "other"
    (empty / "push").mkdir(parents=True)
    shutil.copy(sorted((dataset / "push").iterdir())[0], empty / "push" / "renamed.json")
    code, _, err = _run(["noise", "--clean", str(dataset), "--noisy", str(empty)], capsys)
    assert code == 2 and "counterpart" in err


def test_profiles_and_params_are_checked(dataset: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    query = str(sorted((dataset / "push").iterdir())[-1])
    for args, needle in (
        (["extract", query, "--profile", "nope"], "--profile"),
        (["extract", query, "--param", "contact_tolerance"], "NAME=VALUE"),
        (["extract", query, "--param", "no_such=1"], "unknown parameter"),
        (["extract", query, "--param", "contact_tolerance=abc"], "expected a float"),
        (["extract", query, "--param", "contact_tolerance=-1"], "contact_tolerance"),
    ):
        code, _, err = _run(args, capsys)
        assert code == 2, args
        assert needle in err and len(err.strip().splitlines()) == 1
    code, out, _ = _run(["extract", query, "--profile", "mavre", "--json"], capsys)
    assert code == 0 and json.loads(out)["format"] == "esec.chain/1"


def _by_label(recs: list[esec.Recording]) -> dict[str, list[esec.Recording]]:
    out: dict[str, list[esec.Recording]] = {}
    for r in recs:
        out.setdefault(r.label or "", []).append(r)
    return out


def test_predict_rule_and_the_library_alone(dataset: Path, queries: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    query = str(sorted((queries / "push").iterdir())[0])
    # One ideal chain per class cannot be cross-validated: one line naming the way out.
    code, out, err = _run(["predict", "--library", query], capsys)
    assert code == 2 and out == ""
    assert "one ideal chain per action" in err and "--train DIR" in err
    assert "--rule thesis" in err and "Traceback" not in err
    code, out, _ = _run(["predict", "--library", query, "--rule", "thesis", "--json"], capsys)
    assert code == 0 and json.loads(out)["rule"] in ("prefix", "similarity", "end")
    # The text form of the thesis' rule (no belief threshold) names how it decided.
    code, out, err = _run(["predict", "--library", query, "--rule", "thesis"], capsys)
    assert code == 0 and err == "" and out.startswith(f"{query}: ")
    assert re.search(r"\((?:event column \d+, )?(?:by \w+|not decided before the end)\)", out)
    code, out, _ = _run(["predict", "--train", str(dataset), query, "--json", "--workers", "1",
                         "--target-precision", "0.8"], capsys)
    doc = json.loads(out)
    assert code == 0 and doc["prediction_rule"] == "calibrated"
    assert doc["target_precision"] == 0.8 and 1 / 3 <= doc["belief_threshold"] <= 1
    # Before the decision column the answer is "not yet"; from it on, the decided label.
    col = doc["decision_column"]
    answers = [t["answer"] for t in doc["trajectory"]]
    if doc["rule"] == "withdrawn":  # decided early, withdrawn at the end
        assert doc["withdrawn"] in answers
        col, label = answers.index(doc["withdrawn"]) + 1, doc["withdrawn"]
    else:
        assert doc["withdrawn"] is None
        label = doc["label"]
    assert answers == (
        ["not yet"] * (col - 1) + [label] * (len(answers) - col + 1)
        if doc["rule"] in ("belief", "withdrawn") else ["not yet"] * len(answers))
    code, _, err = _run(["predict", "--train", str(dataset), query, "--workers", "1",
                         "--target-precision", "1.5"], capsys)
    assert code == 2 and "target precision" in err


def test_evaluate_curve_table_plot_and_fractions(
    dataset: Path, queries: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "curve.txt"
    code, _, err = _run(["evaluate", "--train", str(dataset), "--test", str(queries),
                         "--plot", str(bad), "--workers", "1"], capsys)
    assert code == 2 and "--plot" in err and not bad.exists()
    code, _, err = _run(["evaluate", "--train", str(dataset), "--test", str(queries),
                         "--plot", str(tmp_path / "c.svg"), "--rule", "thesis"], capsys)
    assert code == 2 and "--rule calibrated" in err
    plot = tmp_path / "curve.svg"
    code, out, _ = _run(["evaluate", "--train", str(dataset), "--test", str(queries),
                         "--plot", str(plot), "--workers", "1"], capsys)
    assert code == 0 and "earliness/accuracy of esec over belief thresholds" in out
    assert "fitted" in out and plot.read_bytes().lstrip().startswith(b"<?xml")
    code, out, _ = _run(["evaluate", "--train", str(dataset), "--test", str(queries),
                         "--json", "--workers", "1"], capsys)
    doc = json.loads(out)
    # Shares and P_F are fractions everywhere in the JSON, the curve and the list included.
    assert all(0 <= p["prediction_power_mean"] <= 1 for p in doc["curve"]
               if p["prediction_power_mean"] is not None)
    assert all(0 <= p["predicted_correctly"] <= 1 for p in doc["curve"])
    assert [p["belief_threshold"] for p in doc["curve"]] == sorted(
        p["belief_threshold"] for p in doc["curve"])
    assert len(doc["recordings"]) == doc["tests"] == 3
    for r in doc["recordings"]:
        assert 0 <= r["prediction_power"] <= 1
        assert r["true_label"] == Path(r["recording"]).parent.name
        assert r["answer_before_end"] in (*ACTIONS, "not yet", "unknown")
        assert (r["answer_before_end"] == "not yet") == (r["decided_by"] == "end")
    right = sum(r["predicted"] == r["true_label"] for r in doc["recordings"])
    assert doc["predicted_correctly"] == pytest.approx(right / 3)
    op = doc["operating_point"]
    assert op["predicted_correctly"] == doc["predicted_correctly"]
    assert len(op["belief_thresholds"]) == 1 and 0 < op["belief_threshold"] <= 1


def test_the_commands_default_alignment_is_the_librarys() -> None:
    import click

    from esec.cli.recognise import classify, evaluate, predict
    from esec.compare import DEFAULT_ALIGNMENT
    from esec.learn.chain_method import ChainMethod
    from esec.learn.classify import ChainClassifier

    for command in (classify, predict, evaluate):
        (option,) = [p for p in command.params
                     if isinstance(p, click.Option) and p.name == "alignment"]
        assert option.default == DEFAULT_ALIGNMENT, command.name
    assert ChainClassifier().alignment == ChainMethod().alignment == DEFAULT_ALIGNMENT


def test_curve_labels_of_nearby_points_do_not_overprint() -> None:
    from esec.report.evaluation import _room

    placed = [(40.0, 80.0)]
    assert not _room(placed, 42.0, 81.0)  # another curve's label on the same spot
    assert _room(placed, 50.0, 81.0) and _room(placed, 41.0, 90.0)


def test_the_withdrawal_line_names_the_test_that_withdrew() -> None:
    # newuser8: "like no trained action" was printed while push was above its floor; the
    # decided class had ended far below its own floor (the margin test).
    from esec.cli.recognise import _why_withdrawn

    margin = {"withdrawn": "cut", "end_scores": {"cut": 56.0, "push": 99.3},
              "floors": {"cut": 94.0, "push": 98.5}}
    assert _why_withdrawn(margin) == (
        "decided cut early, withdrawn at the end: cut is 56.0% similar to the whole chain, "
        "far below its floor 94.0%")
    other = {"withdrawn": "cut", "end_scores": {"cut": 93.0, "push": 96.0},
             "floors": {"cut": 94.0, "push": 98.5}}
    assert _why_withdrawn(other) == (
        "decided cut early, withdrawn at the end: the whole chain is like no trained action")

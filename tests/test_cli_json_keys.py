"""Every ``--json`` output keeps its shape: the keys scripts read are written out here by
hand (not generated from today's output) and compared with what each command prints."""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import pytest

from esec.cli import main

EXAMPLES = Path(__file__).parents[1] / "src" / "esec" / "data" / "examples"
FIXTURE = Path(__file__).parent / "fixtures" / "put_on_top.json"

CHAIN_KEYS = {"format", "name", "roles", "rows", "columns", "frames", "accepted_frames", "sec"}
ROLE_KEYS = {"hand", "ground", "1", "2", "3"}
EVAL_KEYS = {"method", "tests", "accuracy", "predicted_correctly", "prediction_power_mean",
             "prediction_power_median", "per_class", "confusion", "recordings"}
#: Under the calibrated rule (the default) besides EVAL_KEYS.
CURVE_KEYS = {"curve", "operating_point"}
RECORDING_KEYS = {"recording", "split", "true_label", "label", "predicted",
                  "answer_before_end", "decided_by", "decision_frame", "decision_column",
                  "prediction_power"}
EVAL_CLASS_KEYS = {"tests", "accuracy", "predicted_correctly", "prediction_power_mean",
                   "prediction_power_median"}
NOISE_KEYS = {"events", "false_events", "detected", "corrected", "false_alarms", "flagged",
              "wrong_frames_before", "wrong_frames_after", "detection_rate", "correction_rate",
              "one_frame", "one_cell", "frames_fixed", "frames_broken"}
PREDICT_KEYS = {"file", "label", "decision_frame", "decision_column", "prediction_power",
                "event_prediction_power", "stable_from_frame", "rule", "withdrawn", "first_frame",
                "last_frame", "prediction_rule", "belief_threshold", "target_precision",
                "floors", "end_scores", "trajectory", "openings"}
TRAJECTORY_KEYS = {"frame", "column", "answer", "label", "probabilities", "scores"}


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Two classes, three copies of one hand-written recording each."""
    root = tmp_path_factory.mktemp("keys")
    for name in ("push", "put_on_top"):
        (root / name).mkdir()
        for k in range(3):
            shutil.copy(EXAMPLES / f"{name}.json", root / name / f"{name}_{k}.json")
    return root


def run_json(capsys: pytest.CaptureFixture[str], *argv: str | Path) -> Any:
    code = main([str(a) for a in argv])
    out = capsys.readouterr().out
    assert code == 0
    return json.loads(out)


def test_extract(capsys: pytest.CaptureFixture[str]) -> None:
    doc = run_json(capsys, "extract", FIXTURE, "--json")
    assert set(doc) == CHAIN_KEYS | {"how", "changes", "noise"}
    assert set(doc["how"]) == ROLE_KEYS
    doc = run_json(capsys, "extract", FIXTURE, "--json", "--sec")
    assert set(doc) == CHAIN_KEYS | {"how", "changes", "noise"} and doc["sec"] is True


def test_library(capsys: pytest.CaptureFixture[str]) -> None:
    names = run_json(capsys, "library", "list", "--json")
    assert isinstance(names, list) and len(names) == 35 and all(isinstance(n, str)
                                                                for n in names)
    doc = run_json(capsys, "library", "show", "push", "--json")
    assert set(doc) == CHAIN_KEYS | {"number", "title", "group", "subgroup", "source",
                                     "events"}


def test_tree(capsys: pytest.CaptureFixture[str]) -> None:
    doc = run_json(capsys, "tree", "--json")
    assert set(doc) == {"actions", "distinguishable", "mean_prediction_power"}
    assert set(doc["actions"]["hit"]) == {"column", "columns", "prediction_power",
                                          "distinguishable"}


def test_cluster(capsys: pytest.CaptureFixture[str]) -> None:
    doc = run_json(capsys, "cluster", "--json")
    assert set(doc) == {"framework", "cut", "clusters", "labels", "zero_distance_pairs"}
    doc = run_json(capsys, "cluster", "--online", "--json")
    assert set(doc) == {"framework", "threshold", "clusters"}


def test_grammar(capsys: pytest.CaptureFixture[str]) -> None:
    doc = run_json(capsys, "grammar", "--json")
    assert set(doc) == {"chains", "start", "rules", "counts", "probabilities",
                        "thesis_rules", "thesis_table3"}


def test_classify(capsys: pytest.CaptureFixture[str], dataset: Path) -> None:
    doc = run_json(capsys, "classify", "--train", dataset, FIXTURE, FIXTURE, "--json",
                   "--workers", "1")
    assert isinstance(doc, list) and len(doc) == 2
    assert set(doc[0]) == {"file", "label", "similarity", "scores"}
    assert set(doc[0]["scores"]) == {"push", "put_on_top"}


def test_predict(capsys: pytest.CaptureFixture[str], dataset: Path) -> None:
    doc = run_json(capsys, "predict", "--train", dataset, FIXTURE, "--json", "--workers", "1")
    assert isinstance(doc, dict) and set(doc) == PREDICT_KEYS  # one recording: one object
    assert doc["trajectory"] and all(set(t) == TRAJECTORY_KEYS for t in doc["trajectory"])
    assert [t["column"] for t in doc["trajectory"]] == list(range(1, len(doc["trajectory"]) + 1))
    for t in doc["trajectory"]:  # a distribution over the trained classes, after each column
        assert set(t["probabilities"]) == {"push", "put_on_top"}
        assert sum(t["probabilities"].values()) == pytest.approx(1.0, abs=1e-5)
        assert all(0 <= v <= 1 for v in t["scores"].values())  # fractions, like all shares
    doc = run_json(capsys, "predict", "--library", FIXTURE, EXAMPLES / "push.json", "--json",
                   "--rule", "thesis")
    assert isinstance(doc, list) and [set(d) for d in doc] == [PREDICT_KEYS] * 2
    assert all(t["probabilities"] is None for d in doc for t in d["trajectory"])


def test_evaluate(capsys: pytest.CaptureFixture[str], dataset: Path) -> None:
    doc = run_json(capsys, "evaluate", dataset, "--cv", "2", "--method", "esec,sec",
                   "--json", "--workers", "1")
    assert set(doc) == EVAL_KEYS | CURVE_KEYS | {"methods", "setup"}
    assert set(doc["methods"]) == {"esec", "sec"}
    assert set(doc["methods"]["sec"]) == EVAL_KEYS | CURVE_KEYS
    assert set(doc["per_class"]["push"]) == EVAL_CLASS_KEYS
    assert set(doc["confusion"]) == {"labels", "matrix"}
    assert set(doc["setup"]) == {"dataset", "cv", "train_fraction", "seed", "profile",
                                 "parameters", "rule", "target_precision", "alignment"}
    assert len(doc["recordings"]) == doc["tests"]
    assert all(set(r) == RECORDING_KEYS for r in doc["recordings"])
    doc = run_json(capsys, "evaluate", "--train", dataset, "--test", dataset, "--json",
                   "--workers", "1", "--rule", "thesis")
    assert set(doc["setup"]) == {"train", "test", "profile", "parameters", "rule",
                                 "target_precision", "alignment"}
    assert set(doc) == EVAL_KEYS | {"methods", "setup"}  # no curve under the thesis' rule


def test_noise(capsys: pytest.CaptureFixture[str], dataset: Path) -> None:
    doc = run_json(capsys, "noise", "--clean", dataset, "--noisy", dataset, "--json")
    assert set(doc) == {"recordings", "methods"}
    assert set(doc["methods"]) == {"greedy", "viterbi"}
    assert set(doc["methods"]["greedy"]) == NOISE_KEYS | {"per_class"}
    assert set(doc["methods"]["greedy"]["per_class"]["push"]) == NOISE_KEYS


def test_every_number_is_a_fraction(capsys: pytest.CaptureFixture[str], dataset: Path) -> None:
    """Shares, similarities and prediction powers alike are in [0, 1]."""
    tree = run_json(capsys, "tree", "--json")
    # hit becomes unique at its column 3 of 6 (thesis §4.10): P_E = 1 - 3/6.
    assert tree["actions"]["hit"]["prediction_power"] == pytest.approx(0.5)
    assert 0 < tree["mean_prediction_power"] < 1
    assert run_json(capsys, "cluster", "--online", "--json")["threshold"] == pytest.approx(0.57)
    query = dataset / "push" / "push_0.json"  # identical copies are in the training set
    row = run_json(capsys, "classify", "--train", dataset, query, "--json", "--workers", "1")[0]
    assert row["label"] == "push" and row["similarity"] == pytest.approx(1.0)
    assert all(0 <= v <= 1 for v in row["scores"].values())
    doc = run_json(capsys, "predict", "--train", dataset, query, "--json", "--workers", "1")
    assert main(["predict", "--train", str(dataset), str(query), "--workers", "1"]) == 0
    text = capsys.readouterr().out
    percent = float(text.split("prediction power ")[1].split("%")[0])
    assert doc["prediction_power"] == pytest.approx(percent / 100, abs=1e-3)
    ev = run_json(capsys, "evaluate", dataset, "--cv", "2", "--json", "--workers", "1")
    for key in ("accuracy", "predicted_correctly", "prediction_power_mean",
                "prediction_power_median"):
        assert ev[key] is None or 0 <= ev[key] <= 1, key

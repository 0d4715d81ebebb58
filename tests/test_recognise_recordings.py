"""Recognising recordings in Python without the command line: a fitted method takes
``Recording`` objects (labelled to train, labelled or not to recognise) as well as samples,
and a fitted method survives pickling (to train once and load it in the robot's process)."""

from __future__ import annotations

import pickle
from dataclasses import replace
from pathlib import Path

import pytest

import esec
from esec.errors import DatasetError, ParameterError

ACTIONS = ("push", "put_on_top", "take_down")


@pytest.fixture(scope="module")
def recordings() -> list[esec.Recording]:
    return [esec.simulate_action(a, seed=5, index=i) for a in ACTIONS for i in range(3)]


@pytest.fixture(scope="module")
def fitted(recordings: list[esec.Recording]) -> esec.ChainMethod:
    return esec.chain_method("esec").fit(recordings)


def test_a_method_fitted_on_recordings_equals_one_fitted_on_their_samples(
        recordings: list[esec.Recording], fitted: esec.ChainMethod) -> None:
    samples = [esec.sample_from_recording(r) for r in recordings]
    other = esec.chain_method("esec").fit(samples)
    assert list(fitted.classes_) == sorted(ACTIONS)
    assert fitted.predictor_.calibration_.threshold == other.predictor_.calibration_.threshold
    query = esec.simulate_action("put_on_top", seed=6, index=0)
    assert fitted.classification(query) == other.classification(
        esec.query_from_recording(query))


def test_an_unlabelled_recording_is_recognised_and_its_label_never_used(
        fitted: esec.ChainMethod) -> None:
    rec = esec.simulate_action("take_down", seed=6, index=1)
    unlabelled = replace(rec, label=None)
    mislabelled = replace(rec, label="push")
    got = fitted.classification(unlabelled)
    assert got.label == "take_down"
    assert fitted.classification(mislabelled) == got
    early = fitted.predict_early(unlabelled)
    assert early.label == fitted.predict_early(mislabelled).label
    assert list(fitted.predict([unlabelled, mislabelled])) == [got.label, got.label]
    assert esec.query_from_recording(unlabelled).label == ""


def test_training_needs_labels_and_says_how_to_recognise_instead(
        recordings: list[esec.Recording]) -> None:
    unlabelled = [replace(r, label=None) for r in recordings]
    with pytest.raises(DatasetError, match=r"no label; training and evaluation need labelled "
                       r"recordings.*query_from_recording"):
        esec.chain_method("esec").fit(unlabelled)
    # with y the labels come from y; a query sample ("" label) is refused as training data
    labels = [r.label or "" for r in recordings]
    assert list(esec.chain_method("esec").fit(unlabelled, labels).classes_) == sorted(ACTIONS)
    with pytest.raises(DatasetError, match="non-empty string labels"):
        esec.chain_method("esec").fit([esec.query_from_recording(r) for r in unlabelled])
    with pytest.raises(ParameterError, match="expected a Sample or a Recording, got str"):
        esec.chain_method("esec").fit(["push.json"])


def test_a_pickled_method_predicts_what_the_original_predicts(
        fitted: esec.ChainMethod) -> None:
    loaded = pickle.loads(pickle.dumps(fitted))
    for action in ACTIONS:
        rec = esec.simulate_action(action, seed=7, index=0)
        a, b = fitted.predict_early(rec), loaded.predict_early(rec)
        assert (a.label, a.decision_frame, a.rule) == (b.label, b.decision_frame, b.rule)
        live = esec.FramePredictor(loaded, rec.objects, rec.fps, rec.up)
        for f in range(rec.n_frames):
            live.push(rec.frame(f))
        assert live.finish().label == a.label


def test_a_predictions_dict_is_the_predict_commands_json_in_python(
        fitted: esec.ChainMethod, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import json

    from esec.cli import main

    train = tmp_path / "train"
    for i, rec in enumerate([esec.simulate_action(a, seed=5, index=k)
                             for a in ACTIONS for k in range(3)]):
        esec.write_recording(rec, train / (rec.label or "") / f"r{i}.json")
    query = esec.simulate_action("push", seed=8, index=0)
    esec.write_recording(query, tmp_path / "q.json")
    assert main(["predict", str(tmp_path / "q.json"), "--train", str(train), "--json"]) == 0
    cli = json.loads(capsys.readouterr().out)
    mine = esec.chain_method("esec").fit(
        esec.samples_from_dataset(str(train))).predict_early(query).to_dict(fractions=True)
    assert {k: v for k, v in cli.items() if k not in ("file", "target_precision")} == mine
    # the library's own scale is percent (the same recordings as the data set trained on)
    percent = fitted.predict_early(query).to_dict()
    assert percent["prediction_power"] / 100 == pytest.approx(mine["prediction_power"])
    first = percent["trajectory"][-1]["scores"]
    assert {k: v / 100 for k, v in first.items()} == pytest.approx(
        mine["trajectory"][-1]["scores"])

"""Study analysis against figures worked out by hand (motor correction, removal, medians of
medians), and the export -> import round trip."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from esec.chain import chain_from_recording
from esec.errors import ParameterError
from esec.study import SceneCatalogue, StudyStore, Trial, read_results_dir, write_results_dir
from esec.study.analysis import (
    AnalysisParams,
    analyse,
    decision_column,
    low_performers,
    predictability,
)
from esec.viz import column_times, timed_prediction, train_classifier
from study_helpers import write_scene

# Scene lengths: the chop scenes last 10 s, the push scenes 20 s (fps 10: 101 and 201 frames).
SCENES = {"chop/a.json": ("chop", 10.0), "chop/b.json": ("chop", 10.0),
          "push/c.json": ("push", 20.0), "push/d.json": ("push", 20.0)}

# (scene, guess, time) per participant, in the order seen. With motor 0.3 s the scores are
# 100 (1 - (t - 0.3) / duration), written beside each.
ANSWERS = {
    "p1": [("chop/a.json", "chop", 2.3),    # 80
           ("chop/b.json", "chop", 4.3),    # 60
           ("push/c.json", "push", 5.3),    # 75
           ("push/d.json", "push", 10.3)],  # 50
    "p2": [("chop/a.json", "chop", 3.3),    # 70
           ("chop/b.json", "chop", 1.3),    # 90
           ("push/c.json", "push", 2.3),    # 90
           ("push/d.json", "chop", 4.0)],   # wrong
    "p3": [("chop/a.json", "chop", 0.2),    # 100: the press came within the motor time
           ("chop/b.json", "chop", 5.3),    # 50
           ("push/c.json", "push", 4.3),    # 80
           ("push/d.json", "push", 8.3)],   # 60
    "p4": [("chop/a.json", "chop", 6.3),    # 40
           ("chop/b.json", "chop", 2.3),    # 80
           ("push/c.json", "push", 25.0),   # 0: after the end of the scene
           ("push/d.json", "push", 6.3)],   # 70
    "p5": [("chop/a.json", "push", 1.0),    # all wrong: the low performer
           ("chop/b.json", "push", 1.0),
           ("push/c.json", "chop", 1.0),
           ("push/d.json", "chop", 1.0)],
    "p6": [("chop/a.json", "chop", 1.3),    # 90
           ("chop/b.json", "chop", 3.3),    # 70
           ("push/c.json", "push", 8.3),    # 60
           ("push/d.json", "push", 4.3)],   # 80
}


@pytest.fixture()
def catalogue(tmp_path: Path) -> SceneCatalogue:
    for rel, (label, duration) in SCENES.items():
        write_scene(tmp_path / "scenes", rel, label, duration)
    return SceneCatalogue(tmp_path / "scenes")


def _trials() -> list[Trial]:
    return [Trial(pid, i, sid, SCENES[sid][0], guess, t)
            for pid, answers in ANSWERS.items() for i, (sid, guess, t) in enumerate(answers)]


def test_predictability_formula_and_motor_correction() -> None:
    assert predictability(2.3, 10.0, 0.3) == pytest.approx(80.0)
    assert predictability(2.3, 10.0, 0.0) == pytest.approx(77.0)
    assert predictability(0.2, 10.0, 0.3) == 100.0  # max(0, time - motor)
    assert predictability(25.0, 20.0, 0.3) == 0.0  # never negative
    with pytest.raises(ParameterError):
        predictability(1.0, 0.0, 0.3)


def test_removal_rule_by_hand() -> None:
    p = AnalysisParams()
    # Rates 0, 0.25, 0, 0, 1, 0: sorted 0 0 0 0 .25 1, Q1 = 0, Q3 = 0 + .75 * .25 = .1875;
    # fence = .1875 + max(3 * .1875, .1) = .75: only the rate 1 is above it.
    rates = {"p1": 0.0, "p2": 0.25, "p3": 0.0, "p4": 0.0, "p5": 1.0, "p6": 0.0}
    assert low_performers(rates, p) == ["p5"]
    # Four perfect, one with one mistake in ten: sorted 0 0 0 0 .1, Q1 = Q3 = 0 (IQR 0),
    # fence 0 + max(0, .1) = .1: a rate of .1 is not above it, .11 is.
    assert low_performers({"a": 0.0, "b": 0.0, "c": 0.1, "d": 0.0, "e": 0.0}, p) == []
    assert low_performers({"a": 0.0, "b": 0.0, "c": 0.11, "d": 0.0, "e": 0.0}, p) == ["c"]
    assert low_performers({"a": 0.0, "b": 0.5, "c": 0.11, "d": 0.0},
                          AnalysisParams(removal_min_excess=0.6)) == []


def test_analysis_by_hand(catalogue: SceneCatalogue) -> None:
    a = analyse(_trials(), catalogue)
    out = a.to_dict()
    assert out["participants"] == ["p1", "p2", "p3", "p4", "p6"]
    assert out["removed"] == ["p5"]
    assert out["motor_time_s"] == 0.3
    chop, push = out["per_action"]["chop"], out["per_action"]["push"]
    assert chop["trials"] == 10 and chop["accuracy"] == 1.0
    # (80+60 + 70+90 + 100+50 + 40+80 + 90+70) / 10
    assert chop["predictability_mean"] == pytest.approx(73.0)
    # person medians 70, 80, 75, 60, 80 -> 75
    assert chop["predictability_median"] == pytest.approx(75.0)
    assert push["trials"] == 10 and push["accuracy"] == pytest.approx(0.9)
    # (75+50 + 90 + 80+60 + 0+70 + 60+80) / 9
    assert push["predictability_mean"] == pytest.approx(565 / 9)
    # person medians 62.5, 90, 70, 35, 70 -> 70
    assert push["predictability_median"] == pytest.approx(70.0)
    assert out["predictability_mean"] == pytest.approx(1295 / 19)
    # each one's median over all correct trials: 67.5, 90, 70, 55, 75 -> 70
    assert out["predictability_median"] == pytest.approx(70.0)
    assert set(out) >= {"participants", "removed", "motor_time_s", "per_action",
                        "predictability_mean", "predictability_median"}
    assert set(chop) == {"trials", "accuracy", "predictability_mean", "predictability_median"}


def test_learning_effect_and_histograms_by_hand(catalogue: SceneCatalogue) -> None:
    a = analyse(_trials(), catalogue)
    first, second = a.learning["chop"]
    assert (first["trial"], first["n"]) == (1, 5)
    assert first["predictability_mean"] == pytest.approx((80 + 70 + 100 + 40 + 90) / 5)
    assert second["predictability_mean"] == pytest.approx((60 + 90 + 50 + 80 + 70) / 5)
    # push, 2nd time: p2 was wrong, so four values 50, 60, 70, 80
    assert a.learning["push"][1]["n"] == 4
    assert a.learning["push"][1]["predictability_mean"] == pytest.approx(65.0)
    # bins of 3: medians 70 -> [69, 72), 80 -> [78, 81) twice, 75 -> [75, 78), 60 -> [60, 63)
    assert a.histogram("chop") == {60.0: 1, 69.0: 1, 75.0: 1, 78.0: 2}


def test_uncorrected_figures(catalogue: SceneCatalogue) -> None:
    a = analyse(_trials(), catalogue, AnalysisParams(motor_time=0.0))
    # every chop score drops by 100 * 0.3 / 10 = 3 points, except p3's 0.2 s press (98)
    assert a.per_action["chop"]["predictability_mean"] == pytest.approx((730 - 9 * 3 - 2) / 10)


def test_decision_column_by_hand() -> None:
    starts = [0.0, 1.0, 2.5]
    assert [decision_column(starts, t) for t in (-0.1, 0.0, 0.5, 1.0, 2.4, 3.0)] == [
        0, 1, 1, 2, 2, 3]


def test_human_columns_on_the_scene_esec(catalogue: SceneCatalogue) -> None:
    a = analyse(_trials(), catalogue)
    assert not a.columns_relative
    starts = column_times(chain_from_recording(catalogue.recording("chop/a.json")),
                          catalogue.recording("chop/a.json"))
    # chop/a answers of the kept: 2.3, 3.3, 0.2, 6.3, 1.3 s, less 0.3 s motor time
    cols_a = [decision_column(starts, max(0.0, t - 0.3)) for t in (2.3, 3.3, 0.2, 6.3, 1.3)]
    assert sum(a.human_columns["chop"].values()) == 10
    for c in set(cols_a):
        assert a.human_columns["chop"][c] >= cols_a.count(c)


def test_esec_column_offsets_and_predictability(catalogue: SceneCatalogue, tmp_path: Path) -> None:
    for rel, (label, duration) in SCENES.items():
        write_scene(tmp_path / "train", rel, label, duration + 2.0, shift=0.05)
    model = train_classifier(tmp_path / "train")
    rec = catalogue.recording("push/c.json")
    tp = timed_prediction(model, rec, chain_from_recording(rec))
    # one participant answering exactly at ESEC's decision (plus motor time): offset 0
    trials = [Trial("q1", 0, "push/c.json", "push", "push", tp.time + 0.3)]
    a = analyse(trials, catalogue, model=model)
    assert a.columns_relative
    assert a.human_columns["push"] == {0: 1}
    assert a.esec is not None
    esec = a.esec["push"]
    assert esec["scenes"] == 1
    if tp.label == "push":
        assert esec["predictability_mean"] == pytest.approx(100 * (1 - tp.time / 20.0))
    else:
        assert esec["accuracy"] == 0.0 and esec["predictability_mean"] is None
    assert a.per_action["push"]["predictability_mean"] == pytest.approx(
        100 * (1 - tp.time / 20.0))


def test_export_import_round_trip(catalogue: SceneCatalogue, tmp_path: Path) -> None:
    trials = _trials()
    before = analyse(trials, catalogue).to_dict()
    files = write_results_dir(tmp_path / "results", trials)
    assert [f.name for f in files] == [f"p{i}.txt" for i in range(1, 7)]
    line = (tmp_path / "results" / "p1.txt").read_text().splitlines()[0]
    assert line == ("ANSWER: correct: yes, time: 2.300000, guess: Chop, action: Chop, "
                    "file: chop/a.json")
    again = read_results_dir(tmp_path / "results", catalogue)
    assert analyse(again, catalogue).to_dict() == before
    store = StudyStore(tmp_path / "s.sqlite")
    store.import_trials(again)
    assert analyse(store.trials(), catalogue).to_dict() == before
    assert math.isclose(store.trials("p4")[2].time, 25.0)

"""The real-takes report (``python -m esec.report.real_kit``) on a synthetic take in the
KIT layout: contact onsets against the ground truth's approach→lift boundaries, and the
onsets it lists as misses with the motion between onset and boundary."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from esec.params import PROFILES
from esec.report.real_kit import main, real_kit_report
from test_kit_synth import LEFT_TRUTH, RIGHT_TRUTH, write_take


def _layout(tmp_path: Path, right: list[object]) -> tuple[Path, Path]:
    """Two copies of the synthetic take (leave-one-take-out needs two); ``right`` is the
    right hand's truth of ``take_0``, ``take_1`` keeps the generator's."""
    takes, truth = tmp_path / "derived", tmp_path / "truth"
    for name, segs in (("take_0", right), ("take_1", RIGHT_TRUTH)):
        write_take(takes / "subject_1" / "task_1_k_cooking" / name)
        gt = truth / "subject_1" / "task_1_k_cooking" / f"{name}.json"
        gt.parent.mkdir(parents=True, exist_ok=True)
        gt.write_text(json.dumps({"right_hand": segs, "left_hand": LEFT_TRUTH}))
    return takes, truth


def _row(text: str, start: str) -> str:
    return next(line for line in text.splitlines() if line.startswith(start))


def test_onsets_at_the_boundaries_are_within_tolerance(tmp_path: Path) -> None:
    """The right hand reaches the bottle at frame 30 and the sponge at 140 (30 fps), the
    truth's approach→lift boundaries: every onset within 0.3 s, no miss listed."""
    # two takes leave one episode per class to train on: the thesis' rule predicts
    text = real_kit_report(*_layout(tmp_path, RIGHT_TRUTH), PROFILES["robust"], "robust",
                           "thesis")
    assert "| 100% of 4 |" in _row(text, "| onset vs approach→lift |")
    assert "| - | - | - | - | - | - |" in text


def test_an_onset_a_second_early_is_listed_with_the_motion_before_the_boundary(
    tmp_path: Path,
) -> None:
    """Truth that puts the bottle's approach→lift 18 frames (0.6 s) after the touch: that
    onset is a miss, −0.60 s, and between onset and boundary the hand carried the bottle
    (both centres moved by the same centimetres, more than 1 cm)."""
    right = list(RIGHT_TRUTH)
    right[4] = 48  # the lift of the bottle starts at frame 48, not 30
    takes, truth = _layout(tmp_path, right)
    out = tmp_path / "report.md"
    assert main([str(takes), str(truth), "--out", str(out), "--rule", "thesis"]) == 0
    text = out.read_text()
    assert "| 75% of 4 |" in _row(text, "| onset vs approach→lift |")
    miss = _row(text, "| subject_1/take_0 |")
    cells = [c.strip() for c in miss.strip("|").split("|")]
    assert cells[:4] == ["subject_1/take_0", "right", "bottle_1", "-0.60"]
    hand, obj = float(cells[4]), float(cells[5])
    assert hand > 1.0 and abs(hand - obj) < 0.5


def test_a_missing_ground_truth_folder_is_one_error_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    takes, _ = _layout(tmp_path, RIGHT_TRUTH)
    assert main([str(takes), str(tmp_path / "nowhere"), "--out",
                 str(tmp_path / "r.md")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "nowhere" in err[0]
    assert not (tmp_path / "r.md").exists()


def test_too_few_episodes_for_the_calibrated_rule_is_one_error_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # two takes: leave-one-take-out trains on one episode per class, which cannot calibrate
    takes, truth = _layout(tmp_path, RIGHT_TRUTH)
    assert main([str(takes), str(truth), "--out", str(tmp_path / "r.md")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "1 training recording" in err[0] and "--rule thesis" in err[0]
    assert not (tmp_path / "r.md").exists()

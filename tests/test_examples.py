"""The examples run and do what they say."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))

import cooperating_robot


@pytest.mark.parametrize("action", ["push", "take_down"])
def test_the_robot_joins_in_once_before_the_action_ends(action: str) -> None:
    robot, prediction, n_frames = cooperating_robot.watch(action, per_class=3, seed=3, demo=1)
    assert len(robot.acted) == 1  # once, never again
    frame, label, what = robot.acted[0]
    assert label == action == prediction.label  # it acts on the right action...
    assert prediction.rule == "belief"  # ...by the calibrated belief...
    assert frame == prediction.decision_frame < n_frames - 1  # ...before the action ends
    assert prediction.prediction_power > 0
    assert what == cooperating_robot.RESPONSES[action]

"""A robot that joins in once it knows the action (thesis ch. 3, "Action Prediction in
Robot Experiments": a human pushes blocks together or puts one on top of another; the robot
watches and starts the same action as soon as it is predicted).

The robot here is a stand-in: it records what it would do and when. It is trained on a few
simulated demonstrations per action, then watches one new recording frame by frame through
:class:`esec.FramePredictor`; ``on_decision`` fires once, during the frame that decides.
A calibrated decision is taken only when the belief reaches the threshold fitted for the
target precision; "unknown" makes the robot hold still instead of guessing.

    python examples/cooperating_robot.py [--action push] [--per-class 4] [--demo 1]
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field

import esec
from esec.learn.predict import UNKNOWN, Decision, Prediction

ACTIONS = ("push", "put_on_top", "take_down")

#: What the robot does once it knows the human's action.
RESPONSES = {
    "push": "push the other block towards the first one",
    "put_on_top": "put its own block on top of the stack",
    "take_down": "take its own block down from the stack",
}


@dataclass
class Robot:
    """Acts once, on the first decision; remembers the frame it acted at."""

    acted: list[tuple[int, str, str]] = field(default_factory=list)

    def on_decision(self, decision: Decision) -> None:
        what = ("hold still: this action is not one it was trained on"
                if decision.label == UNKNOWN else RESPONSES[decision.label])
        self.acted.append((decision.frame, decision.label, what))


def watch(action: str = "push", per_class: int = 4, seed: int = 3, demo: int = 1,
          actions: tuple[str, ...] = ACTIONS) -> tuple[Robot, Prediction, int]:
    """Train on ``per_class`` simulated demonstrations of each of ``actions``, then watch
    a new demonstration (number ``demo``) of ``action``. Returns the robot, the full
    prediction and the number of frames watched."""
    train = [esec.sample_from_recording(esec.simulate_action(a, seed=seed, index=i))
             for a in actions for i in range(per_class)]
    method = esec.chain_method("esec").fit(train)  # the calibrated rule (default)
    scene = esec.simulate_action(action, seed=seed + 1000, index=demo)
    robot = Robot()
    live = esec.FramePredictor(method, scene.objects, scene.fps, scene.up,
                               on_decision=robot.on_decision)
    for f in range(scene.n_frames):
        live.push(scene.frame(f))
    return robot, live.finish(), scene.n_frames


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--action", default="push", choices=ACTIONS)
    parser.add_argument("--per-class", type=int, default=4)
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--demo", type=int, default=1, help="which new demonstration")
    args = parser.parse_args()
    robot, prediction, frames = watch(args.action, args.per_class, args.seed, args.demo)
    for frame, label, what in robot.acted:
        print(f"frame {frame} of {frames}: the human does {label!r}; the robot will {what} "
              f"(prediction power {prediction.prediction_power:.0f}%, by {prediction.rule})")


if __name__ == "__main__":
    main()

"""Baseline methods the thesis compares ESEC with (ch. 4 §4.11, App. B).

``hmm``: the object-free HMM classifier on hand trajectories and its evaluation method
(the method ``"hmm"`` of :data:`esec.learn.registry.METHODS`); ``trajectory``: its input
type, preprocessing and features. hmmlearn and dtaidistance are imported only when a model
is trained.
"""

from __future__ import annotations

from esec.baselines.hmm import (
    FEATURES,
    UNDECIDED,
    HMMClassifier,
    HMMMethod,
    prediction_frame_from_membership,
    prediction_power_from_frame,
    window_frames_from_fps,
)
from esec.baselines.trajectory import (
    HandTrajectory,
    trajectory_from_boxes,
    trajectory_from_points,
    trajectory_from_recording,
)

__all__ = [
    "FEATURES",
    "UNDECIDED",
    "HMMClassifier",
    "HMMMethod",
    "HandTrajectory",
    "prediction_frame_from_membership",
    "prediction_power_from_frame",
    "trajectory_from_boxes",
    "trajectory_from_points",
    "trajectory_from_recording",
    "window_frames_from_fps",
]

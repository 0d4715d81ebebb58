"""Looking at a recording and its chain together: the viewer page (``esec view``)."""

from esec.viz.matrix import BLOCKS, BeliefPoint, belief_payload, chain_payload, column_times
from esec.viz.page import static_bytes, static_text, three_version, viewer_page, viewer_payload
from esec.viz.predict import TimedPrediction, timed_prediction, train_classifier
from esec.viz.scene import scene_duration, scene_payload

__all__ = [
    "BLOCKS",
    "BeliefPoint",
    "TimedPrediction",
    "belief_payload",
    "chain_payload",
    "column_times",
    "scene_duration",
    "scene_payload",
    "static_bytes",
    "static_text",
    "three_version",
    "timed_prediction",
    "train_classifier",
    "viewer_page",
    "viewer_payload",
]

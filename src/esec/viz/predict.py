"""ESEC's own prediction of a recording, on the recording's clock.

Trains the nearest-chain classifier on a labelled data set and runs the online predictor
over a recording's columns (thesis §4.10, frame-based prediction), returning the class
belief after every column and the decision moment in seconds. The viewer draws it; the
study compares it with the participants' decisions.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from esec.chain import Chain
from esec.learn.classify import ChainClassifier
from esec.learn.predict import prediction_from_chain
from esec.learn.samples import hand_span_from_chain, samples_from_dataset
from esec.params import Params
from esec.recording import Recording
from esec.viz.matrix import BeliefPoint, belief_payload

__all__ = ["TimedPrediction", "timed_prediction", "train_classifier"]


@dataclass(frozen=True)
class TimedPrediction:
    """The decision (label, 1-based column, time in seconds from the first frame, rule)
    and the belief after every observed column."""

    label: str
    column: int
    time: float
    method: str
    points: tuple[BeliefPoint, ...]

    def payload(self, truth: str | None) -> dict[str, object]:
        return belief_payload(self.points, self.label, self.column, self.time, self.method,
                              truth)


def train_classifier(
    folder: str | Path, params: Params | None = None, workers: int = 1
) -> ChainClassifier:
    """The ESEC nearest-chain classifier fitted on every recording of a labelled data set."""
    samples = samples_from_dataset(folder, params, workers=workers)
    return ChainClassifier().fit([s.chain for s in samples], [s.label for s in samples])


def timed_prediction(
    model: ChainClassifier, rec: Recording, chain: Chain, params: Params | None = None
) -> TimedPrediction:
    """Run the online predictor over ``chain`` (the ESEC of ``rec``), column by column as a
    stream delivers them; times come from the recording's frame times."""
    first, last = hand_span_from_chain(chain, rec.n_frames)
    pred = prediction_from_chain(model, chain, first, last, params)
    t0 = float(rec.times[0])
    end = rec.n_frames - 1

    def at(frame: int) -> float:
        return round(float(rec.times[min(max(frame, 0), end)]) - t0, 6)

    points = tuple(
        BeliefPoint(b.columns, at(b.frame), b.label, dict(b.scores)) for b in pred.beliefs
    )
    return TimedPrediction(pred.label, pred.decision_column, at(pred.decision_frame),
                           pred.method, points)

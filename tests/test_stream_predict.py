"""The live predictor agrees with the offline one and never looks at future frames."""

from __future__ import annotations

import pytest

from esec.learn.evaluate import chain_method
from esec.learn.samples import sample_from_recording
from esec.learn.stream import FramePredictor
from esec.params import PROFILES
from esec.recording import Recording
from esec.sim import simulate_action

ACTIONS = ("push", "put_on_top", "take_down", "shake")


@pytest.fixture(scope="module")
def data() -> tuple[list[Recording], list[Recording]]:
    train = [simulate_action(a, seed=5, index=i, noise="low") for a in ACTIONS for i in range(2)]
    test = [simulate_action(a, seed=6, index=0, noise="low") for a in ACTIONS]
    return train, test


@pytest.mark.parametrize("profile", ["thesis", "mavre"])
@pytest.mark.parametrize("denoise", ["none", "greedy", "viterbi"])
@pytest.mark.parametrize("sec", [False, True])
def test_streaming_equals_offline_and_decides_at_the_decision_frame(
    data: tuple[list[Recording], list[Recording]], denoise: str, sec: bool, profile: str
) -> None:
    train, test = data
    params = PROFILES[profile]
    method = chain_method("sec" if sec else "esec", denoise, params).fit(
        [sample_from_recording(r, params) for r in train]
    )
    for rec in test:
        offline = method.prediction(sample_from_recording(rec, params))
        live = FramePredictor(method, rec.objects, rec.fps, rec.up)
        first_decided = None
        for f in range(rec.n_frames):
            out = live.push(rec.frame(f))
            if out.decision is not None and first_decided is None:
                first_decided = (f, out.decision)
        final = live.finish()
        assert final.label == offline.label
        assert final.decision_frame == offline.decision_frame
        assert final.decision_column == offline.decision_column
        assert final.prediction_power == pytest.approx(offline.prediction_power)
        if offline.method != "end":
            # The decision appeared while frame F was pushed — not before, and it was
            # taken from frames up to F only.
            assert first_decided is not None
            frame, decision = first_decided
            assert frame == offline.decision_frame
            assert (decision.label, decision.column) == (offline.label, offline.decision_column)

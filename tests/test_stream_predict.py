"""The live predictor agrees with the offline one and never looks at future frames."""

from __future__ import annotations

from pathlib import Path

import pytest

from esec.learn.predict import Decision
from esec.learn.registry import chain_method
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


@pytest.mark.parametrize(("profile", "rule"), [("thesis", "calibrated"), ("mavre", "thesis")])
@pytest.mark.parametrize("denoise", ["none", "greedy", "viterbi"])
@pytest.mark.parametrize("sec", [False, True])
def test_streaming_equals_offline_and_decides_at_the_decision_frame(
    data: tuple[list[Recording], list[Recording]], denoise: str, sec: bool, profile: str,
    rule: str,
) -> None:
    train, test = data
    params = PROFILES[profile]
    method = chain_method("sec" if sec else "esec", denoise, params, rule).fit(
        [sample_from_recording(r, params) for r in train]
    )
    for rec in test:
        offline = method.predict_early(sample_from_recording(rec, params))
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
        assert final.withdrawn == offline.withdrawn
        if offline.rule not in ("end", "floor"):  # decided while frames came
            # The decision appeared while frame F was pushed — not before, and it was
            # taken from frames up to F only (one withdrawn at the end too).
            taken = offline.withdrawn
            label, frame_of, column = (
                (taken.label, taken.frame, taken.column) if taken is not None
                else (offline.label, offline.decision_frame, offline.decision_column))
            assert first_decided is not None
            frame, decision = first_decided
            assert frame == frame_of
            assert (decision.label, decision.column) == (label, column)


class _Recorder:
    """Notes, at each call, the frame the live predictor is on."""

    def __init__(self) -> None:
        self.calls: list[tuple[int, str]] = []
        self.live: FramePredictor | None = None

    def __call__(self, decision: Decision) -> None:
        assert self.live is not None
        self.calls.append((self.live.frame, decision.label))


@pytest.mark.parametrize("alignment", [
    "position",
    # Under dtw the decision falls on a column that a settling event closes when a touch or
    # static row changes at frame F: the stream emits it during F, and its accepted frame
    # is F (esec.chain.filters.EventGrouper), so the offline replay decides when it can.
    "dtw",
])
def test_on_decision_fires_once_during_the_deciding_frame(
    data: tuple[list[Recording], list[Recording]], alignment: str
) -> None:
    train, test = data
    method = chain_method("esec", alignment=alignment).fit(
        [sample_from_recording(r) for r in train])
    for rec in test:
        robot = _Recorder()
        live = FramePredictor(method, rec.objects, rec.fps, rec.up, on_decision=robot)
        robot.live = live
        answers = [live.push(rec.frame(f)).answer for f in range(rec.n_frames)]
        final = live.finish()
        calls = robot.calls
        assert len(calls) == 1
        if final.rule in ("end", "floor"):  # never decided while frames came: by finish()
            assert set(answers) == {"not yet"}
        else:
            frame, label = calls[0]
            assert (frame, label) == (final.decision_frame, final.label)
            assert set(answers[:frame]) == {"not yet"}
            assert set(answers[frame:]) == {final.label}


def test_the_belief_is_a_distribution_after_every_frame(
    data: tuple[list[Recording], list[Recording]]
) -> None:
    train, test = data
    method = chain_method("esec").fit([sample_from_recording(r) for r in train])
    rec = test[0]
    live = FramePredictor(method, rec.objects, rec.fps, rec.up)
    seen = 0
    for f in range(rec.n_frames):
        p = live.push(rec.frame(f)).probabilities
        if p is not None:
            seen += 1
            assert set(p) == set(ACTIONS) and abs(sum(p.values()) - 1) < 1e-9
    assert seen > rec.n_frames // 2  # from the first column on, every frame has one
    thesis = chain_method("esec", rule="thesis").fit([sample_from_recording(r) for r in train])
    live = FramePredictor(thesis, rec.objects, rec.fps, rec.up)
    assert all(live.push(rec.frame(f)).probabilities is None for f in range(rec.n_frames))


def test_a_live_predictor_needs_a_fitted_method() -> None:
    from sklearn.exceptions import NotFittedError

    import esec

    rec = esec.read_recording(Path(__file__).parent / "fixtures" / "put_on_top.json")
    with pytest.raises(NotFittedError):
        esec.FramePredictor(esec.chain_method("esec"), rec.objects, rec.fps, rec.up)

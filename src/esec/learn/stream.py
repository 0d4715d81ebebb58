"""Live prediction: frames in, the growing chain and the current belief out.

:class:`FramePredictor` chains the streaming pieces — :class:`~esec.chain.ChainBuilder`
(relations, roles, columns), the causal denoiser of the method, and the
:class:`~esec.learn.predict.PredictionStream` — so that a robot (or the browser viewer) can
feed one frame at a time and read, after each frame, the columns that appeared, the running
best guess, the class belief (calibrated rule) and, once, the decision; or pass
``on_decision`` to be called at that moment (thesis ch. 3: a robot that helps once it knows
the action). It gives exactly the answer of the offline path
(:meth:`ChainMethod.predict_early` on the batch chain); tests check it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from sklearn.utils.validation import check_is_fitted

from esec.chain import ChainBuilder, Column
from esec.chain.stream import frame_of
from esec.learn.chain_method import ChainMethod
from esec.learn.predict import (
    NOT_YET,
    Belief,
    Decision,
    DecisionCallback,
    Prediction,
    prediction_from_stream,
)
from esec.learn.samples import hand_span_from_chain
from esec.params import Params
from esec.recording import Frame
from esec.recording.objects import ObjectLike

__all__ = ["FrameBelief", "FramePredictor"]


@dataclass(frozen=True)
class FrameBelief:
    """After one frame: the new chain columns (symbol codes), the belief after the latest
    column (running guess, per-class similarity and, calibrated, probability) and the
    decision once made (no later frame changes it; only :meth:`FramePredictor.finish` can
    withdraw it, at the end of the action). ``frame`` is the index of the frame
    just pushed (0-based: frames pushed so far, which is the source's frame index only
    when no frame was dropped) and ``time`` its time in seconds (the pushed
    :class:`~esec.recording.Frame`'s own); units of the belief as in
    :class:`~esec.learn.predict.Belief` (similarities in percent, probabilities as
    fractions). A :class:`Decision`'s ``frame`` counts pushed frames too."""

    frame: int
    new_columns: tuple[Column, ...]
    belief: Belief | None  # None until the first column
    decision: Decision | None
    time: float

    @property
    def answer(self) -> str:
        """The decided label ("unknown" included), or "not yet"."""
        return self.decision.label if self.decision is not None else NOT_YET

    @property
    def label(self) -> str | None:
        """The running best guess: the class most similar to the chain so far (None before
        the first column). Not a decision: see :attr:`answer`."""
        return None if self.belief is None else self.belief.label

    @property
    def probabilities(self) -> dict[str, float] | None:
        """The class belief now (None before the first column or under the thesis' rule)."""
        return None if self.belief is None else self.belief.probabilities


class FramePredictor:
    """Feed frames with :meth:`push`; :meth:`finish` gives the full :class:`Prediction`
    (its prediction power needs the frame at which the hand leaves, known only at the end).

    ``method`` is a fitted :class:`ChainMethod` (ESEC or SEC, with or without denoising).
    The Hand must be declared in ``objects`` or given in ``roles`` (as for ChainBuilder).
    ``on_decision`` is called with the :class:`Decision` during the :meth:`push` (or
    :meth:`finish`) that decides, and at most once more, during :meth:`finish`, when the
    decision is withdrawn (``Decision(label=..., rule="withdrawn")``, the label the end's
    answer: the class most similar to the whole chain, or "unknown";
    :attr:`Prediction.withdrawn` keeps the early one; ``docs/spec-notes.md``, "Withdrawn
    decisions").

    :meth:`finish` means *the action has ended*: it judges the whole chain (the answer of
    a stream still undecided, the withdrawal of a decision the rest of the action
    contradicts). A robot that stops watching once it has acted reads :attr:`decision`
    and does not call :meth:`finish`: a chain cut short after the deciding column matches
    no trained action as a whole, and its decision would be withdrawn.
    """

    def __init__(
        self,
        method: ChainMethod,
        objects: Sequence[ObjectLike],
        fps: float,
        up: str = "+z",
        params: Params | None = None,
        roles: Mapping[str, str] | None = None,
        name: str = "",
        on_decision: DecisionCallback | None = None,
    ) -> None:
        check_is_fitted(method)  # NotFittedError before fit, as every estimator gives
        self.method = method
        p = params if params is not None else method.params
        self.builder = ChainBuilder(objects, fps, up, p, roles, name)
        self.denoiser = method.causal_denoiser()
        self.predictor = method.predictor_.stream(on_decision)
        self.frame = -1
        self._last_sec: npt.NDArray[np.int8] | None = None
        # The events opened so far that were given to the predictor (the open column;
        # not with a denoiser or SEC columns, whose columns are not the stream's).
        self._opened = 0
        self._use_openings = self.denoiser is None and not method.sec

    @property
    def decision(self) -> Decision | None:
        return self.predictor.decision

    def _feed(self, col: Column) -> None:
        symbols = col.symbols
        if self.denoiser is not None:
            fixed = self.denoiser.push(symbols)
            if fixed is None:
                return
            symbols = fixed
        if self.method.sec:
            touch = symbols[:10]
            if self._last_sec is not None and np.array_equal(touch, self._last_sec):
                return
            self._last_sec = touch.copy()
            symbols = touch
        self.predictor.push(symbols, col.accepted_frame)

    def push(
        self,
        frame: Frame | npt.ArrayLike,
        visible: npt.ArrayLike | None = None,
        cubes: npt.ArrayLike | None = None,
        points: Mapping[int, npt.NDArray[np.float64] | None] | None = None,
    ) -> FrameBelief:
        """The belief after ``frame`` (a :class:`~esec.recording.Frame`, such as
        ``recording.frame(f)``). The old form ``push(boxes, visible, cubes=None,
        points=None)`` still works but warns."""
        f = frame_of(frame, visible, cubes, points, "FramePredictor.push",
                     time=(self.frame + 1) / self.builder.fps)
        cols = self.builder.push(f)
        self.frame += 1  # only once the frame was taken (a refused frame changes nothing)
        for col in cols:
            self._feed(col)
        if self._use_openings:
            # An event that opened with this frame: its provisional column, after the
            # columns handed out with it (docs/spec-notes.md, "The open column").
            for o in self.builder.openings_from(self._opened):
                self._opened += 1
                self.predictor.push_open(o.symbols, o.frame)
        belief = self.predictor.beliefs[-1] if self.predictor.beliefs else None
        return FrameBelief(self.frame, tuple(cols), belief, self.predictor.decision, f.time)

    def finish(self) -> Prediction:
        """The action has ended: the prediction with P_F over the hand's span (eq. 7);
        the end-of-observation answer or withdrawal (class docstring) happens here."""
        n_before = len(self.builder.chain.frames)
        chain = self.builder.finish()
        # A column whose event window was still open at the end arrives with finish().
        for c in range(n_before, chain.n_columns):
            self._feed(Column(chain.matrix[:, c], chain.frames[c], chain.accepted_frames[c]))
        first, last = hand_span_from_chain(chain, self.frame + 1)
        return prediction_from_stream(self.predictor, first, last)

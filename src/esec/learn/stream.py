"""Live prediction: frames in, the growing chain and the current belief out.

:class:`FramePredictor` chains the streaming pieces — :class:`~esec.chain.ChainBuilder`
(relations, roles, columns), the causal denoiser of the method, and the
:class:`~esec.learn.predict.OnlinePredictor` — so that a robot (or the browser viewer) can
feed one frame at a time and read, after each frame, the columns that appeared, the running
best guess and, once, the decision. It gives exactly the answer of the offline path
(:meth:`ChainMethod.prediction` on the batch chain); tests check it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from esec.chain import ChainBuilder, Column
from esec.chain.stream import frame_of
from esec.denoise import CausalDenoiser
from esec.learn.evaluate import ChainMethod, library_grammar
from esec.learn.predict import (
    Belief,
    Decision,
    OnlinePredictor,
    Prediction,
    prediction_from_predictor,
)
from esec.learn.samples import hand_span_from_chain
from esec.params import Params
from esec.recording import Frame
from esec.recording.objects import ObjectLike

__all__ = ["FrameBelief", "FramePredictor"]


@dataclass(frozen=True)
class FrameBelief:
    """After one frame: the new chain columns (symbol codes), the running guess and the
    decision once made (it never changes afterwards)."""

    frame: int
    new_columns: tuple[Column, ...]
    belief: Belief | None  # None until the first column
    decision: Decision | None


class FramePredictor:
    """Feed frames with :meth:`push`; :meth:`finish` gives the full :class:`Prediction`
    (its prediction power needs the frame at which the hand leaves, known only at the end).

    ``method`` is a fitted :class:`ChainMethod` (ESEC or SEC, with or without denoising).
    The Hand must be declared in ``objects`` or given in ``roles`` (as for ChainBuilder).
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
    ) -> None:
        self.method = method
        p = params if params is not None else method.params
        self.builder = ChainBuilder(objects, fps, up, p, roles, name)
        self.denoiser = (
            CausalDenoiser(library_grammar(), method.denoise)  # type: ignore[arg-type]
            if method.denoise != "none" else None
        )
        self.predictor = OnlinePredictor(method.model_, method.params)
        self.frame = -1
        self._last_sec: npt.NDArray[np.int8] | None = None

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
        f = frame_of(frame, visible, cubes, points, "FramePredictor.push")
        self.frame += 1
        cols = self.builder.push(f)
        for col in cols:
            self._feed(col)
        belief = self.predictor.beliefs[-1] if self.predictor.beliefs else None
        return FrameBelief(self.frame, tuple(cols), belief, self.predictor.decision)

    def finish(self) -> Prediction:
        """End of the stream: the prediction with P_F over the hand's span (eq. 7)."""
        n_before = len(self.builder.chain.frames)
        chain = self.builder.finish()
        # A column whose event window was still open at the end arrives with finish().
        for c in range(n_before, chain.n_columns):
            self._feed(Column(chain.matrix[:, c], chain.frames[c], chain.accepted_frames[c]))
        first, last = hand_span_from_chain(chain, self.frame + 1)
        return prediction_from_predictor(self.predictor, first, last)

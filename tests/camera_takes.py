"""Camera-like KIT takes built from box centres, for the tests of episodes and contact
dating: a right hand, a table and a cup, 10 cm boxes with 3 mm of jitter."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from esec.readers.take import Take
from esec.recording import recording_from_boxes


def cup_take(hand: npt.NDArray[np.float64], cup: npt.NDArray[np.float64], fps: float,
             rng: np.random.Generator) -> Take:
    """The take of a right hand and a cup with centres ``hand``, ``cup`` (``(n, 3)``) on a
    table, 10 cm boxes, 3 mm of Gaussian jitter on the hand's and the cup's bounds."""
    n = hand.shape[0]
    table = np.tile([-1, -1, -0.02, 1, 1, 0.0], (n, 1))
    half = 0.05
    boxes = np.stack([np.concatenate([hand - half, hand + half], axis=1), table,
                      np.concatenate([cup - half, cup + half], axis=1)], axis=1)
    boxes[:, [0, 2]] += rng.normal(0, 0.003, (n, 2, 6))
    rec = recording_from_boxes(["right_hand", "table", "cup"], boxes, fps=fps,
                               roles={"ground": "table"})
    return Take(rec, np.arange(n, dtype=np.int64), hands={"right": "right_hand"})

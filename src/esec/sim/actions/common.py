"""What several actions share: choosing the face to grasp and how deep to grip."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from esec.sim.build import Build, Retry, side
from esec.sim.layout import BRUSH

__all__ = ["grip_face", "side_overlap"]


def grip_face(
    b: Build, obj: int, avoid: Sequence[int] = (), top_p: float = 0.0
) -> tuple[int, float]:
    """A face of ``obj`` to grasp: the top with probability ``top_p``, otherwise a side
    whose approach corridor (15 cm out) is clear of ``avoid``."""
    if b.chance(top_p):
        return 2, 1.0
    order = b.rng.permutation(4)
    for k in order:
        axis, sign = int(k) // 2, (1.0 if int(k) % 2 == 0 else -1.0)
        probe = b.tl.pos[obj][:2] + side(axis, sign)[:2] * (b.tl.half(obj)[axis] + 0.15)
        clear = all(
            np.any(np.abs(probe - b.tl.pos[o][:2]) > b.tl.half(o)[:2] + 0.08) for o in avoid
        )
        if clear:
            return axis, sign
    raise Retry


def side_overlap(b: Build, obj: int, below: float = 0.0) -> float:
    """How far a side grasp reaches below the top of ``obj``: a share of the hand's height,
    leaving ``BRUSH`` (plus ``below``, what the object will sink into) between the hand's
    bottom and whatever the object stands on or in."""
    most = float(b.tl.size[obj][2]) - below - BRUSH - 0.003
    if most < 0.004:
        raise Retry
    want = b.u((0.25, 0.6)) * float(b.tl.size[b.hand][2])
    return float(np.clip(want, 0.004, most))

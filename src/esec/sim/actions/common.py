"""What several actions share: choosing the face to grasp and how deep to grip."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from esec.sim.build import Build, Retry, side
from esec.sim.layout import BRUSH

__all__ = ["grip_face", "side_overlap", "top_p"]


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


def top_p(b: Build, obj: int, p: float) -> float:
    """The chance of grasping ``obj`` from above: ``p``, or 1 for a cube lower than 3 cm,
    when the hand's fingers can close around it (the hand wider than the object by 1 cm
    on both horizontal axes), else 0."""
    fits = bool(np.all(b.tl.size[obj][:2] <= b.tl.size[b.hand][:2] - 0.01))
    if not fits:
        return 0.0
    return 1.0 if float(b.tl.size[obj][2]) < 0.03 else p


def side_overlap(b: Build, obj: int, below: float = 0.0, top: bool = False) -> float:
    """How far a grasp reaches below the top of ``obj``: from a side, a share of the hand's
    height; from above (``top``), the fingers a share of the object's height down its
    sides; leaving ``BRUSH`` (plus ``below``, what the object will sink into) between the
    hand's bottom and whatever the object stands on or in."""
    most = float(b.tl.size[obj][2]) - below - BRUSH - 0.003
    if most < 0.004:
        raise Retry
    if top:
        # Fingers closing on the object from above reach down its sides.
        want = b.u((0.2, 0.5)) * float(b.tl.size[obj][2])
    else:
        want = b.u((0.25, 0.6)) * float(b.tl.size[b.hand][2])
    return float(np.clip(want, 0.004, most))

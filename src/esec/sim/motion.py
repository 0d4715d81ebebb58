"""Motion curves: the minimum-jerk time scaling, loops and rotations.

Hand motion in reaching and transport follows the minimum-jerk profile (Flash & Hogan
1985): a move from ``p0`` to ``p1`` in time ``T`` is ``p0 + (p1 - p0) s(t / T)`` with
``s(τ) = 10τ³ - 15τ⁴ + 6τ⁵``, zero velocity and acceleration at both ends. Every
function is vectorised over the sample times; :mod:`esec.sim.primitives` builds the hand's
moves from them.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

__all__ = ["loop_offsets", "minimum_jerk", "quat_about_axis", "rotate"]

FloatArray = npt.NDArray[np.float64]


def minimum_jerk(tau: npt.ArrayLike) -> FloatArray:
    """The minimum-jerk time scaling ``s(τ) = 10τ³ - 15τ⁴ + 6τ⁵`` for ``τ`` in [0, 1]
    (clipped outside): 0 → 0, 1 → 1, with zero velocity and acceleration at both ends."""
    t = np.clip(np.asarray(tau, dtype=np.float64), 0.0, 1.0)
    out: FloatArray = t * t * t * (10.0 + t * (-15.0 + 6.0 * t))
    return out


def loop_offsets(
    tau: npt.ArrayLike, rounds: float, u: npt.ArrayLike, v: npt.ArrayLike
) -> FloatArray:
    """Offsets ``(n, 3)`` of an elliptic loop that starts and ends at offset zero.

    The point runs ``rounds`` times round the ellipse with semi-axes ``u`` and ``v``
    (vectors, ``(3,)``) at constant angular speed: ``u sin φ + v (1 - cos φ)``,
    ``φ = 2π rounds τ``: stirring goes round, and a shaking or sawing hand moves on a
    flat ellipse rather than a line (it never stops at the turning points).
    """
    phi = 2.0 * np.pi * float(rounds) * np.clip(np.asarray(tau, dtype=np.float64), 0.0, 1.0)
    uu = np.asarray(u, dtype=np.float64)
    vv = np.asarray(v, dtype=np.float64)
    out: FloatArray = np.sin(phi)[:, None] * uu + (1.0 - np.cos(phi))[:, None] * vv
    return out


def quat_about_axis(axis: npt.ArrayLike, angle: npt.ArrayLike) -> FloatArray:
    """Quaternions ``(n, 4)`` (w x y z) of rotations by ``angle (n,)`` radians about the unit
    ``axis (3,)``."""
    ax = np.asarray(axis, dtype=np.float64)
    ax = ax / np.linalg.norm(ax)
    half = 0.5 * np.atleast_1d(np.asarray(angle, dtype=np.float64))
    out: FloatArray = np.concatenate((np.cos(half)[:, None], np.sin(half)[:, None] * ax), axis=1)
    return out


def rotate(quat: npt.ArrayLike, vectors: npt.ArrayLike) -> FloatArray:
    """Rotate ``vectors (..., 3)`` by unit quaternions ``quat (..., 4)`` (broadcasting)."""
    q = np.asarray(quat, dtype=np.float64)
    v = np.asarray(vectors, dtype=np.float64)
    w = q[..., :1]
    r = q[..., 1:]
    # v' = v + 2 r × (r × v + w v): the standard expansion of q v q*.
    t = np.cross(r, v) + w * v
    out: FloatArray = v + 2.0 * np.cross(r, t)
    return out

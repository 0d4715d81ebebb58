"""One scene from an action name and a random generator: stage, act, check, dress.

The action (:mod:`esec.sim.actions`) lays out its objects and moves the hand with the
shared primitives; the timeline is rendered at the scene's frame rate; a cube that a
cover encloses down to the table is out of sight; layouts in which the hand brushes
something are redrawn; distractors are added where nothing passes; ids are neutral and
the cubes come in a random order, so that neither tells the tool from the target.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Final

import numpy as np
import numpy.typing as npt

from esec.errors import ParameterError
from esec.geometry import aabb_from_cube
from esec.sim.actions import ACTIONS, REGISTRY
from esec.sim.build import Build, Retry
from esec.sim.layout import add_distractors, is_clean, stage
from esec.sim.model import Hold, Scene, SimObject
from esec.sim.style import Style
from esec.sim.timeline import IDENTITY

__all__ = ["FPS_CHOICES", "UP_CHOICES", "scene_from_action"]

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]

#: Frame rates a scene is recorded at when none is asked for (VR engines, cameras, mocap).
FPS_CHOICES: Final = (15.0, 30.0, 60.0, 90.0)
#: World up axes a scene is written in when none is asked for (robotics +z, camera -y).
UP_CHOICES: Final = ("+z", "+z", "+y", "-y")
#: A cover whose rim is this close to the table hides what it encloses.
_SEE_UNDER: Final = 0.01


def _occluded(b: Build, centres: FloatArray, quats: FloatArray, visible: BoolArray) -> None:
    """Objects enclosed by another box whose bottom is within ``_SEE_UNDER`` of theirs
    cannot be seen (a cover over a cube, thesis ch. 5 "Hide" and "Uncover")."""
    size = np.broadcast_to(np.array(b.tl.size), centres.shape)
    boxes = aabb_from_cube(centres, size, quats)
    for pair in b.allowed:
        i, j = sorted(pair)
        for outer, inner in ((i, j), (j, i)):
            bo, bi = boxes[:, outer], boxes[:, inner]
            inside = np.all(bo[:, :3] <= bi[:, :3] + 1e-9, axis=1) & np.all(
                bi[:, 3:] <= bo[:, 3:] + 1e-9, axis=1
            )
            down = bo[:, 2] - bi[:, 2] < _SEE_UNDER
            visible[:, inner] &= ~(inside & down & visible[:, outer])


def scene_from_action(
    action: str,
    rng: np.random.Generator,
    style: Style,
    fps: float | None = None,
    up: str | None = None,
) -> Scene:
    """Simulate one ``action`` (one of :data:`~esec.sim.actions.ACTIONS`) with ``rng`` in
    ``style``; ``fps`` and ``up`` are drawn when not given. Layouts that do not fit are
    redrawn from the same generator, so the scene is a function of ``rng``'s state."""
    if action not in REGISTRY:
        raise ParameterError(f"unknown action {action!r}; expected one of {', '.join(ACTIONS)}")
    rate = float(fps) if fps is not None else float(rng.choice(FPS_CHOICES))
    axis = up if up is not None else str(rng.choice(UP_CHOICES))
    for _ in range(200):
        b = Build(rng, style, table_top=round(float(rng.uniform(0.0, 0.9)), 3))
        stage(b)
        try:
            REGISTRY[action](b)
        except Retry:
            continue
        times, centres, quats, visible = b.tl.render(rate)
        _occluded(b, centres, quats, visible)
        if not is_clean(b, times, centres, quats, visible):
            continue
        extra = add_distractors(b, times, centres, quats, visible)
        if extra:
            n = len(extra)
            rest = np.array([b.tl.pos[i] for i in extra])
            centres = np.concatenate((centres, np.broadcast_to(rest, (len(times), n, 3))), axis=1)
            quats = np.concatenate((quats, np.broadcast_to(IDENTITY, (len(times), n, 4))), axis=1)
            visible = np.concatenate((visible, np.ones((len(times), n), dtype=bool)), axis=1)
        return _dress(b, action, style, rate, axis, times, centres, quats, visible)
    raise ParameterError(f"could not lay out a {action} scene in style {style.name}")


def _dress(
    b: Build,
    action: str,
    style: Style,
    fps: float,
    up: str,
    times: FloatArray,
    centres: FloatArray,
    quats: FloatArray,
    visible: BoolArray,
) -> Scene:
    """Neutral ids (``hand``, ``table``, ``cube01``...) and a random order of the cubes."""
    rng = b.rng
    cubes = [i for i in range(len(b.objects)) if i not in (b.hand, b.table)]
    order = np.array([b.hand, b.table, *(cubes[int(k)] for k in rng.permutation(len(cubes)))])
    labels = [f"cube{k + 1:02d}" for k in range(len(cubes))]
    new_id = {b.hand: "hand", b.table: "table"}
    for lab, i in zip(labels, order[2:], strict=True):
        new_id[int(i)] = lab
    objects: list[SimObject] = []
    for i in order:
        o = b.objects[int(i)]
        parent = None if o.parent is None else new_id[int(o.parent)]
        objects.append(replace(o, id=new_id[int(i)], parent=parent))
    where = {int(old): new for new, old in enumerate(order)}
    holds = tuple(Hold(where[h.obj], h.start, h.end) for h in b.tl.holds)
    return Scene(
        action=action,
        style=style.name,
        fps=fps,
        up=up,
        table_top=b.table_top,
        objects=tuple(objects),
        times=times,
        centres=centres[:, order],
        sizes=np.array(b.tl.size)[order],
        quats=quats[:, order],
        visible=visible[:, order],
        oriented=np.array(b.oriented, dtype=bool)[order],
        holds=holds,
    )

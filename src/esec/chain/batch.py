"""Batch ESEC of a whole recording or of per-pair relation codes (thesis §4.2-4.5), built
from the streaming classes of ``esec.chain.stream``."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

from esec.chain.filters import (
    hold_filter,
    hold_filter_pairs,
)
from esec.chain.model import (
    Chain,
)
from esec.chain.stream import (
    ChainCore,
    _anchor_roles,
)
from esec.errors import ChainError
from esec.geometry import canonical_boxes
from esec.params import Params, default_params
from esec.recording.objects import ObjectLike, objects_with_roles
from esec.relations import RecordingLike, relations_from_recording
from esec.roles import (
    RoleAssignment,
    ground_from_frame,
    hand_from_sequence,
)


def esec_from_relations(
    touch: npt.ArrayLike,
    static: npt.ArrayLike,
    dynamic: npt.ArrayLike,
    visible: npt.ArrayLike,
    objects: Sequence[ObjectLike],
    *,
    boxes: npt.ArrayLike | None = None,
    roles: Mapping[str, str] | None = None,
    params: Params | None = None,
    name: str = "",
    source: str = "<relations>",
    fps: float | None = None,
) -> tuple[Chain, RoleAssignment]:
    """The ESEC of per-pair relation codes (batch; thesis §4.2-4.3).

    ``touch``, ``static``, ``dynamic``: ``(F, P)`` codes over the pairs ``i < j`` of
    ``objects`` (static from ``i``'s point of view); ``visible (F, N)``; ``boxes (F, N, 6)``
    canonical boxes (axis 2 up), needed to infer Hand/Ground and to rank fragments. ``roles``
    may give ``{"hand": id, "ground": id}`` (role -> object id); otherwise the recording's
    declared roles are used, else they are inferred (reported in the returned
    :class:`RoleAssignment`). The temporal filter (``params.min_hold_frames``) is applied to
    every pair's codes and to visibility *before* roles, so roles see the filtered touch.

    The one thing the batch path knows that a stream does not is the whole recording, which
    the Hand's inference needs; with the Hand and Ground decided, the whole recording goes
    through :class:`~esec.chain.stream.ChainCore` as one block, so batch and stream share
    every other rule.
    """
    p = params if params is not None else default_params()
    t_raw = np.asarray(touch, dtype=np.int8)
    s_raw = np.asarray(static, dtype=np.int8)
    d_raw = np.asarray(dynamic, dtype=np.int8)
    vis_raw = np.asarray(visible, dtype=np.bool_)
    n = len(objects)
    n_frames = t_raw.shape[0]
    n_pairs = n * (n - 1) // 2
    for label, arr in (("touch", t_raw), ("static", s_raw), ("dynamic", d_raw)):
        if arr.shape != (n_frames, n_pairs):
            raise ChainError(
                f"{source}: {label}: expected shape {(n_frames, n_pairs)}, got {arr.shape}"
            )
    if vis_raw.shape != (n_frames, n):
        raise ChainError(f"{source}: visible: expected shape {(n_frames, n)}, got {vis_raw.shape}")
    if n_frames == 0:
        raise ChainError(f"{source}: no frames")
    bx = None if boxes is None else np.asarray(boxes, dtype=np.float64)
    hand, ground, hand_how, ground_how = _anchor_roles(objects, roles, source)
    # The hold filter keeps frame 0 as it is, so the Ground is read from the raw first frame.
    if ground is None and not ground_how:
        if bx is None:
            raise ChainError(f"{source}: the ground is not declared and no boxes to infer it")
        ground, ground_how = ground_from_frame(bx[0], vis_raw[0], t_raw[0], exclude=hand)
    if hand is None and not hand_how:
        if bx is None:
            raise ChainError(f"{source}: the hand is not declared and no boxes to infer it")
        m = p.min_hold_frames
        t, _, _ = hold_filter_pairs(t_raw, s_raw, d_raw, m)
        vis = hold_filter(vis_raw.astype(np.int8), m).astype(np.bool_)
        hand, hand_how = hand_from_sequence(bx, vis, t, exclude=ground)
    core = ChainCore(
        objects, p, name=name, source=source, fps=fps,
        anchors=(hand, ground, hand_how, ground_how),
    )
    core.push_block(t_raw, s_raw, d_raw, vis_raw, bx)
    return core.finish(), core.roles


@dataclass(frozen=True, eq=False)
class Extraction:
    """The ESEC of a recording with the role assignment (and how each role was decided)."""

    chain: Chain
    roles: RoleAssignment


class _NamedRecording(RecordingLike, Protocol):
    @property
    def objects(self) -> Sequence[ObjectLike]: ...

    @property
    def label(self) -> str | None: ...

    @property
    def source(self) -> str: ...


class _Reroled:
    """``rec`` seen with the roles of ``roles`` declared on its objects
    (:func:`esec.recording.objects_with_roles`); every other attribute is ``rec``'s."""

    def __init__(self, rec: _NamedRecording, roles: Mapping[str, str]) -> None:
        self._rec = rec
        self.objects = objects_with_roles(rec.objects, roles)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._rec, name)


def extraction_from_recording(
    rec: _NamedRecording, params: Params | None = None, roles: Mapping[str, str] | None = None
) -> Extraction:
    """Relations of every pair (``relations_from_recording``), then roles and the ESEC
    (thesis §4.2-4.5); see :func:`esec_from_relations` for the rules."""
    p = params if params is not None else default_params()
    # The relations read who the hand is from the objects: roles= declares it there.
    rel = relations_from_recording(rec if not roles else _Reroled(rec, roles), p)
    canon = canonical_boxes(np.asarray(rec.boxes, dtype=np.float64), rec.up)
    chain, assignment = esec_from_relations(
        rel.touch, rel.static, rel.dynamic, rec.visible, rec.objects,
        boxes=canon, roles=roles, params=p, name=rec.label or "", source=rec.source,
        fps=rec.fps,
    )
    return Extraction(chain, assignment)


def chain_from_recording(rec: _NamedRecording, params: Params | None = None) -> Chain:
    """The ESEC of a recording (batch); ``sec_from_chain`` gives its SEC."""
    return extraction_from_recording(rec, params).chain

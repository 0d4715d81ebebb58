"""A tracker drop-out shorter than the minimum duration changes no chain, whatever the
geometry: boxes, oriented cubes (a motion-capture rigid body, a VR engine's object) or
point clouds keep the last seen geometry through it, on the batch and the streaming path
(spec-notes "Drop-outs shorter than the minimum duration")."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import esec
from esec.relations import relations_from_recording
from esec.roles import pair_lookup
from esec.symbols import Symbol


@pytest.fixture(scope="module")
def lay() -> esec.Recording:
    # The laid tool is an oriented cube: the recording has exact geometry.
    r = esec.simulate_action("lay", 1, fps=60)
    assert r.cubes is not None
    return r


def _dropped(rec: esec.Recording, obj: str, frames: slice) -> esec.Recording:
    n = rec.index(obj)
    boxes, visible = rec.boxes.copy(), rec.visible.copy()
    cubes = None if rec.cubes is None else rec.cubes.copy()
    boxes[frames, n] = np.nan
    visible[frames, n] = False
    if cubes is not None:
        cubes[frames, n] = np.nan
    return dataclasses.replace(rec, boxes=boxes, visible=visible, cubes=cubes)


def _stream(rec: esec.Recording) -> esec.Chain:
    builder = esec.ChainBuilder(rec.objects, rec.fps, rec.up)
    for f in range(rec.n_frames):
        cubes = None if rec.cubes is None else rec.cubes[f]
        builder.push(esec.Frame(float(rec.times[f]), rec.boxes[f], rec.visible[f], cubes))
    return builder.finish()


def _held_frames(rec: esec.Recording, obj: str) -> np.ndarray:
    chain = esec.chain_from_recording(rec)
    tool = chain.roles["1"]
    assert tool is not None
    rel = relations_from_recording(rec, esec.default_params())
    pair = pair_lookup(rec.n_objects)[rec.index("hand"), rec.index(tool)]
    return np.flatnonzero(rel.touch[:, pair] == Symbol.T)


@pytest.mark.parametrize("length", [1, 3])
@pytest.mark.parametrize("who", ["hand", "tool"])
def test_a_short_drop_out_of_an_oriented_cube_scene_changes_no_chain(
        lay: esec.Recording, length: int, who: str) -> None:
    whole = esec.chain_from_recording(lay)
    held = _held_frames(lay, "hand")
    assert held.size > 60
    obj = "hand" if who == "hand" else str(whole.roles["1"])
    # In the middle of the hold, while the hand carries the tool (it moves).
    at = int(held[held.size // 2])
    rec = _dropped(lay, obj, slice(at, at + length))
    assert esec.default_params().duration_frames(rec.fps) > length  # shorter than an event
    batch = esec.chain_from_recording(rec)
    assert batch.equals(whole) and batch.frames == whole.frames
    stream = _stream(rec)
    assert stream.equals(batch) and stream.frames == batch.frames


def test_a_long_drop_out_still_counts(lay: esec.Recording) -> None:
    # Not vacuous: an absence longer than the minimum duration is an event (an A).
    whole = esec.chain_from_recording(lay)
    held = _held_frames(lay, "hand")
    at = int(held[held.size // 2])
    rec = _dropped(lay, "hand", slice(at, at + 60))
    batch = esec.chain_from_recording(rec)
    assert not batch.equals(whole)
    assert np.any(batch.matrix == Symbol.A)
    assert _stream(rec).equals(batch)


def test_a_short_drop_out_of_a_point_cloud_changes_no_chain() -> None:
    rec = esec.simulate_action("put_on_top", 2, fps=30, points=True)
    assert rec.points
    whole = esec.chain_from_recording(rec)
    held = _held_frames(rec, "hand")
    at = int(held[held.size // 2])
    n = rec.index("hand")
    boxes, visible = rec.boxes.copy(), rec.visible.copy()
    boxes[at, n] = np.nan
    visible[at, n] = False
    points = {k: [None if (k == n and f == at) else c for f, c in enumerate(seq)]
              for k, seq in rec.points.items()}
    dropped = dataclasses.replace(rec, boxes=boxes, visible=visible, points=points)
    batch = esec.chain_from_recording(dropped)
    assert batch.equals(whole) and batch.frames == whole.frames
    builder = esec.ChainBuilder(dropped.objects, dropped.fps, dropped.up)
    for f in range(dropped.n_frames):
        frame_points = {k: seq[f] for k, seq in points.items()}
        builder.push(esec.Frame(float(dropped.times[f]), boxes[f], visible[f],
                                None if dropped.cubes is None else dropped.cubes[f],
                                frame_points))
    assert builder.finish().equals(batch)

"""One rule for absent objects and non-finite boxes on the batch path
(``recording_from_boxes``) and the streaming path (``ChainBuilder.push``,
``FramePredictor.push``): an object marked not visible (without ``visible``: a box of NaN
only) is absent in that frame, whatever its box holds; a visible object's box with NaN or
±inf in it is an error naming the frame, the object and the coordinate."""

from __future__ import annotations

import numpy as np
import pytest

import esec
from esec.errors import RecordingError
from esec.learn.samples import sample_from_recording
from esec.relations import relations_from_recording
from esec.roles import pair_lookup
from esec.symbols import Symbol

F, OBJ = 40, "cube01"


@pytest.fixture(scope="module")
def rec() -> esec.Recording:
    r = esec.simulate_action("put_on_top", 1, fps=30)
    assert r.visible[:, r.index(OBJ)].all()  # seen in every frame before we hide it
    return r


def _batch(rec: esec.Recording, boxes: np.ndarray, visible: np.ndarray | None) -> esec.Chain:
    roles = {o.role: o.id for o in rec.objects if o.role}
    r = esec.recording_from_boxes(list(rec.ids), boxes, visible, fps=rec.fps, up=rec.up,
                                  roles=roles, times=rec.times)
    return esec.chain_from_recording(r)


def _stream(rec: esec.Recording, boxes: np.ndarray, visible: np.ndarray) -> esec.Chain:
    builder = esec.ChainBuilder(rec.objects, rec.fps, rec.up)
    for f in range(rec.n_frames):
        builder.push(esec.Frame(float(rec.times[f]), boxes[f], visible[f]))
    return builder.finish()


def _hidden(rec: esec.Recording, frames: slice, obj: str = OBJ) -> tuple[np.ndarray, np.ndarray]:
    """The boxes with ``obj`` gone in ``frames`` as NaN rows, and the visibility saying so."""
    n = rec.index(obj)
    boxes = rec.boxes.copy()
    boxes[frames, n] = np.nan
    visible = rec.visible.copy()
    visible[frames, n] = False
    return boxes, visible


def test_an_absent_object_gives_the_same_chain_on_both_paths(rec: esec.Recording) -> None:
    # Hiding the carried cube for 30 frames of its hold changes the chain (an A).
    tool = esec.chain_from_recording(rec).roles["1"]
    assert tool is not None
    rel = relations_from_recording(rec, esec.default_params())
    touch = rel.touch[:, pair_lookup(rec.n_objects)[rec.index("hand"), rec.index(tool)]]
    held = np.flatnonzero(touch == Symbol.T)
    assert held.size > 60
    carried = slice(int(held[0]) + 15, int(held[0]) + 45)
    boxes, visible = _hidden(rec, carried, tool)
    by_nan_rows = _batch(rec, boxes, None)  # no visible: a box of NaN only is absent
    assert not by_nan_rows.equals(esec.chain_from_recording(rec))
    assert by_nan_rows.equals(_batch(rec, boxes, visible))
    assert by_nan_rows.equals(_stream(rec, boxes, visible))
    # An absent object's box is not read: any numbers there give the same chain.
    garbage = boxes.copy()
    garbage[carried, rec.index(tool)] = [np.inf, -1.0, np.nan, 5.0, 0.0, 1e300]
    assert by_nan_rows.equals(_batch(rec, garbage, visible))
    assert by_nan_rows.equals(_stream(rec, garbage, visible))


def _corrupt(rec: esec.Recording, k: int, value: float) -> np.ndarray:
    boxes = rec.boxes.copy()
    boxes[F, rec.index(OBJ), k] = value
    return boxes


def _what(message: str) -> str:
    return message.split("]: ", 1)[1]


@pytest.mark.parametrize(("k", "name", "value"), [
    (2, "zmin", np.nan), (3, "xmax", np.inf), (5, "zmax", -np.inf),
])
def test_a_non_finite_visible_box_is_one_error_on_both_paths(
        rec: esec.Recording, k: int, name: str, value: float) -> None:
    boxes = _corrupt(rec, k, value)
    n = rec.index(OBJ)
    messages = []
    # Batch: without visible (a box NaN in part is not "absent") and with it.
    for visible in (None, rec.visible):
        with pytest.raises(RecordingError) as batch:
            _batch(rec, boxes, visible)
        messages.append(str(batch.value))
        assert batch.value.path == f"boxes[{F}, {n}, {k}]"
    with pytest.raises(RecordingError) as stream:
        _stream(rec, boxes, rec.visible)
    messages.append(str(stream.value))
    assert stream.value.path == f"frame {F}: boxes[{n}, {k}]"
    # The live predictor reads frames through the same builder: the same error.
    params = esec.default_params()
    train = [sample_from_recording(esec.simulate_action(a, 2, fps=30), params)
             for a in ("push", "put_on_top")]
    method = esec.chain_method("esec", rule="thesis").fit(train)
    live = esec.FramePredictor(method, rec.objects, rec.fps, rec.up)
    with pytest.raises(RecordingError) as predictor:
        for f in range(F + 1):
            live.push(esec.Frame(float(rec.times[f]), boxes[f], rec.visible[f]))
    assert str(predictor.value) == str(stream.value)
    # One message on every path, naming the object, the frame and the coordinate.
    assert {_what(m) for m in messages} == {
        f"object '{OBJ}' in frame {F}, {name}: expected a finite number for a visible "
        f"object, got {value} (an object absent in this frame is marked not visible)"}


def test_an_object_missing_from_a_streamed_frame_is_an_error_not_an_absence(
        rec: esec.Recording) -> None:
    builder = esec.ChainBuilder(rec.objects, rec.fps, rec.up)
    keep = [i for i in range(rec.n_objects) if rec.ids[i] != OBJ]
    with pytest.raises(RecordingError, match=r"frame 0: expected boxes \(\d+, 6\)"):
        builder.push(esec.Frame(0.0, rec.boxes[0, keep], rec.visible[0, keep]))


def test_a_refused_frame_changes_nothing_and_the_stream_goes_on(rec: esec.Recording) -> None:
    # A live tracker that sends one broken frame can send it again, corrected: the chain
    # and the prediction are those of the recording without the broken frame.
    bad = _corrupt(rec, 2, np.nan)
    builder = esec.ChainBuilder(rec.objects, rec.fps, rec.up)
    params = esec.default_params()
    train = [sample_from_recording(esec.simulate_action(a, 2, fps=30), params)
             for a in ("push", "put_on_top")]
    method = esec.chain_method("esec", rule="thesis").fit(train)
    live = esec.FramePredictor(method, rec.objects, rec.fps, rec.up)
    for f in range(rec.n_frames):
        if f == F:
            broken = esec.Frame(float(rec.times[f]), bad[f], rec.visible[f])
            with pytest.raises(RecordingError):
                builder.push(broken)
            with pytest.raises(RecordingError):
                live.push(broken)
            assert live.frame == F - 1
        builder.push(rec.frame(f))
        live.push(rec.frame(f))
    assert builder.finish().equals(esec.chain_from_recording(rec))
    offline = method.predict_early(sample_from_recording(rec, params))
    online = live.finish()
    assert (online.label, online.decision_frame, online.decision_column) == (
        offline.label, offline.decision_frame, offline.decision_column)


@pytest.mark.parametrize("part", [slice(0, 1), slice(6, 10)])  # a centre x, the quaternion
def test_a_broken_cube_of_a_visible_object_is_one_error_on_both_paths(part: slice) -> None:
    # A tracker's NaN quaternion for a lost rigid body (newuser6): the stream ignored the
    # cube (NaN centre) or took it (NaN quaternion) and lost a column without a word.
    import dataclasses

    lay = esec.simulate_action("lay", 1, fps=30)
    assert lay.cubes is not None
    f = 20
    n = int(np.flatnonzero(~np.all(np.isnan(lay.cubes[f]), axis=-1) & lay.visible[f])[0])
    cubes = lay.cubes.copy()
    cubes[f, n, part] = np.nan
    with pytest.raises(RecordingError) as batch:
        dataclasses.replace(lay, cubes=cubes)
    assert batch.value.path == f"cubes[{f}, {n}]"
    assert f"object {lay.ids[n]!r}: " in str(batch.value)
    builder = esec.ChainBuilder(lay.objects, lay.fps, lay.up)
    with pytest.raises(RecordingError) as stream:
        for g in range(f + 1):
            builder.push(esec.Frame(float(lay.times[g]), lay.boxes[g], lay.visible[g],
                                    cubes[g]))
    assert stream.value.path == f"frame {f}: cubes[{n}]"
    assert f"object {lay.ids[n]!r}: " in str(stream.value)  # named as the box rule names it
    assert "unit quaternion" in str(stream.value) and "unit quaternion" in str(batch.value)
    # A row of NaN only is an object without a cube (its box is its geometry).
    cubes[f, n] = np.nan
    builder = esec.ChainBuilder(lay.objects, lay.fps, lay.up)
    builder.push(esec.Frame(float(lay.times[0]), lay.boxes[0], lay.visible[0], cubes[0]))


@pytest.mark.parametrize("fps", ["120", 0, float("nan"), True])
def test_a_stream_with_a_wrong_fps_is_a_parameter_error(rec: esec.Recording, fps: object) -> None:
    # A string from a config file gave a raw TypeError deep in the relations (newuser6).
    from esec.errors import ParameterError

    with pytest.raises(ParameterError, match="fps: expected a positive finite number"):
        esec.ChainBuilder(rec.objects, fps, rec.up)  # type: ignore[arg-type]
    esec.ChainBuilder(rec.objects, np.float32(30.0), rec.up)  # numpy numbers are numbers


def test_a_stream_takes_cubes_without_boxes_as_the_reader_does() -> None:
    # A VR engine gives cubes only (newuser8: NaN boxes with cubes were an error). The
    # stream takes the box around each cube, as the file reader does: the same chain.
    lay = esec.simulate_action("lay", 1, fps=30)
    assert lay.cubes is not None
    has = ~np.all(np.isnan(lay.cubes), axis=-1) & lay.visible
    assert has.any()
    boxes = np.where(has[..., None], np.nan, lay.boxes)
    builder = esec.ChainBuilder(lay.objects, lay.fps, lay.up)
    for f in range(lay.n_frames):
        builder.push(esec.Frame(float(lay.times[f]), boxes[f], lay.visible[f], lay.cubes[f]))
    streamed = builder.finish()
    batch = esec.chain_from_recording(lay)
    assert streamed.equals(batch) and streamed.frames == batch.frames
    # A visible object with neither a box nor a cube is still an error.
    bad = boxes[0].copy()
    box_only = int(np.flatnonzero(lay.visible[0] & ~has[0])[0])
    bad[box_only] = np.nan
    with pytest.raises(RecordingError, match="frame 0"):
        esec.ChainBuilder(lay.objects, lay.fps, lay.up).push(
            esec.Frame(float(lay.times[0]), bad, lay.visible[0], lay.cubes[0]))

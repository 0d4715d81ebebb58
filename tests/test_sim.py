"""The VR cube-scene simulator (issue 4; thesis ch. 5): determinism, the format, physics,
and the touch events of each action, checked with geometry written out in the tests."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from esec.cli import main
from esec.errors import EsecError, ParameterError
from esec.recording import read_dataset, read_recording, recording_to_json
from esec.sim import (
    ACTIONS,
    Scene,
    SceneSpec,
    points_from_npz,
    points_to_npz,
    recording_from_scene,
    scene_for,
    simulate_action,
    simulate_dataset,
)
from esec.sim.motion import loop_offsets, minimum_jerk, quat_about_axis, rotate
from esec.sim.noise import noise_model

TOL = 0.005  # the contact tolerance of the method (Params.contact_tolerance)

Floats = npt.NDArray[np.float64]


# ------------------------------------------------------------------ reference geometry


def gap(a: Floats, b: Floats) -> Floats:
    """Euclidean gap of boxes (..., 6), written out independently of esec.geometry."""
    sep = np.maximum(0.0, np.maximum(b[..., :3] - a[..., 3:], a[..., :3] - b[..., 3:]))
    out: Floats = np.sqrt(np.sum(sep * sep, axis=-1))
    return out


def overlap_volume(a: Floats, b: Floats) -> Floats:
    ext = np.minimum(a[..., 3:], b[..., 3:]) - np.maximum(a[..., :3], b[..., :3])
    out: Floats = np.prod(np.clip(ext, 0.0, None), axis=-1)
    return out


def scene_boxes(scene: Scene) -> Floats:
    return scene.boxes()


def roles(scene: Scene) -> dict[str, int]:
    """H, G, 1 (tool), 2 (target), 3 (the larger piece) as object indices."""
    out = {"H": scene.index("hand"), "G": scene.index("ground"), "1": scene.index("tool")}
    casts = [o.cast for o in scene.objects]
    if "target" in casts:
        out["2"] = scene.index("target")
    pieces = [i for i, c in enumerate(casts) if c == "piece"]
    if pieces:
        vol = [float(np.prod(scene.sizes[i])) for i in pieces]
        out["3"] = pieces[int(np.argmax(vol))]
    return out


PAIRS = (("H", "1"), ("1", "G"), ("1", "2"), ("2", "G"), ("1", "3"), ("3", "G"))


def touch_events(scene: Scene) -> list[frozenset[str]]:
    """The order of touch changes of the fundamental pairs: per frame with a change, the
    set of ``"H1+"``/``"1G-"`` ... events (touch = both visible and gap <= 5 mm)."""
    r = roles(scene)
    boxes = scene_boxes(scene)
    vis = scene.visible
    series = {}
    for a, b in PAIRS:
        if a in r and b in r:
            i, j = r[a], r[b]
            t = vis[:, i] & vis[:, j] & (gap(boxes[:, i], boxes[:, j]) <= TOL)
            series[a + b] = t
    events: list[frozenset[str]] = []
    for f in range(1, scene.times.shape[0]):
        ev = {k + ("+" if t[f] else "-") for k, t in series.items() if t[f] != t[f - 1]}
        if ev:
            events.append(frozenset(ev))
    return events


E = frozenset
EXPECTED: dict[str, list[frozenset[str]]] = {
    # Read off the touch rows of thesis Fig. 5.19-5.28 and the ch. 5 descriptions.
    "chop": [
        E({"H1+"}),
        E({"1G-"}),
        E({"12+"}),
        E({"1G+"}),
        E({"1G-"}),
        E({"12-", "2G-", "13+", "3G+"}),
        E({"13-"}),
        E({"1G+"}),
        E({"H1-"}),
    ],
    "cut": [
        E({"H1+"}),
        E({"1G-"}),
        E({"12+"}),
        E({"12-", "2G-", "13+", "3G+"}),
        E({"13-"}),
        E({"1G+"}),
        E({"H1-"}),
    ],
    "hide": [E({"H1+"}), E({"1G-"}), E({"12+"}), E({"1G+", "12-", "2G-"}), E({"H1-"})],
    "uncover": [E({"H1+"}), E({"1G-", "12+", "2G+"}), E({"12-"}), E({"1G+"}), E({"H1-"})],
    "put_on_top": [E({"H1+"}), E({"1G-"}), E({"12+"}), E({"H1-"})],
    "take_down": [E({"H1+"}), E({"12-"}), E({"1G+"}), E({"H1-"})],
    "lay": [E({"H1+"}), E({"H1-"})],
    "push": [E({"H1+"}), E({"H1-"})],
    "shake": [E({"H1+"}), E({"1G-"}), E({"1G+"}), E({"H1-"})],
    "stir": [E({"H1+"}), E({"1G-"}), E({"12+"}), E({"12-"}), E({"1G+"}), E({"H1-"})],
}


@pytest.mark.parametrize("action", ACTIONS)
@pytest.mark.parametrize("index", [0, 1, 2])
def test_touch_event_sequence(action: str, index: int) -> None:
    scene = scene_for(action, seed=11, index=index)
    assert touch_events(scene) == EXPECTED[action]


@pytest.mark.parametrize("action", ACTIONS)
def test_initial_touch_state(action: str) -> None:
    scene = scene_for(action, seed=5)
    r = roles(scene)
    boxes = scene_boxes(scene)
    hand, ground, tool = r["H"], r["G"], r["1"]
    # Everything but the hand rests on the table or on another cube at the start.
    for i, o in enumerate(scene.objects):
        if i in (hand, ground) or not scene.visible[0, i]:
            continue
        z0 = boxes[0, i, 2]
        tops = [boxes[0, j, 5] for j in range(len(scene.objects)) if j != i and scene.visible[0, j]]
        assert any(abs(z0 - t) < 1e-9 for t in tops), o
    # The tool stands on the table, except in take down (on the target).
    on_table = gap(boxes[0, tool], boxes[0, ground]) <= TOL
    assert bool(on_table) == (action != "take_down")


# ------------------------------------------------------------------ physics


@pytest.mark.parametrize("action", ACTIONS)
def test_no_interpenetration_outside_allowed_pairs(action: str) -> None:
    for index in range(2):
        scene = scene_for(action, seed=3, index=index)
        boxes = scene_boxes(scene)
        ids = scene.ids
        n = len(ids)
        for i in range(n):
            for j in range(i + 1, n):
                if scene.oriented[i] or scene.oriented[j]:
                    continue  # checked exactly in test_lay_keeps_contact_without_overlap
                if frozenset((ids[i], ids[j])) in scene.overlaps:
                    continue
                both = scene.visible[:, i] & scene.visible[:, j]
                vol = overlap_volume(boxes[both, i], boxes[both, j])
                assert np.all(vol <= 1e-12), (action, ids[i], ids[j], float(vol.max()))


@pytest.mark.parametrize("action", ["chop", "cut", "stir", "hide", "uncover"])
def test_allowed_overlaps_happen(action: str) -> None:
    scene = scene_for(action, seed=2)
    boxes = scene_boxes(scene)
    (pair,) = scene.overlaps
    i, j = (scene.ids.index(k) for k in pair)
    both = scene.visible[:, i] & scene.visible[:, j]
    assert np.max(overlap_volume(boxes[both, i], boxes[both, j])) > 1e-7


def corners(centre: Floats, size: Floats, quat: Floats) -> Floats:
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    return centre + rotate(quat, signs * size / 2)


@pytest.mark.parametrize("index", range(4))
def test_lay_keeps_contact_without_overlap(index: int) -> None:
    scene = scene_for("lay", seed=7, index=index)
    r = roles(scene)
    tool, hand = r["1"], r["H"]
    q = scene.quats[:, tool]
    # The cube ends turned by 90 degrees about a horizontal axis ...
    w = abs(q[-1, 0])
    assert w == pytest.approx(np.cos(np.pi / 4), abs=1e-9)
    assert abs(q[-1, 3]) < 1e-12
    for f in range(scene.times.shape[0]):
        c = corners(scene.centres[f, tool], scene.sizes[tool], q[f])
        # ... keeping an edge on the table (lowest corner at z = 0) all the time,
        assert c[:, 2].min() == pytest.approx(0.0, abs=1e-9)
        # and no corner of the hand is inside it (the hand pushes on a face).
        inv = np.array([q[f, 0], -q[f, 1], -q[f, 2], -q[f, 3]])
        hc = corners(scene.centres[f, hand], scene.sizes[hand], np.array([1.0, 0, 0, 0]))
        local = rotate(inv, hc - scene.centres[f, tool])
        inside = np.all(np.abs(local) < scene.sizes[tool] / 2 - 1e-7, axis=1)
        assert not inside.any()


@pytest.mark.parametrize("action", ["put_on_top", "take_down", "shake", "stir"])
def test_carried_object_moves_rigidly_with_hand(action: str) -> None:
    scene = scene_for(action, seed=4)
    r = roles(scene)
    boxes = scene_boxes(scene)
    hand, tool = r["H"], r["1"]
    # The grasp is flush (zero gap) from the end of the approach to the release ...
    frames = np.flatnonzero(gap(boxes[:, hand], boxes[:, tool]) < 1e-9)
    assert np.all(np.diff(frames) == 1)
    # ... and the tool, carried a long way meanwhile, keeps its place relative to the hand.
    assert np.ptp(scene.centres[frames, tool], axis=0).max() > 0.1
    rel = scene.centres[frames, tool] - scene.centres[frames, hand]
    assert np.ptp(rel, axis=0).max() < 1e-9


def test_put_object_rests_exactly_on_top() -> None:
    for index in range(3):
        scene = scene_for("put_on_top", seed=9, index=index)
        r = roles(scene)
        boxes = scene_boxes(scene)
        assert boxes[-1, r["1"], 2] == pytest.approx(boxes[-1, r["2"], 5], abs=1e-12)


@given(st.sampled_from(ACTIONS), st.integers(0, 10_000))
@settings(max_examples=25, deadline=None)
def test_scene_invariants(action: str, seed: int) -> None:
    scene = scene_for(action, seed=seed)
    r = roles(scene)
    boxes = scene_boxes(scene)
    hand, ground = r["H"], r["G"]
    centre = (boxes[:, :, :3] + boxes[:, :, 3:]) / 2
    dist = np.linalg.norm(centre[:, hand] - centre[:, ground], axis=-1)
    # The hand starts and ends beyond the 1 m neighbourhood of the table (or gone).
    assert dist[0] > 1.0
    assert dist[-1] > 1.0 or not scene.visible[-1, hand]
    # It starts low over the table (H,G Ab, a nearly constant gap on the way in) and the
    # action's cubes stand near the table's centre (SceneSpec.area, spec-notes "Simulator").
    lo, hi = SceneSpec().start_height
    assert lo - 1e-6 <= centre[0, hand, 2] <= hi + 1e-6
    assert np.all(boxes[0, hand, :2] > boxes[0, ground, :2])
    assert np.all(boxes[0, hand, 3:5] < boxes[0, ground, 3:5])
    tool = scene.index("tool")
    a_lo, a_hi = SceneSpec().area
    assert a_lo - 0.11 <= float(np.hypot(*scene.centres[0, tool, :2])) <= a_hi + 0.11
    # It never touches the table, and only the tool among the cubes.
    seen = scene.visible[:, hand]
    assert np.all(gap(boxes[seen, hand], boxes[seen, ground]) > TOL)
    for i, o in enumerate(scene.objects):
        if o.cast in ("distractor", "target", "piece"):
            both = seen & scene.visible[:, i]
            assert np.all(gap(boxes[both, hand], boxes[both, i]) > TOL), o
    # The table's top is z = 0; durations are those of a human action.
    assert boxes[0, ground, 5] == 0.0
    assert 4.0 <= scene.times[-1] <= 12.5
    # Distractors never move.
    for i, o in enumerate(scene.objects):
        if o.cast == "distractor":
            assert np.ptp(scene.centres[:, i], axis=0).max() == 0.0


def test_actions_have_several_distractors_and_neutral_ids() -> None:
    for action in ACTIONS:
        scene = scene_for(action, seed=1)
        casts = [o.cast for o in scene.objects]
        assert casts.count("distractor") >= 3
        assert scene.objects[0].id == "hand" and scene.objects[0].color == "#ff0000"
        cubes = [o.id for o in scene.objects if o.cast not in ("hand", "ground")]
        assert all(c.startswith("cube") for c in cubes)
        assert all(o.color != "#ff0000" for o in scene.objects[1:])


# ------------------------------------------------------------------ determinism, format


def test_same_seed_same_bytes_other_seed_differs(tmp_path: Path) -> None:
    a = simulate_dataset(tmp_path / "a", 1, seed=4, actions=["chop", "lay"], show_progress=False)
    b = simulate_dataset(tmp_path / "b", 1, seed=4, actions=["chop", "lay"], show_progress=False)
    c = simulate_dataset(tmp_path / "c", 1, seed=5, actions=["chop", "lay"], show_progress=False)
    assert [p.relative_to(tmp_path / "a") for p in a] == [p.relative_to(tmp_path / "b") for p in b]
    for pa, pb, pc in zip(a, b, c, strict=True):
        assert pa.read_bytes() == pb.read_bytes()
        assert pa.read_bytes() != pc.read_bytes()


def test_noise_is_deterministic_and_keeps_the_scene() -> None:
    a = simulate_action("shake", seed=2, noise="high")
    b = simulate_action("shake", seed=2, noise="high")
    clean = simulate_action("shake", seed=2)
    assert json.dumps(recording_to_json(a)) == json.dumps(recording_to_json(b))
    both = a.visible & clean.visible
    diff = np.abs(a.boxes[both] - clean.boxes[both])
    assert 0 < float(np.median(diff)) < 0.01
    assert (~a.visible).sum() > (~clean.visible).sum()  # dropped object-frames


def test_flicker_adds_contact_changes_near_grasps() -> None:
    clean = scene_for("push", seed=3)
    model = noise_model("high").__class__(flicker=1.0, flicker_frames=4)
    rec = recording_from_scene(clean, model, np.random.default_rng(0))
    hand, tool = roles(clean)["H"], roles(clean)["1"]
    t_noisy = gap(rec.boxes[:, hand], rec.boxes[:, tool]) <= TOL
    t_clean = gap(clean.boxes()[:, hand], clean.boxes()[:, tool]) <= TOL
    changed = np.flatnonzero(t_noisy != t_clean)
    assert changed.size > 0
    grasps = np.array([f for f, _ in clean.grasps])
    assert np.all(np.min(np.abs(changed[:, None] - grasps[None, :]), axis=1) <= 4)


@pytest.mark.parametrize("noise", ["none", "low", "high"])
def test_written_files_are_valid_recordings(tmp_path: Path, noise: str) -> None:
    paths = simulate_dataset(tmp_path, 1, seed=1, noise=noise, show_progress=False)
    assert len(paths) == len(ACTIONS)
    recs = read_dataset(tmp_path)
    assert sorted(r.label or "" for r in recs) == sorted(ACTIONS)
    for p in paths:
        rec = read_recording(p)
        assert rec.label == p.parent.name
        assert rec.up == "+z" and rec.units == "m"
        assert rec.objects[0].role == "hand" and rec.objects[1].role == "ground"
        doc = json.loads(p.read_text())
        assert doc["format"] == "esec.recording/1"
    lay = json.loads((tmp_path / "lay" / "lay_000.json").read_text())
    kinds = {k for fr in lay["frames"] for g in fr["objects"].values() for k in g}
    assert kinds == {"box", "cube"}


def test_fragments_name_their_parent() -> None:
    for action in ("chop", "cut"):
        rec = simulate_action(action, seed=6)
        pieces = [o for o in rec.objects if o.parent is not None]
        assert len(pieces) == 2
        parent = rec.index(pieces[0].parent or "")
        kids = [rec.index(p.id) for p in pieces]
        # The parent disappears exactly when its fragments appear.
        first = int(np.flatnonzero(rec.visible[:, kids[0]])[0])
        assert not rec.visible[first:, parent].any()
        assert rec.visible[:first, parent].all()
        assert rec.visible[first:, kids].all()


def test_hidden_target_is_absent_exactly_while_covered() -> None:
    scene = scene_for("hide", seed=8)
    r = roles(scene)
    boxes = scene_boxes(scene)
    on_ground = gap(boxes[:, r["1"]], boxes[:, r["G"]]) <= TOL
    lifted_before = np.flatnonzero(~on_ground)[0]
    covered = on_ground & (np.arange(on_ground.size) > lifted_before)
    assert np.array_equal(~scene.visible[:, r["2"]], covered)
    scene = scene_for("uncover", seed=8)
    r = roles(scene)
    boxes = scene_boxes(scene)
    assert not scene.visible[0, r["2"]] and scene.visible[-1, r["2"]]


def test_points_api_and_npz_round_trip(tmp_path: Path) -> None:
    rec = simulate_action("push", seed=1, points=True, noise="low")
    assert rec.points is not None
    ground = rec.ground_index
    assert ground is not None and ground not in rec.points
    for i, seq in rec.points.items():
        for f, cloud in enumerate(seq):
            assert (cloud is not None) == bool(rec.visible[f, i])
    path = tmp_path / "push.npz"
    points_to_npz(rec, path)
    back = points_from_npz(path)
    assert sorted(back) == sorted(rec.points)
    i = rec.hand_index or 0
    f = int(np.flatnonzero(rec.visible[:, i])[0])
    c0, c1 = rec.points[i][f], back[i][f]
    assert c0 is not None and c1 is not None
    np.testing.assert_allclose(c1, c0, atol=1e-6)


def test_clean_points_lie_on_faces_towards_the_camera() -> None:
    scene = scene_for("shake", seed=1)
    rec = recording_from_scene(scene, "none", np.random.default_rng(0), points=True)
    assert rec.points is not None
    hand = scene.index("hand")
    f = 0
    cloud = rec.points[hand][f]
    assert cloud is not None
    lo = scene.centres[f, hand] - scene.sizes[hand] / 2
    hi = scene.centres[f, hand] + scene.sizes[hand] / 2
    assert np.all(cloud >= lo - 1e-9) and np.all(cloud <= hi + 1e-9)
    # The bottom face (away from a camera above the table) is not sampled.
    interior = np.all((cloud[:, :2] > lo[:2] + 1e-6) & (cloud[:, :2] < hi[:2] - 1e-6), axis=1)
    assert not np.any((np.abs(cloud[:, 2] - lo[2]) < 1e-9) & interior)
    assert np.any((np.abs(cloud[:, 2] - hi[2]) < 1e-9) & interior)  # the top face is


# ------------------------------------------------------------------ motion primitives


def test_minimum_jerk_profile() -> None:
    t = np.linspace(0, 1, 101)
    s = minimum_jerk(t)
    assert s[0] == 0 and s[-1] == 1 and np.all(np.diff(s) >= 0)
    v = np.gradient(s, t)
    assert abs(v[0]) < 1e-3 and abs(v[-1]) < 1e-3
    assert v.max() == pytest.approx(1.875, abs=1e-3)  # the known peak of 15/8


def test_loop_returns_and_keeps_moving() -> None:
    tau = np.linspace(0, 1, 301)
    u, v = np.array([0.04, 0, 0]), np.array([0, 0, 0.02])
    off = loop_offsets(tau, 3, u, v)
    assert np.allclose(off[0], 0) and np.allclose(off[-1], 0, atol=1e-12)
    assert off[:, 2].min() >= -1e-12  # a shake never goes below its start


def test_quaternion_rotation() -> None:
    q = quat_about_axis([0, 1, 0], np.pi / 2)
    np.testing.assert_allclose(rotate(q[0], [0, 0, 1.0]), [1, 0, 0], atol=1e-12)


# ------------------------------------------------------------------ options and errors


def test_scene_options() -> None:
    rec = simulate_action("shake", seed=1, fps=60)
    assert rec.fps == 60 and np.allclose(np.diff(rec.times), 1 / 60)
    long_shake = scene_for("shake", seed=1, spec=SceneSpec(shakes=(6, 6)))
    short_shake = scene_for("shake", seed=1, spec=SceneSpec(shakes=(1, 1)))
    assert long_shake.times[-1] > short_shake.times[-1] + 1.0
    with pytest.raises(ParameterError, match="unknown scene option 'shakez'"):
        simulate_action("shake", seed=1, shakez=(1, 2))
    with pytest.raises(ParameterError, match="pause"):
        SceneSpec(pause=(1.0, 0.5))
    with pytest.raises(ParameterError, match="far_distance"):
        SceneSpec(far_distance=(0.5, 0.8))
    with pytest.raises(ParameterError, match="area"):
        SceneSpec(area=(0.4, 0.2))
    with pytest.raises(ParameterError, match="unknown action 'jump'"):
        simulate_action("jump")
    with pytest.raises(ParameterError, match="seed"):
        simulate_action("push", seed=-1)
    with pytest.raises(ParameterError, match="noise"):
        simulate_action("push", noise="medium")


def test_cli_writes_data_set_quietly(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "ds"
    code = main(
        [
            "simulate",
            "--out",
            str(out),
            "--per-class",
            "1",
            "--seed",
            "2",
            "--actions",
            "push,lay",
            "--noise",
            "low",
        ]
    )
    assert code == 0
    captured = capsys.readouterr()
    assert captured.err == ""  # no progress in a pipe
    assert sorted(p.name for p in out.iterdir()) == ["lay", "push"]
    assert (out / "push" / "push_000.json").is_file()


def test_cli_points_sidecar(tmp_path: Path) -> None:
    out = tmp_path / "ds"
    assert (
        main(["simulate", "--out", str(out), "--per-class", "1", "--actions", "push", "--points"])
        == 0
    )
    assert (out / "push" / "push_000.npz").is_file()


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--actions", "push,jump"], "unknown action 'jump'"),
        (["--per-class", "0"], "--per-class"),
        (["--seed", "-3"], "--seed"),
        (["--noise", "medium"], "'medium' is not one of"),
        (["--fps", "1"], "fps"),
    ],
)
def test_cli_errors_are_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], needle: str
) -> None:
    out = tmp_path / "ds"
    code = main(["simulate", "--out", str(out), *argv])
    assert code == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1
    assert not out.exists() or not any(out.rglob("*.json"))


def test_cli_out_is_a_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["simulate", "--out", str(f), "--per-class", "1"]) == 2
    assert "expected a folder" in capsys.readouterr().err


def test_errors_are_esec_errors() -> None:
    assert issubclass(ParameterError, EsecError)

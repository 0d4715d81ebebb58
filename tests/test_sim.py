"""The simulator (thesis ch. 5 scenes from physics): independence from the extractor,
determinism, the recording format, physical motion, what each action does to its
objects, styles, trackers and the command, checked with geometry written out here."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pytest

import esec.sim
from esec.cli import main
from esec.errors import EsecError, ParameterError
from esec.recording import read_dataset, read_recording
from esec.sim import (
    ACTIONS,
    FPS_CHOICES,
    STYLES,
    Cast,
    Scene,
    points_from_npz,
    points_to_npz,
    recording_from_scene,
    scene_for,
    simulate_action,
    simulate_dataset,
)
from esec.sim.motion import loop_offsets, minimum_jerk, quat_about_axis, rotate
from esec.sim.trackers import TrackerModel

Floats = npt.NDArray[np.float64]

#: The extractor and the learners: the simulator must not know them.
FORBIDDEN = (
    "params",
    "relations",
    "chain",
    "roles",
    "learn",
    "similarity",
    "baselines",
    "grammar",
    "denoise",
    "episodes",
    "library",
    "consistency",
)


# ------------------------------------------------------------------ reference geometry


def gap(a: Floats, b: Floats) -> Floats:
    """Euclidean gap of boxes (..., 6), written out independently of esec.geometry."""
    sep = np.maximum(0.0, np.maximum(b[..., :3] - a[..., 3:], a[..., :3] - b[..., 3:]))
    out: Floats = np.sqrt(np.sum(sep * sep, axis=-1))
    return out


def cast_index(scene: Scene, cast: Cast) -> list[int]:
    return [i for i, o in enumerate(scene.objects) if o.cast == cast]


# ------------------------------------------------------------------ independence


def test_importing_the_simulator_loads_nothing_of_the_extractor() -> None:
    """Run in a fresh interpreter with the package facade bypassed, so that what is
    loaded is what ``esec.sim`` itself pulls in."""
    code = (
        "import importlib.util, sys, types\n"
        "spec = importlib.util.find_spec('esec')\n"
        "pkg = types.ModuleType('esec'); pkg.__path__ = list(spec.submodule_search_locations)\n"
        "sys.modules['esec'] = pkg\n"
        "import esec.sim, esec.sim.trackers, esec.sim.style\n"
        "print(' '.join(sorted(m for m in sys.modules if m.startswith('esec.'))))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    loaded = out.stdout.split()
    assert "esec.sim.primitives" in loaded  # the check sees the simulator's own modules
    bad = [m for m in loaded if m.split(".")[1] in FORBIDDEN]
    assert bad == []


def test_no_module_of_the_simulator_imports_the_extractor() -> None:
    root = Path(esec.sim.__file__).parent
    files = sorted(root.rglob("*.py"))
    assert len(files) >= 10
    for path in files:
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            names: list[str] = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            for name in names:
                parts = name.split(".")
                if parts[0] == "esec" and len(parts) > 1:
                    assert parts[1] not in FORBIDDEN, (path.name, name)
        assert "Params" not in path.read_text(), path.name


# ------------------------------------------------------------------ determinism, format


def test_same_seed_style_noise_tracker_give_the_same_bytes(tmp_path: Path) -> None:
    kw = {"actions": ["chop", "lay"], "show_progress": False, "style": "b", "tracker": "rgbd"}
    a = simulate_dataset(tmp_path / "a", 1, seed=4, noise="low", **kw)  # type: ignore[arg-type]
    b = simulate_dataset(tmp_path / "b", 1, seed=4, noise="low", **kw)  # type: ignore[arg-type]
    c = simulate_dataset(tmp_path / "c", 1, seed=5, noise="low", **kw)  # type: ignore[arg-type]
    kw["style"] = "a"
    d = simulate_dataset(tmp_path / "d", 1, seed=4, noise="low", **kw)  # type: ignore[arg-type]
    for pa, pb, pc, pd in zip(a, b, c, d, strict=True):
        assert pa.read_bytes() == pb.read_bytes()
        assert pa.read_bytes() != pc.read_bytes()
        assert pa.read_bytes() != pd.read_bytes()


@pytest.mark.parametrize("tracker", ["vr", "mocap", "rgbd"])
def test_written_files_are_valid_recordings(tmp_path: Path, tracker: str) -> None:
    fps = None if tracker == "vr" else 15.0  # small files for the other two
    paths = simulate_dataset(tmp_path, 1, seed=1, tracker=tracker, fps=fps, show_progress=False)
    assert len(paths) == len(ACTIONS)
    assert sorted(r.label or "" for r in read_dataset(tmp_path)) == sorted(ACTIONS)
    for p in paths:
        rec = read_recording(p)
        doc = json.loads(p.read_text())
        assert doc["format"] == "esec.recording/1" and doc["units"] == "m"
        assert doc["up"] in ("+z", "+y", "-y") and doc["fps"] in FPS_CHOICES
        assert rec.label == p.parent.name
        assert rec.objects[0].role == "hand" and rec.objects[1].role == "ground"
    lay = json.loads((tmp_path / "lay" / "lay_000.json").read_text())
    kinds = {k for fr in lay["frames"] for g in fr["objects"].values() for k in g}
    assert kinds == {"box", "cube"}


def test_up_axis_turns_the_world() -> None:
    """Written with up +y, the table's thin side is along y and the hand starts above it."""
    rec = simulate_action("push", seed=3, up="+y")
    scene = scene_for("push", seed=3, up="+y")
    assert rec.up == "+y"
    table = rec.boxes[0, 1]
    assert int(np.argmin(table[3:] - table[:3])) == 1
    hand = rec.boxes[0, 0]
    assert hand[1] > table[4]
    # The same scene in +z has the same heights along z.
    flat = recording_from_scene(scene_for("push", seed=3, up="+z"))
    np.testing.assert_allclose(flat.boxes[0, 0, 2], rec.boxes[0, 0, 1], atol=1e-6)
    assert scene.up == "+y"


# ------------------------------------------------------------------ physics


@pytest.mark.parametrize("action", ACTIONS)
def test_motion_is_physical(action: str) -> None:
    """Speeds stay human (below 3 m/s), nothing sinks into the table, and an object moves
    only while the hand touches it (fragments appear where their parent was)."""
    for style in ("a", "b"):
        scene = scene_for(action, seed=2, style=style, fps=60)
        boxes = scene.boxes()
        hand = scene.index(Cast.HAND)
        step = np.linalg.norm(np.diff(scene.centres, axis=0), axis=-1) * scene.fps
        assert float(np.max(step[:, hand])) < 3.0
        ground = scene.index(Cast.GROUND)
        others = [i for i in range(len(scene.objects)) if i != ground]
        bottoms = boxes[:, others, 2]
        assert np.nanmin(bottoms) >= scene.table_top - 1e-6
        held = scene.held()
        moved = step > 1e-9
        touched = held[1:] | held[:-1]
        for i in others:
            if i == hand:
                continue
            assert not np.any(moved[:, i] & ~touched[:, i]), (action, style, i)
            if scene.oriented[i]:
                continue  # a tipping block's axis-aligned box is not its shape
            # The hand presses at most a few millimetres into what it grips, never through.
            both = scene.visible[:, i] & scene.visible[:, hand]
            a, o = boxes[both, hand], boxes[both, i]
            depth = np.min(np.minimum(a[:, 3:], o[:, 3:]) - np.maximum(a[:, :3], o[:, :3]), axis=1)
            assert float(np.max(depth, initial=0.0)) <= 0.0025, (action, style, i)


@pytest.mark.parametrize("action", ACTIONS)
def test_hand_keeps_clear_of_what_it_does_not_touch(action: str) -> None:
    scene = scene_for(action, seed=3)
    boxes = scene.boxes()
    hand = scene.index(Cast.HAND)
    never = [
        i
        for i in range(len(scene.objects))
        if i != hand and not any(h.obj == i for h in scene.holds)
    ]
    both = scene.visible[:, [hand]] & scene.visible[:, never]
    g = gap(boxes[:, [hand]], boxes[:, never])
    assert np.all(g[both] > 0.01)


def _rests_on(lower: Floats, upper: Floats) -> bool:
    """``upper`` sits on ``lower``: its bottom on ``lower``'s top, footprints overlapping."""
    touching = abs(upper[2] - lower[5]) < 1e-6
    over = np.all(upper[:2] < lower[3:5]) and np.all(lower[:2] < upper[3:5])
    return bool(touching and over)


def test_put_on_top_and_take_down_move_a_cube_onto_and_off_a_cube() -> None:
    for k in range(3):
        s = scene_for("put_on_top", seed=1, index=k)
        b = s.boxes()
        tool, target = s.index(Cast.TOOL), s.index(Cast.TARGET)
        assert abs(b[0, tool, 2] - s.table_top) < 1e-6
        assert _rests_on(b[-1, target], b[-1, tool])
        s = scene_for("take_down", seed=1, index=k)
        b = s.boxes()
        tool, target = s.index(Cast.TOOL), s.index(Cast.TARGET)
        assert _rests_on(b[0, target], b[0, tool])
        assert abs(b[-1, tool, 2] - s.table_top) < 1e-6 and gap(b[-1, tool], b[-1, target]) > 0


def test_hide_and_uncover_take_the_target_out_of_and_into_sight() -> None:
    for k in range(3):
        s = scene_for("hide", seed=2, index=k)
        target = s.index(Cast.TARGET)
        assert s.visible[0, target] and not s.visible[-1, target]
        s = scene_for("uncover", seed=2, index=k)
        target = s.index(Cast.TARGET)
        assert not s.visible[0, target] and s.visible[-1, target]


@pytest.mark.parametrize("action", ["chop", "cut"])
def test_the_target_falls_apart_in_two_pieces_at_the_knife(action: str) -> None:
    s = scene_for(action, seed=6)
    target = s.index(Cast.TARGET)
    pieces = cast_index(s, Cast.PIECE)
    assert len(pieces) == 2
    assert all(s.objects[p].parent == s.objects[target].id for p in pieces)
    first = int(np.flatnonzero(s.visible[:, pieces[0]])[0])
    assert s.visible[:first, target].all() and not s.visible[first:, target].any()
    b = s.boxes()
    whole = b[first - 1, target]
    lo = np.minimum(b[first, pieces[0]], b[first, pieces[1]])[:3]
    hi = np.maximum(b[first, pieces[0]], b[first, pieces[1]])[3:]
    # The pieces cover the target (sizes are kept to 0.1 mm), one of them slid away by at
    # most 1.5 cm.
    assert np.all(lo <= whole[:3] + 1e-4) and np.all(hi >= whole[3:] - 1e-4)
    assert float(np.max(hi - lo - (whole[3:] - whole[:3]))) <= 0.0151
    # The knife rests on the pieces as they fall apart (it came back up to the top).
    knife = s.index(Cast.TOOL)
    assert float(np.min(gap(b[first, knife], b[first, pieces]))) <= 1e-12
    assert abs(b[first, knife, 2] - b[first - 1, target, 5]) <= 1e-9


def test_lay_turns_the_block_a_quarter_on_the_table() -> None:
    s = scene_for("lay", seed=4)
    tool = s.index(Cast.TOOL)
    assert s.oriented[tool]
    q = s.quats[-1, tool]
    assert abs(abs(q[0]) - np.sqrt(0.5)) < 1e-6
    b = s.boxes()
    assert np.allclose(b[:, tool, 2], s.table_top, atol=1e-6)


def _obb_gap(scene: Scene, i: int, j: int) -> Floats:
    """Gap of two objects' oriented boxes per frame (separating axes, esec.geometry)."""
    from esec.geometry import obb_gap

    n = scene.centres.shape[0]

    def cube(k: int) -> Floats:
        size = np.broadcast_to(scene.sizes[k], (n, 3))
        out: Floats = np.concatenate((scene.centres[:, k], size, scene.quats[:, k]), axis=1)
        return out

    out: Floats = obb_gap(cube(i), cube(j))
    return out


def test_the_hand_keeps_touching_the_block_it_lays_down() -> None:
    """All through the quarter turn the hand's pushing edge stays on the turning face: it
    neither loses the block half-way nor sinks into it (a hand riding the face's centre
    came up to 8 mm off it at 60 degrees)."""
    for style in ("a", "b"):
        for k in range(3):
            s = scene_for("lay", seed=4, index=k, style=style)
            hand, tool = s.index(Cast.HAND), s.index(Cast.TOOL)
            held = s.held()[:, tool]
            g = _obb_gap(s, hand, tool)[held]
            assert float(np.max(g)) <= 1e-6, (style, k)
            assert float(np.min(g)) >= -0.0025, (style, k)


@pytest.mark.parametrize("action", ACTIONS)
def test_the_hand_starts_above_the_table_away_from_the_blocks(action: str) -> None:
    """The first columns of every chapter-5 matrix: the hand is no neighbour of anything
    (O, Q), then Above the Ground and Stable in one column, so it starts above the table
    beyond arm's reach (more than 1 m) of the table's centre and of the blocks."""
    for style in ("a", "b"):
        s = scene_for(action, seed=8, style=style)
        hand, ground = s.index(Cast.HAND), s.index(Cast.GROUND)
        b = s.boxes()
        assert np.all(b[0, hand, :2] >= b[0, ground, :2])
        assert np.all(b[0, hand, 3:5] <= b[0, ground, 3:5]) and b[0, hand, 2] > b[0, ground, 5]
        used = [ground] + [
            i for i, o in enumerate(s.objects) if o.cast in (Cast.TOOL, Cast.TARGET)
        ]
        far = np.linalg.norm(s.centres[0, used] - s.centres[0, hand], axis=1)
        assert float(np.min(far)) > 1.0, (style, far)


@pytest.mark.parametrize("action", ACTIONS)
def test_the_hand_leaves_the_scene_at_the_end(action: str) -> None:
    """Thesis ch. 5: after the action the hand "untouches the object and leaves the
    scene": it is out of sight, or back at rest beyond arm's reach (more than 1 m) of the
    table's centre and of every object it used."""
    for style in ("a", "b"):
        s = scene_for(action, seed=8, style=style)
        hand = s.index(Cast.HAND)
        if not s.visible[-1, hand]:
            continue
        used = [
            i for i, o in enumerate(s.objects)
            if o.cast in (Cast.TOOL, Cast.TARGET, Cast.PIECE) and s.visible[-1, i]
        ]
        centre = s.centres[-1, s.index(Cast.GROUND)]
        ends = s.centres[-1, [*used, s.index(Cast.GROUND)]]
        far = np.linalg.norm(ends - s.centres[-1, hand], axis=1)
        assert float(np.min(far)) > 1.0, (style, far)
        assert float(np.linalg.norm((s.centres[-1, hand] - centre)[:2])) > 1.0


@pytest.mark.parametrize("action", ["chop", "cut"])
def test_the_knife_touches_the_table_once_in_chop_never_in_cut(action: str) -> None:
    """Thesis ch. 5: chop strikes through the target to the table, cut does not; once the
    target is divided the knife leaves the pieces and is put down beside them. So the
    knife meets the table where it lay, (chop) at the strike, and where it is put down."""
    for style in ("a", "b"):
        for k in range(2):
            s = scene_for(action, seed=10, index=k, style=style)
            g = _obb_gap(s, s.index(Cast.TOOL), s.index(Cast.GROUND)) <= 1e-6
            runs = int(np.count_nonzero(np.diff(g.astype(np.int8)) == 1)) + int(g[0])
            assert runs == (3 if action == "chop" else 2), (style, k, runs)


def test_the_cut_blade_moves_from_its_first_touch_to_the_split_the_chop_blade_rests() -> None:
    """Fig. 5.20: the cut's blade starts moving on the target's surface and is Fixed-moving
    together with it until the target is divided; Fig. 5.19: the chop's blade rests on the
    target before it strikes. So over the cut's whole contact before the split the blade
    never stays within 1 mm for 0.3 s, while the chop's does, before its strike."""
    for style in ("a", "b"):
        for k in range(3):
            for action in ("cut", "chop"):
                s = scene_for(action, seed=3, index=k, style=style)
                knife, target = s.index(Cast.TOOL), s.index(Cast.TARGET)
                b = s.boxes()
                split = int(np.flatnonzero(~s.visible[:, target])[0])
                touching = np.flatnonzero(gap(b[:split, knife], b[:split, target]) <= 1e-9)
                first = int(touching[0])
                centre = 0.5 * (b[first:split, knife, :3] + b[first:split, knife, 3:])
                n = max(2, round(0.3 * s.fps))
                still = [
                    float(np.max(np.linalg.norm(centre[i:i + n] - centre[i], axis=1))) <= 1e-3
                    for i in range(centre.shape[0] - n)
                ]
                if action == "cut":
                    assert not any(still), (style, k)
                    # Moving at the first touch: it came down stroking.
                    assert float(np.linalg.norm(centre[1] - centre[0])) * s.fps > 0.01
                else:
                    assert still[0], (style, k)


def test_the_chop_blade_stalls_only_briefly_inside_the_target_in_every_style() -> None:
    """Fig. 5.19: the chop's blade is Fixed-moving together with the target while it
    penetrates it. A blade that wedges stalls for a moment, a matter of the blade and the
    target rather than of the person's pace, so in both styles the blade never rests longer
    than 0.35 s between the target's top and the table (style b's deliberate pauses last
    0.4-0.9 s and read as a halt in the target, Halting together)."""
    for style in ("a", "b"):
        for k in range(3):
            s = scene_for("chop", seed=3, index=k, style=style)
            knife, target = s.index(Cast.TOOL), s.index(Cast.TARGET)
            b = s.boxes()
            split = int(np.flatnonzero(~s.visible[:, target])[0])
            bottom, top = b[:split, knife, 2], b[:split, target, 5]
            inside = (bottom < top - 1e-3) & (bottom > s.table_top + 1e-3)
            assert inside.any(), (style, k)
            still = np.r_[False, np.all(np.abs(np.diff(b[:split, knife], axis=0)) < 1e-9,
                                        axis=1)] & inside
            longest, run = 0, 0
            for v in still:
                run = run + 1 if v else 0
                longest = max(longest, run)
            assert longest / s.fps <= 0.35 + 1e-9, (style, k, longest / s.fps)


def test_push_slides_the_block_along_the_table() -> None:
    s = scene_for("push", seed=5)
    tool = s.index(Cast.TOOL)
    b = s.boxes()
    assert np.allclose(b[:, tool, 2], s.table_top, atol=1e-9)
    assert float(np.linalg.norm(s.centres[-1, tool, :2] - s.centres[0, tool, :2])) >= 0.08


def test_the_push_lets_go_while_the_block_slides_and_the_hand_pulls_back_at_once() -> None:
    """Fig. 5.26: the hand untouches the block while pushing it (a hand that stops with the
    block and then lets go pushes it "from x to y"). So in the last 0.1 s of the hold the
    block still moves by more than a millimetre, and the hand is off it by 1.5 cm within
    0.2 s of letting go."""
    for style in ("a", "b"):
        for k in range(4):
            s = scene_for("push", seed=3, index=k, style=style)
            tool = s.index(Cast.TOOL)
            hold = [h for h in s.holds if h.obj == tool][-1]
            b = s.boxes()
            f_end = int(np.floor(hold.end * s.fps))
            before = f_end - max(1, round(0.1 * s.fps))
            moved = float(np.linalg.norm(s.centres[f_end, tool] - s.centres[before, tool]))
            assert moved > 1e-3, (style, k, moved)
            after = f_end + max(1, round(0.2 * s.fps))
            assert float(gap(b[after, s.index(Cast.HAND)], b[after, tool])) > 0.015, (style, k)


def test_a_grasping_hand_reaches_below_the_top_of_what_it_holds() -> None:
    """Fingers close around what they lift, from a side or from above (small cubes are
    taken from above when the hand can close around them): during the hold the hand's box
    reaches at least 4 mm below the object's top, so it is around the object, not lying
    on it; from above it lands on the top and closes down, so it never passes through."""
    tops = 0
    for action in ("shake", "put_on_top", "take_down"):
        for style in ("a", "b"):
            for k in range(8):
                s = scene_for(action, seed=7, index=k, style=style)
                hand, tool = s.index(Cast.HAND), s.index(Cast.TOOL)
                b = s.boxes()
                held = s.held()[:, tool]
                assert held.any()
                reach = b[held, tool, 5] - b[held, hand, 2]
                assert float(np.max(reach)) >= 0.004 - 1e-9, (action, style, k)
                # From above: the hand's box covers the object's centre on both
                # horizontal axes.
                c = 0.5 * (b[held, tool, :2] + b[held, tool, 3:5])
                over = np.all((b[held, hand, :2] <= c) & (c <= b[held, hand, 3:5]), axis=1)
                tops += int(over.all())
    assert tops > 0, "no scene grasped from above"


def test_shake_goes_back_and_forth_in_the_air() -> None:
    s = scene_for("shake", seed=5)
    tool = s.index(Cast.TOOL)
    b = s.boxes()
    up = b[:, tool, 2] > s.table_top + 0.01
    assert up.any() and not up[0] and not up[-1]
    v = np.diff(s.centres[up, tool], axis=0)
    horizontal = v[:, :2] @ v[np.argmax(np.linalg.norm(v[:, :2], axis=1)), :2]
    assert np.count_nonzero(np.diff(np.sign(horizontal[np.abs(horizontal) > 1e-12])) != 0) >= 3


def test_stir_goes_round_inside_the_container() -> None:
    s = scene_for("stir", seed=5)
    spoon, cont = s.index(Cast.TOOL), s.index(Cast.TARGET)
    b = s.boxes()
    inside = np.all(b[:, spoon, :2] >= b[:, cont, :2], axis=1) & np.all(
        b[:, spoon, 3:5] <= b[:, cont, 3:5], axis=1
    )
    inside &= b[:, spoon, 2] < b[:, cont, 5]
    assert inside.sum() / s.fps > 0.5
    path = s.centres[inside, spoon, :2]
    assert float(np.ptp(path[:, 0])) > 0.004 and float(np.ptp(path[:, 1])) > 0.004


def test_scenes_vary_and_sometimes_the_hand_leaves() -> None:
    scenes = [scene_for("put_on_top", seed=9, index=k, style="b") for k in range(10)]
    assert len({s.fps for s in scenes}) >= 3
    gone = [not s.visible[-1, s.index(Cast.HAND)] for s in scenes]
    assert 0 < sum(gone) < 10
    assert len({len(s.objects) for s in scenes}) >= 3  # distractor counts
    assert len({round(s.table_top, 3) for s in scenes}) == 10


def test_styles_have_disjoint_ranges() -> None:
    a, b = STYLES["a"], STYLES["b"]  # type: ignore[index]
    for name in (
        "peak_speed",
        "fine_speed",
        "curvature",
        "pause",
        "size",
        "lift",
        "backoff",
        "loop_freq",
        "loop_amp",
        "standoff",
        "hesitation",
    ):
        ra, rb = getattr(a, name), getattr(b, name)
        assert ra[1] < rb[0] or rb[1] < ra[0], name
    # And the scenes show it: tools of style a are smaller than any of style b.
    size_a = [scene_for("push", seed=1, index=k, style="a").sizes[2:].max() for k in range(4)]
    tool_a = [scene_for("push", seed=1, index=k, style="a") for k in range(4)]
    tool_b = [scene_for("push", seed=1, index=k, style="b") for k in range(4)]
    del size_a
    ta = max(float(s.sizes[s.index(Cast.TOOL)].max()) for s in tool_a)
    tb = min(float(s.sizes[s.index(Cast.TOOL)].min()) for s in tool_b)
    assert ta < tb


# ------------------------------------------------------------------ trackers and noise


def test_vr_is_exact_and_noise_levels_still_work() -> None:
    scene = scene_for("shake", seed=2, up="+z")
    exact = recording_from_scene(scene)
    np.testing.assert_allclose(exact.boxes, np.round(scene.boxes(), 6), atol=1e-9)
    a = simulate_action("shake", seed=2, noise="high", up="+z")
    b = simulate_action("shake", seed=2, noise="high", up="+z")
    clean = simulate_action("shake", seed=2, up="+z")
    np.testing.assert_array_equal(a.boxes, b.boxes)
    both = a.visible & clean.visible
    diff = np.abs(a.boxes[both] - clean.boxes[both])
    assert 0 < float(np.median(diff)) < 0.01
    assert (~a.visible).sum() > (~clean.visible).sum()


def test_mocap_jitters_by_millimetres_and_repeats_samples() -> None:
    scene = scene_for("push", seed=3, up="+z")
    rec = recording_from_scene(scene, tracker="mocap", tracker_rng=np.random.default_rng(3))
    truth = scene.boxes()
    err = np.abs(rec.boxes - truth)[1:, 2:]  # objects but the hand and the table
    assert 0.0003 < float(np.nanmedian(err)) < 0.003
    same = np.all(rec.boxes[1:, 0] == rec.boxes[:-1, 0], axis=-1)
    moving = np.linalg.norm(np.diff(scene.centres[:, 0], axis=0), axis=-1) > 1e-4
    assert np.count_nonzero(same & moving) >= 1


def test_rgbd_inflates_boxes_and_holds_the_hand_box_apart() -> None:
    """As measured on ZED takes: segment boxes larger than the object, and in most grips
    the hand's box apart from the box of the object it holds."""
    scene = scene_for("put_on_top", seed=4, up="+z")
    rec = recording_from_scene(scene, tracker="rgbd", tracker_rng=np.random.default_rng(4))
    truth = scene.boxes()
    size_true = truth[..., 3:] - truth[..., :3]
    size_seen = rec.boxes[..., 3:] - rec.boxes[..., :3]
    assert float(np.nanmedian(size_seen[:, 2:] - size_true[:, 2:])) > 0.004
    apart = 0
    for k in range(6):
        s = scene_for("put_on_top", seed=4, index=k, up="+z")
        r = recording_from_scene(s, tracker="rgbd", tracker_rng=np.random.default_rng(k))
        tool = s.index(Cast.TOOL)
        held = s.held()[:, tool] & r.visible[:, tool] & r.visible[:, 0]
        apart += bool(np.median(gap(r.boxes[held, 0], r.boxes[held, tool])) > 0.009)
    assert 2 <= apart <= 6


def test_flicker_moves_the_hand_near_contacts_only() -> None:
    from esec.sim.noise import NoiseModel

    scene = scene_for("push", seed=3, up="+z")
    rec = recording_from_scene(scene, NoiseModel(flicker=1.0, flicker_frames=4))
    moved = np.any(np.abs(rec.boxes[:, 0] - scene.boxes()[:, 0]) > 1e-5, axis=1)
    changes = np.array(
        [int(np.searchsorted(scene.times, t - 1e-9)) for h in scene.holds for t in (h.start, h.end)]
    )
    f = np.flatnonzero(moved)
    assert f.size > 0
    assert np.all(np.min(np.abs(f[:, None] - changes[None, :]), axis=1) <= 4)


# ------------------------------------------------------------------ motion primitives


def test_minimum_jerk_profile() -> None:
    t = np.linspace(0, 1, 101)
    s = minimum_jerk(t)
    assert s[0] == 0 and s[-1] == 1 and np.all(np.diff(s) >= 0)
    v = np.gradient(s, t)
    assert abs(v[0]) < 1e-3 and abs(v[-1]) < 1e-3
    assert v.max() == pytest.approx(1.875, abs=1e-3)  # the known peak of 15/8


def test_loop_returns_to_its_start() -> None:
    tau = np.linspace(0, 1, 301)
    off = loop_offsets(tau, 3, np.array([0.04, 0, 0]), np.array([0, 0, 0.02]))
    assert np.allclose(off[0], 0) and np.allclose(off[-1], 0, atol=1e-12)


def test_quaternion_rotation() -> None:
    q = quat_about_axis([0, 1, 0], np.pi / 2)
    np.testing.assert_allclose(rotate(q[0], [0, 0, 1.0]), [1, 0, 0], atol=1e-12)


# ------------------------------------------------------------------ points


def test_points_api_and_npz_round_trip(tmp_path: Path) -> None:
    rec = simulate_action("lay", seed=1, points=True, noise="low", style="a", fps=15)
    assert rec.points is not None
    ground = rec.ground_index
    assert ground is not None and ground not in rec.points
    for i, seq in rec.points.items():
        for f, cloud in enumerate(seq):
            assert (cloud is not None) == bool(rec.visible[f, i])
    path = tmp_path / "lay.npz"
    points_to_npz(rec, path)
    back = points_from_npz(path)
    assert sorted(back) == sorted(rec.points)
    i = rec.hand_index or 0
    f = int(np.flatnonzero(rec.visible[:, i])[0])
    c0, c1 = rec.points[i][f], back[i][f]
    assert c0 is not None and c1 is not None
    np.testing.assert_allclose(c1, c0, atol=1e-6)


@pytest.mark.parametrize("tracker", ["mocap", "rgbd"])
def test_clouds_follow_the_trackers_repeats_and_switches(tracker: str) -> None:
    """A tracker that repeats the previous sample or switches two identities reports that
    measurement, cloud and all: every visible frame of an object with clouds has one (the
    writer refused such recordings), and a repeated frame (mocap) repeats the cloud."""
    model = TrackerModel("test", duplicate=0.2, switch=0.01, drop=0.02) if tracker == "rgbd" \
        else tracker
    rec = simulate_action("chop", seed=3, points=True, noise="low", style="b", fps=15,
                          tracker=model)
    assert rec.points is not None
    repeats = 0
    for i, seq in rec.points.items():
        for f, cloud in enumerate(seq):
            assert (cloud is not None) == bool(rec.visible[f, i]), (i, f)
            prev = seq[f - 1] if f else None
            if cloud is not None and prev is not None and np.array_equal(cloud, prev):
                repeats += 1
    # The hand moves all the time, and a repeated sample repeats its cloud exactly.
    assert repeats > 0


# ------------------------------------------------------------------ options and errors


def test_options_and_errors() -> None:
    rec = simulate_action("shake", seed=1, fps=60)
    assert rec.fps == 60 and np.allclose(np.diff(rec.times), 1 / 60)
    with pytest.raises(ParameterError, match="unknown action 'jump'"):
        simulate_action("jump")
    with pytest.raises(ParameterError, match="seed"):
        simulate_action("push", seed=-1)
    with pytest.raises(ParameterError, match="noise"):
        simulate_action("push", noise="medium")
    with pytest.raises(ParameterError, match="style"):
        simulate_action("push", style="c")
    with pytest.raises(ParameterError, match="tracker"):
        simulate_action("push", tracker="lidar")
    with pytest.raises(ParameterError, match="fps"):
        simulate_action("push", fps=2)
    with pytest.raises(ParameterError, match="up"):
        simulate_action("push", up="z")
    assert isinstance(ParameterError("x"), EsecError)
    assert TrackerModel("vr").is_exact


def test_cli_writes_data_set_quietly(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "ds"
    argv = ["simulate", "--out", str(out), "--per-class", "1", "--seed", "2"]
    code = main([*argv, "--actions", "push,lay", "--noise", "low", "--fps", "15"])
    assert code == 0
    assert capsys.readouterr().err == ""  # no progress in a pipe
    assert sorted(p.name for p in out.iterdir()) == ["lay", "push"]
    assert read_recording(out / "push" / "push_000.json").fps == 15


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--actions", "push,jump"], "unknown action 'jump'"),
        (["--per-class", "0"], "--per-class"),
        (["--seed", "-3"], "--seed"),
        (["--noise", "medium"], "'medium' is not one of"),
        (["--style", "c"], "'c' is not one of"),
        (["--tracker", "lidar"], "'lidar' is not one of"),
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

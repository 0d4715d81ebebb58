"""Hand-built recordings whose extracted ESEC equals the thesis' matrix, column for column.

Push (Fig. 5.26), put on top (Fig. 5.23, titled "Put") and take down (Fig. 5.24, "Take"),
transcribed below with the OCR
damage repaired (every repaired cell is noted; spec-notes "Roles and chains" lists them).
The boxes are written here, keyframe by keyframe, not produced by a simulator. The default
thresholds are used (0.1 m distance change and 1 cm movement over a 0.5 s window, 1 m
neighbourhood, 5 mm contact). The recordings run at 2 fps so that the 0.5 s window is one
frame: then every change of motion regime shows in the frame where it happens, as in the
thesis' idealised tables (spec-notes explains why the figures need this).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import numpy.typing as npt
import pytest

from esec.chain import ROW_LABELS, ChainBuilder, extraction_from_recording
from esec.geometry import canonical_transform
from esec.params import Params
from esec.recording import (
    Recording,
    read_recording,
    recording_from_boxes,
    recording_from_json,
    recording_to_json,
)
from esec.symbols import parse_symbol, spell

EXAMPLES = Path(__file__).resolve().parents[1] / "src" / "esec" / "data" / "examples"


def figure(rows: dict[str, str]) -> npt.NDArray[np.int8]:
    """A 30-row matrix from ``{"tn:H,1": "U U T ...", ...}``; rows not given are all U."""
    n = len(next(iter(rows.values())).split())
    out = np.zeros((30, n), dtype=np.int8)
    for label, text in rows.items():
        cells = text.split()
        assert len(cells) == n, label
        out[ROW_LABELS.index(label)] = [parse_symbol(c) for c in cells]
    return out


# Fig. 5.26 "Push ESEC Matrix" (thesis ch. 5, 6 columns). Repairs: touch row (1, G) prints
# "U T" in column 6 (two glyphs in one cell; the row is T from column 3, U is impossible
# after T by Appendix A eq. 13) -> T; dynamic row (H, 3) prints "J" in columns 2 and 5 -> U.
FIG_5_26_PUSH = figure({
    "tn:H,1": "U U T T N N",
    "tn:H,G": "N N N N N N",
    "tn:1,G": "U U T T T T",
    "ssr:H,1": "U U ArT ArT Ar O",
    "ssr:H,G": "O Ab Ab Ab Ab O",
    "ssr:1,G": "U U To To To To",
    "dsr:H,1": "U U HT MT MA Q",
    "dsr:H,G": "Q S S S S Q",
    "dsr:1,G": "U U HT FMT HT HT",
})

# Fig. 5.23 "Put ESEC Matrix" (put on top, 8 columns). Repairs, all in rows whose pair is
# undefined (U in the touch row of the same column, Appendix A eq. 13): touch (1,3) col 2
# "J", col 4 "0"; touch (2,3) col 4 "0"; touch (2,G) col 4 "0"; touch (3,G) col 4 "0";
# static (H,1) col 2 "O"; static (H,2) col 4 "5"; static (H,3) cols 2-5 "5 J 5 0" and col 6
# "J"; static (1,2) cols 2-4 "5 J 5"; static (1,3) cols 2, 4, 6 "J 5 J"; static (2,3) cols
# 2-6 "0 J 5 0 J"; static (2,G) col 4 "J"; static (3,G) cols 2-6 "5 5 _ 5 5"; dynamic
# (H,1) col 2 "5"; dynamic (H,3) col 4 "٥". All -> U.
FIG_5_23_PUT = figure({
    "tn:H,1": "U U T T T N N A",
    "tn:H,2": "U U U U N N N A",
    "tn:H,G": "N N N N N N N A",
    "tn:1,2": "U U U U T T T T",
    "tn:1,G": "U U T N N N N N",
    "tn:2,G": "U U U U T T T T",
    "ssr:H,1": "U U ArT ArT ArT Ar O A",
    "ssr:H,2": "U U U U Ab Ab O A",
    "ssr:H,G": "O Ab Ab Ab Ab Ab O A",
    "ssr:1,2": "U U U U To To To To",
    "ssr:1,G": "U U To Ab Ab Ab Ab Ab",
    "ssr:2,G": "U U U U To To To To",
    "dsr:H,1": "U U HT MT HT MA Q A",
    "dsr:H,2": "U U U U S MA Q A",
    "dsr:H,G": "Q S S MA S S Q A",
    "dsr:1,2": "U U U U HT HT HT HT",
    "dsr:1,G": "U U HT MA S S S S",
    "dsr:2,G": "U U U U HT HT HT HT",
})


# Fig. 5.24 "Take ESEC Matrix" (take down, 8 columns). Repair: dynamic (H,1) col 8 prints
# "ď" -> Q (the hand is far away; the other rows of that column read O/Q).
FIG_5_24_TAKE = figure({
    "tn:H,1": "U U T T T T N N",
    "tn:H,2": "U U N N N N N N",
    "tn:H,G": "N N N N N N N N",
    "tn:1,2": "U U T N N N N N",
    "tn:1,G": "U U N N N T T T",
    "tn:2,G": "U U T T T T T T",
    "ssr:H,1": "U U ArT ArT ArT ArT Ar O",
    "ssr:H,2": "U U Ab Ab Ar Ar Ar O",
    "ssr:H,G": "O Ab Ab Ab Ab Ab Ab O",
    "ssr:1,2": "U U To Ab Ab Ar Ar Ar",
    "ssr:1,G": "U U Ab Ab Ab To To To",
    "ssr:2,G": "U U To To To To To To",
    "dsr:H,1": "U U HT MT MT HT MA Q",
    "dsr:H,2": "U U S MA MA S MA Q",
    "dsr:H,G": "Q S S S GC S S Q",
    "dsr:1,2": "U U HT MA MA S S S",
    "dsr:1,G": "U U S MA GC HT HT HT",
    "dsr:2,G": "U U HT HT HT HT HT HT",
})


def box(centre: npt.ArrayLike, size: npt.ArrayLike) -> npt.NDArray[np.float64]:
    c = np.asarray(centre, dtype=float)
    half = np.broadcast_to(np.asarray(size, dtype=float), (3,)) / 2
    return np.concatenate([c - half, c + half])


def push_recording() -> Recording:
    """A hand (8 cm cube) pushes a 6 cm cube along a 2.4 m table (axis +z up).

    Everything moves on the line x = 0.86: the table centre is 0.86 m off it, so a hand
    moving along the line keeps its distance to the table centre nearly constant (H,G
    stays S) while its distance to the cube changes fast (H,1 MA when it leaves). The
    hand enters the 1 m neighbourhood of the table at frame 2 at 0.2 m/s, slows to 1.6 cm/s
    for the last 8 mm before contact (H,1 HT at the touch), pushes the cube 15 cm at
    0.1 m/s, withdraws at 0.24 m/s and is beyond 1 m of cube and table at frame 22.
    """
    line_x = 0.86
    table = [-1.2, -1.2, -0.05, 1.2, 1.2, 0.0]
    hand_y = [0.62, 0.52, 0.42, 0.32, 0.22, 0.12, 0.02, -0.08, -0.18, -0.272, -0.28, -0.28,
              -0.33, -0.38, -0.43, -0.31, -0.19, -0.07, 0.05, 0.17, 0.29, 0.41, 0.53, 0.65,
              0.65]
    cube_y = [-0.35] * 12 + [-0.40, -0.45, -0.50] + [-0.50] * 10
    boxes = np.array([
        [table, box([line_x, h, 0.05], 0.08), box([line_x, c, 0.03], 0.06)]
        for h, c in zip(hand_y, cube_y, strict=True)
    ])
    return recording_from_boxes(["table", "hand", "cube"], boxes, fps=2.0,
                                roles={"hand": "hand", "ground": "table"}, label="push")


def take_down_recording() -> Recording:
    """A hand takes a 6 cm cube off a thin mat (66 x 14 x 0.8 cm) and sets it on the table
    beside the mat. The table's box reaches the floor (0.75 m), so its centre lies 0.375 m
    below the top and lifting gets the cube away from it (1,G MA) while the hand, which
    rises less by sliding down the cube's side, stays S.

    The hand touches the cube from +y (the mat engages as 2 in the same frame: it touches
    object 1). Lift: cube 20 cm up, hand 13 cm. Swing: the cube goes down to 5.1 mm above
    the mat's +y end, overhanging it by all but 0.2 mm, the hand beside it beyond the end
    at 6.5 mm above the table (H,2 Ar needs it level with the 8 mm mat); both get closer
    to the table centre (GC) and farther from the mat's (MA). Set-down: 5.3 mm along +y and
    8.2 mm down (9.8 mm, under the 1 cm movement threshold: HT) onto the table beside the
    mat. The hand withdraws along +y at 0.24 m/s level with the mat (H,1 and H,2 Ar, MA),
    and leaves the 1 m neighbourhood of cube, mat and table centre in one 0.5 s step of
    0.55 m (the mat's centre, behind the cube, must still be within 1 m the frame before).
    """
    x, mat_y, half, eps = 0.4, -0.6, 0.33, 0.0002
    table = [-1.5, -1.5, -0.75, 1.5, 1.5, 0.0]
    mat = [x - 0.07, mat_y - half, 0.0, x + 0.07, mat_y + half, 0.008]
    hand: list[list[float]] = []
    cube: list[list[float]] = []
    resting = [x, mat_y, 0.038]
    for y in (0.95, 0.85, 0.75, 0.65, 0.55, 0.45, 0.35, 0.25, 0.15, 0.05, -0.05, -0.15,
              -0.25, -0.35, -0.45, -0.522, -0.53, -0.53):
        hand.append([x, y, 0.055])
        cube.append(resting)
    cube.append([x, mat_y, 0.238])                   # lift
    hand.append([x, mat_y + 0.07, 0.185])
    y5 = mat_y + half + 0.03 - eps                   # swing to the mat's end
    cube.append([x, y5, 0.0431])
    hand.append([x, y5 + 0.07, 0.0465])
    y6 = y5 + 0.0053                                 # set down beside the mat, hold
    for _ in range(2):
        cube.append([x, y6, 0.0349])
        hand.append([x, y6 + 0.07, 0.0465])
    for y in (-0.045, 0.075, 0.195, 0.315, 0.86, 0.86):  # withdraw
        cube.append(cube[-1])
        hand.append([x, y, 0.0465])
    boxes = np.array([
        [table, box(h, 0.08), box(c, 0.06), mat] for h, c in zip(hand, cube, strict=True)
    ])
    return recording_from_boxes(["table", "hand", "cube", "mat"], boxes, fps=2.0,
                                roles={"hand": "hand", "ground": "table"}, label="take_down")


def put_on_top_boxes() -> tuple[list[str], npt.NDArray[np.float64], npt.NDArray[np.bool_]]:
    """A hand carries a 6 cm cube from the table onto a long board (1.84 m x 0.2 m x 2 cm)
    lying on a 2.6 m table, leaves, and disappears; a cup stands by as a distractor.

    The cube is lifted and carried away from the table centre by 0.12-0.13 m per 0.5 s
    (1,G and H,G MA), hovers 8 mm above the board and is set down (HT, S). The hand then
    withdraws along the board at 0.24 m/s, at the cube's height and over the board (H,1 Ar,
    H,2 Ab, both MA, H,G S) until, in one frame, it is beyond 1 m of cube, board and table
    centre (O, Q); then it is gone (A).
    """
    half = 1.3
    table = [-half, -half, -0.05, half, half, 0.0]
    line_x, cube_final_y = 0.714, -0.3
    board = box([line_x, -0.3, 0.01], [0.2, 1.84, 0.02])
    cup = box([-0.5, 0.5, 0.05], 0.1)
    toward = np.array([line_x, cube_final_y]) / np.hypot(line_x, cube_final_y)

    def cube_at(r: float, z: float) -> npt.NDArray[np.float64]:
        return np.array([*(toward * r), z])

    start = cube_at(0.40, 0.03)
    cube_path: list[npt.NDArray[np.float64]] = []
    hand_path: list[npt.NDArray[np.float64]] = []
    # Approach along +y to the cube's +y face: 10 cm per frame, then 7.2 cm, then 8 mm.
    for dy in (1.15, 1.05, 0.95, 0.85, 0.75, 0.65, 0.55, 0.45, 0.35, 0.25, 0.15, 0.078,
               0.07, 0.07):
        cube_path.append(start)
        hand_path.append(start + np.array([0.0, dy, 0.02]))
    # Lift and carry outward, hover 8 mm above the board, set down, hold.
    for r, z in ((0.52, 0.08), (0.64, 0.10), (0.775, 0.058), (0.775, 0.05), (0.775, 0.05)):
        cube_path.append(cube_at(r, z))
        hand_path.append(cube_at(r, z) + np.array([0.0, 0.07, 0.02]))
    final = cube_path[-1]
    for y in (-0.08, 0.04, 0.16, 0.28, 0.40, 0.52, 0.64, 0.76, 0.88):
        cube_path.append(final)
        hand_path.append(np.array([line_x, y, final[2] + 0.02]))
    n_frames = len(cube_path) + 2  # the hand is gone for the last two frames
    boxes = np.full((n_frames, 5, 6), np.nan)
    visible = np.ones((n_frames, 5), dtype=bool)
    for f in range(n_frames):
        k = min(f, len(cube_path) - 1)
        boxes[f, 0], boxes[f, 3], boxes[f, 4] = table, board, cup
        boxes[f, 2] = box(cube_path[k], 0.06)
        if f < len(cube_path):
            boxes[f, 1] = box(hand_path[k], 0.08)
        else:
            visible[f, 1] = False
    return ["table", "hand", "cube", "board", "cup"], boxes, visible


def put_on_top_recording(up: str = "+z") -> Recording:
    ids, boxes, visible = put_on_top_boxes()
    if up != "+z":
        # The same scene written in another convention: file = C^T canonical, per corner.
        back = canonical_transform(up).T
        lo = np.einsum("ij,...j->...i", back, boxes[..., :3])
        hi = np.einsum("ij,...j->...i", back, boxes[..., 3:])
        boxes = np.concatenate([np.minimum(lo, hi), np.maximum(lo, hi)], axis=-1)
    return recording_from_boxes(ids, boxes, visible, fps=2.0, up=up,  # type: ignore[arg-type]
                                roles={"hand": "hand", "ground": "table"}, label="put_on_top")


def diff(got: npt.NDArray[np.int8], want: npt.NDArray[np.int8]) -> str:
    """Readable first differences, for the assertion message."""
    if got.shape != want.shape:
        return f"shape {got.shape} != {want.shape}"
    bad = np.argwhere(got != want)[:6]
    return "; ".join(
        f"{ROW_LABELS[r]} col {c + 1}: {spell(got[r, c])} != {spell(want[r, c])}" for r, c in bad
    )


@pytest.mark.parametrize(
    ("make", "want"),
    [(push_recording, FIG_5_26_PUSH), (put_on_top_recording, FIG_5_23_PUT),
     (take_down_recording, FIG_5_24_TAKE)],
    ids=["push-fig5.26", "put-on-top-fig5.23", "take-down-fig5.24"],
)
def test_extracted_esec_equals_the_thesis_matrix(make, want) -> None:  # type: ignore[no-untyped-def]
    rec = make()
    got = extraction_from_recording(rec, Params()).chain.matrix
    assert np.array_equal(got, want), diff(got, want)


@pytest.mark.parametrize("make", [push_recording, put_on_top_recording, take_down_recording])
def test_streaming_gives_the_thesis_matrix_too(make) -> None:  # type: ignore[no-untyped-def]
    rec = make()
    builder = ChainBuilder(rec.objects, rec.fps, rec.up, Params())
    for f in range(rec.n_frames):
        builder.push(rec.frame(f))
    batch = extraction_from_recording(rec, Params()).chain
    chain = builder.finish()
    assert chain.equals(batch) and chain.frames == batch.frames


def test_put_on_top_roles_and_event_frames() -> None:
    ex = extraction_from_recording(put_on_top_recording(), Params())
    assert ex.chain.roles == {"hand": "hand", "ground": "table", "1": "cube", "2": "board",
                              "3": None}  # the cup is a distractor
    # Column starts: hand enters (1), grasps (12), lifts (14), sets down (17), releases
    # (19), is beyond 1 m (26), is gone (28).
    assert ex.chain.frames == (0, 1, 12, 14, 17, 19, 26, 28)
    assert ex.roles.starts["2"] == 17


def test_take_down_defines_1_and_2_in_the_same_column() -> None:
    ex = extraction_from_recording(take_down_recording(), Params())
    assert ex.chain.roles["1"] == "cube" and ex.chain.roles["2"] == "mat"
    assert ex.roles.starts["1"] == ex.roles.starts["2"] == ex.chain.frames[2]


def test_put_on_top_in_camera_coordinates_gives_the_same_matrix() -> None:
    # The thesis' camera frame has y pointing down (format: up "-y").
    got = extraction_from_recording(put_on_top_recording("-y"), Params()).chain.matrix
    assert np.array_equal(got, FIG_5_23_PUT), diff(got, FIG_5_23_PUT)


def test_json_round_trip_keeps_the_matrix() -> None:
    rec = recording_from_json(recording_to_json(push_recording()), "push.json")
    got = extraction_from_recording(rec, Params()).chain.matrix
    assert np.array_equal(got, FIG_5_26_PUSH), diff(got, FIG_5_26_PUSH)


def test_shipped_example_is_the_put_on_top_scene() -> None:
    shipped = read_recording(EXAMPLES / "put_on_top.json")
    rec = put_on_top_recording()
    assert shipped.ids == rec.ids and shipped.fps == rec.fps
    assert np.array_equal(shipped.visible, rec.visible)
    assert np.allclose(shipped.boxes, rec.boxes, equal_nan=True, atol=1e-12)
    got = extraction_from_recording(shipped, Params()).chain.matrix
    assert np.array_equal(got, FIG_5_23_PUT), diff(got, FIG_5_23_PUT)


def test_shipped_push_example_is_the_push_scene() -> None:
    shipped = read_recording(EXAMPLES / "push.json")
    assert np.allclose(shipped.boxes, push_recording().boxes, atol=1e-12)
    got = extraction_from_recording(shipped, Params()).chain.matrix
    assert np.array_equal(got, FIG_5_26_PUSH), diff(got, FIG_5_26_PUSH)

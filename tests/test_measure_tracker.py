"""``benchmarks/measure_tracker.py`` (the figures behind the ``rgbd`` tracker model)
recovers known statistics from a synthetic take in the KIT bimanual ZED layout, quirks
included: the bottle's class spelt ``bottel`` in the frames and ``bottle`` in the ground
truth, a hand whose box stays apart from what it holds, a short dropout."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path
from types import ModuleType

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def _module() -> ModuleType:
    spec = importlib.util.spec_from_file_location(
        "measure_tracker", ROOT / "benchmarks" / "measure_tracker.py"
    )
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _box(lo: np.ndarray, hi: np.ndarray) -> dict[str, float]:
    return {"x0": lo[0], "y0": lo[1], "z0": lo[2], "x1": hi[0], "y1": hi[1], "z1": hi[2]}


def _write_take(root: Path, sigma: float, n: int = 300) -> None:
    rng = np.random.default_rng(0)
    take = root / "zed_derived_data" / "subject_2" / "task_1_k_cooking" / "take_0"
    (take / "3d_objects").mkdir(parents=True)
    (take / "spatial_relations").mkdir()
    bowl_lo, bowl_hi = np.array([0.0, 0.0, 0.95]), np.array([0.1, 0.1, 1.05])
    for f in range(n):
        objs = []
        noise = rng.normal(0.0, sigma, size=6)
        objs.append(
            {
                "instance_name": "bowl_1",
                "class_name": "bowl",
                "certainty": 1,
                "bounding_box": _box(bowl_lo + noise[:3], bowl_hi + noise[3:]),
            }
        )
        # The hand holds the bottle from frame 100 to 200, its box 4 cm from the bottle's
        # in the first half and overlapping it in the second.
        bottle_lo = np.array([0.3, 0.0, 1.0]) + (0.001 * max(0, f - 100) if f < 200 else 0.1)
        gap = 0.04 if f < 150 else -0.01
        hand_lo = bottle_lo + np.array([0.05 + gap, 0.0, 0.0])
        objs.append(
            {
                "instance_name": "right hand_1",
                "class_name": "right hand",
                "certainty": 1,
                "bounding_box": _box(hand_lo, hand_lo + 0.08),
            }
        )
        jit = rng.normal(0.0, sigma, size=6)
        if not 250 <= f < 252:  # a dropout of two frames
            objs.append(
                {
                    "instance_name": "bottel_1",
                    "class_name": "bottel",
                    "certainty": 1,
                    "bounding_box": _box(bottle_lo + jit[:3], bottle_lo + 0.05 + jit[3:]),
                }
            )
        (take / "3d_objects" / f"frame_{f}.json").write_text(json.dumps(objs))
    gt = root / "zed_data_ground_truth" / "subject_2" / "task_1_k_cooking"
    gt.mkdir(parents=True)
    right = [0, [0, None, None], 100, [5, 6, "bottle_1"], 200, [0, None, None], n]
    (gt / "take_0.json").write_text(
        json.dumps({"right_hand": right, "left_hand": [0, [0, None, None], n]})
    )


def test_known_statistics_come_back(tmp_path: Path) -> None:
    _write_take(tmp_path, sigma=0.002)
    m = _module().measure(tmp_path)
    assert m["takes"] == 1 and m["frames"] == 300
    assert abs(m["face_jitter_mm"] - 2.0) < 0.3
    # 2 missing of 900 object-frames, in one run.
    assert abs(m["dropout_share"] - 2 / 900) < 1e-9 and m["dropout_run_frames"] == 2
    # Acting for 100 frames: overlapping in the second half only, 4 cm apart before.
    assert m["acting_frames"] == 100
    assert abs(m["acting_overlap_share"] - 0.5) < 0.02
    assert abs(m["acting_gap_median_mm"] - 40.0) < 0.5


def test_less_jitter_measures_less(tmp_path: Path) -> None:
    _write_take(tmp_path, sigma=0.0005)
    assert abs(_module().measure(tmp_path)["face_jitter_mm"] - 0.5) < 0.1

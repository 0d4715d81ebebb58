"""Geometry: bounding boxes, canonical frame, gaps and contact (thesis §4.4-4.5)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.distance import cdist
from scipy.spatial.transform import Rotation

from esec.errors import EsecError, ParameterError
from esec.geometry import (
    UP_AXES,
    aabb_from_cube,
    aabb_from_points,
    box_gap,
    canonical_boxes,
    canonical_points,
    canonical_transform,
    cloud_gap,
    obb_gap,
    points_cube_gap,
    touch_from_geometry,
)

SQ2 = np.sqrt(2.0)


def quat_z(deg: float) -> list[float]:
    """w x y z of a rotation about z, written independently of the code under test."""
    h = np.radians(deg) / 2
    return [np.cos(h), 0.0, 0.0, np.sin(h)]


def corners(center: np.ndarray, size: np.ndarray, quat_wxyz: np.ndarray) -> np.ndarray:
    rot = Rotation.from_quat([quat_wxyz[1], quat_wxyz[2], quat_wxyz[3], quat_wxyz[0]])
    signs = np.array(list(itertools.product((-0.5, 0.5), repeat=3)))
    out: np.ndarray = center + rot.apply(signs * size)
    return out


def cube(center: list[float], size: list[float], quat: list[float]) -> np.ndarray:
    return np.array([*center, *size, *quat], dtype=float)


# --- bounding boxes ----------------------------------------------------------------------


def test_aabb_of_unrotated_cube_is_centre_plus_minus_half_size() -> None:
    box = aabb_from_cube([1.0, 2.0, 3.0], [0.2, 0.4, 0.6], [1, 0, 0, 0])
    np.testing.assert_allclose(box, [0.9, 1.8, 2.7, 1.1, 2.2, 3.3])


def test_aabb_of_cube_rotated_45_degrees_about_z() -> None:
    box = aabb_from_cube([0.0, 0.0, 0.0], [1.0, 1.0, 1.0], quat_z(45))
    np.testing.assert_allclose(box, [-SQ2 / 2, -SQ2 / 2, -0.5, SQ2 / 2, SQ2 / 2, 0.5], atol=1e-12)


def test_quaternion_is_normalised() -> None:
    q = np.array(quat_z(30))
    np.testing.assert_allclose(
        aabb_from_cube([0, 0, 0], [1, 2, 3], 7.5 * q), aabb_from_cube([0, 0, 0], [1, 2, 3], q)
    )


finite = st.floats(-5, 5, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(
    center=st.lists(finite, min_size=3, max_size=3),
    size=st.lists(st.floats(0.01, 3), min_size=3, max_size=3),
    quat=st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(
        lambda q: float(np.linalg.norm(q)) > 0.1
    ),
)
def test_aabb_of_cube_is_box_around_its_eight_corners(
    center: list[float], size: list[float], quat: list[float]
) -> None:
    q = np.array(quat) / np.linalg.norm(quat)
    pts = corners(np.array(center), np.array(size), q)
    expected = np.concatenate((pts.min(axis=0), pts.max(axis=0)))
    np.testing.assert_allclose(aabb_from_cube(center, size, quat), expected, atol=1e-9)


def test_aabb_from_cube_broadcasts() -> None:
    out = aabb_from_cube(
        np.zeros((4, 5, 3)), np.ones((4, 5, 3)), np.tile([1.0, 0, 0, 0], (4, 5, 1))
    )
    assert out.shape == (4, 5, 6)


def test_aabb_from_points() -> None:
    pts = np.array([[0, 1, 2], [3, -1, 0], [1, 1, 5]], dtype=float)
    np.testing.assert_array_equal(aabb_from_points(pts), [0, -1, 0, 3, 1, 5])
    with pytest.raises(ValueError):
        aabb_from_points(np.zeros((0, 3)))


# --- canonical frame ---------------------------------------------------------------------


@pytest.mark.parametrize("up", UP_AXES)
def test_canonical_transform_is_a_rotation_taking_up_to_axis_2(up: str) -> None:
    c = canonical_transform(up)
    np.testing.assert_array_equal(c @ c.T, np.eye(3))
    assert np.linalg.det(c) == pytest.approx(1.0)
    direction = np.zeros(3)
    direction["xyz".index(up[1])] = 1.0 if up[0] == "+" else -1.0
    np.testing.assert_array_equal(c @ direction, [0, 0, 1])


@pytest.mark.parametrize("up", UP_AXES)
def test_canonical_boxes_equal_box_of_transformed_corners(up: str) -> None:
    box = np.array([0.1, -0.4, 0.3, 0.5, 0.2, 1.3])
    pts = np.array(list(itertools.product(*zip(box[:3], box[3:], strict=True))))
    moved = canonical_points(pts, up)
    np.testing.assert_allclose(moved, pts @ canonical_transform(up).T)
    expected = np.concatenate((moved.min(axis=0), moved.max(axis=0)))
    np.testing.assert_array_equal(canonical_boxes(box, up), expected)


def test_camera_frame_minus_y_negates_y_and_swaps_min_max() -> None:
    # Thesis camera frame: x right, y down, z depth; canonical (x, z, -y).
    out = canonical_boxes([0.0, 1.0, 2.0, 3.0, 4.0, 5.0], "-y")
    np.testing.assert_array_equal(out, [0.0, 2.0, -4.0, 3.0, 5.0, -1.0])


def test_unknown_up_axis_is_a_parameter_error() -> None:
    with pytest.raises(ParameterError, match="up axis 'up'"):
        canonical_boxes(np.zeros(6), "up")
    assert issubclass(ParameterError, EsecError)


# --- gaps -------------------------------------------------------------------------------


def test_box_gap_overlap_face_and_diagonal() -> None:
    a = np.array([0.0, 0, 0, 1, 1, 1])
    assert box_gap(a, [0.5, 0.5, 0.5, 2, 2, 2]) == 0.0
    assert box_gap(a, [1.5, 0, 0, 2, 1, 1]) == pytest.approx(0.5)
    assert box_gap(a, [1.3, 1.4, 0, 2, 2, 1]) == pytest.approx(0.5)  # 0.3-0.4-0.5 triangle
    assert np.isnan(box_gap(a, np.full(6, np.nan)))


def test_box_gap_broadcasts() -> None:
    a = np.zeros((3, 1, 6))
    b = np.zeros((1, 4, 6))
    assert box_gap(a, b).shape == (3, 4)


def test_obb_gap_rotated_cube_touching_vs_one_centimetre_apart() -> None:
    # Two unit cubes turned 45 degrees about z, side by side along their own x axis (the
    # world diagonal): face to face, then 1 cm apart. Their AABBs overlap widely, so only
    # the separating-axis test can tell contact from a 1 cm gap.
    diag = np.array([1.0, 1.0, 0.0]) / SQ2
    a = cube([0, 0, 0], [1, 1, 1], quat_z(45))
    touching = cube(list(1.0 * diag), [1, 1, 1], quat_z(45))
    apart = cube(list(1.01 * diag), [1, 1, 1], quat_z(45))
    box_a = aabb_from_cube(a[:3], a[3:6], a[6:])
    box_t = aabb_from_cube(touching[:3], touching[3:6], touching[6:])
    box_p = aabb_from_cube(apart[:3], apart[3:6], apart[6:])
    assert box_gap(box_a, box_t) == 0.0 and box_gap(box_a, box_p) == 0.0
    assert obb_gap(a, touching) == pytest.approx(0.0, abs=1e-12)
    assert obb_gap(a, apart) == pytest.approx(0.01, abs=1e-12)
    boxes = np.stack((box_a, box_t, box_p))[None]
    cubes = np.stack((a, touching, apart))[None]
    pairs = np.array([[0, 1], [0, 2]])
    np.testing.assert_array_equal(touch_from_geometry(boxes, pairs, 0.005)[0], [True, True])
    np.testing.assert_array_equal(touch_from_geometry(boxes, pairs, 0.005, cubes)[0], [True, False])


def test_obb_gap_negative_when_intersecting_and_axis_aligned_is_largest_axis_gap() -> None:
    a = cube([0, 0, 0], [1, 1, 1], [1, 0, 0, 0])
    assert obb_gap(a, cube([0.2, 0.1, 0], [1, 1, 1], quat_z(30))) < 0
    b = cube([1.5, 1.8, 0.0], [1, 1, 1], [1, 0, 0, 0])
    assert obb_gap(a, b) == pytest.approx(0.8)  # max(0.5, 0.8, -1)


def test_obb_gap_broadcasts() -> None:
    a = np.tile(cube([0, 0, 0], [1, 1, 1], [1, 0, 0, 0]), (5, 1))
    b = cube([3, 0, 0], [1, 1, 1], quat_z(10))
    assert obb_gap(a, b).shape == (5,)


@settings(max_examples=40, deadline=None)
@given(
    ca=st.lists(st.floats(-1, 1), min_size=3, max_size=3),
    cb=st.lists(st.floats(-1, 1), min_size=3, max_size=3),
    qa=st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(lambda q: np.linalg.norm(q) > 0.2),
    qb=st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(lambda q: np.linalg.norm(q) > 0.2),
)
def test_obb_gap_is_a_lower_bound_of_the_distance_between_surface_samples(
    ca: list[float], cb: list[float], qa: list[float], qb: list[float]
) -> None:
    size = np.array([0.4, 0.6, 0.3])
    grid = np.linspace(-0.5, 0.5, 7)
    local = np.array([p for p in itertools.product(grid, repeat=3) if np.max(np.abs(p)) == 0.5])

    def surface(c: list[float], q: list[float]) -> np.ndarray:
        qn = np.array(q) / np.linalg.norm(q)
        rot = Rotation.from_quat([qn[1], qn[2], qn[3], qn[0]])
        out: np.ndarray = np.array(c) + rot.apply(local * size)
        return out

    d = cdist(surface(ca, qa), surface(cb, qb)).min()
    gap = float(obb_gap(cube(ca, list(size), qa), cube(cb, list(size), qb)))
    assert gap <= d + 1e-9


def test_points_cube_gap_against_brute_force() -> None:
    rng = np.random.default_rng(3)
    pts = rng.uniform(-2, 2, (200, 3))
    c = cube([0, 0, 0], [1, 1, 1], quat_z(45))
    rot = Rotation.from_quat([0, 0, np.sin(np.pi / 8), np.cos(np.pi / 8)])
    local = rot.inv().apply(pts)
    outside = np.linalg.norm(np.maximum(np.abs(local) - 0.5, 0), axis=1)
    assert points_cube_gap(pts, c) == pytest.approx(outside.min())


def test_cloud_gap_matches_brute_force_when_within_tolerance() -> None:
    rng = np.random.default_rng(7)
    a = rng.uniform(0, 1, (400, 3))
    b = rng.uniform(0, 1, (300, 3)) + np.array([0.98, 0.0, 0.0])
    brute = cdist(a, b).min()
    assert brute <= 0.05
    assert cloud_gap(a, b, 0.05) == pytest.approx(brute)
    # A tolerance below the true distance only reports "more than tol".
    assert cloud_gap(a, b, brute / 2) > brute / 2


def test_cloud_gap_prefilter_returns_box_gap_when_far() -> None:
    a = np.array([[0.0, 0, 0], [1, 1, 1]])
    b = a + np.array([3.0, 0, 0])
    assert cloud_gap(a, b, 0.01) == pytest.approx(2.0)


def test_cloud_gap_l_shapes_with_overlapping_boxes_do_not_touch() -> None:
    # Two L-shaped clouds whose AABBs overlap but whose points stay 0.2 apart.
    t = np.linspace(0, 1, 21)
    a = np.concatenate((np.c_[t, 0 * t, 0 * t], np.c_[0 * t, t, 0 * t]))
    b = np.concatenate((np.c_[t, 0 * t + 1, 0 * t], np.c_[0 * t + 1, t, 0 * t]))
    b = b + np.array([0.2, 0.2, 0])
    assert box_gap(aabb_from_points(a), aabb_from_points(b)) == 0.0
    brute = cdist(a, b).min()
    assert cloud_gap(a, b, 0.005) > 0.005
    assert cloud_gap(a, b, 0.5) == pytest.approx(brute)
    boxes = np.stack((aabb_from_points(a), aabb_from_points(b)))[None]
    pairs = np.array([[0, 1]])
    assert touch_from_geometry(boxes, pairs, 0.005)[0, 0]
    assert not touch_from_geometry(boxes, pairs, 0.005, points={0: [a], 1: [b]})[0, 0]


def test_touch_cloud_against_a_box() -> None:
    # A sparse diagonal cloud whose AABB touches the box but whose points are 0.3 away.
    cloud = np.array([[0.0, 0, 0], [1.0, 1.0, 1.0]])
    boxes = np.array([[[0, 0, 0, 1, 1, 1], [0.9, -0.5, 0.3, 1.5, 0.1, 0.7]]], dtype=float)
    pairs = np.array([[0, 1]])
    assert touch_from_geometry(boxes, pairs, 0.005)[0, 0]
    assert not touch_from_geometry(boxes, pairs, 0.005, points={0: [cloud]})[0, 0]
    near = np.array([[0.0, 0, 0], [0.95, 0.05, 0.5]])  # inside the second box
    assert touch_from_geometry(boxes, pairs, 0.005, points={0: [near]})[0, 0]


def test_touch_levels_are_each_tolerance_on_its_own() -> None:
    """Several tolerances in one pass (clouds, oriented cubes, boxes; with and without the
    cloud cache, static and changing clouds) answer exactly as one call per tolerance."""
    from esec.geometry import CloudCache, touch_levels_from_geometry

    rng = np.random.default_rng(3)
    n_frames, tols = 6, (0.004, 0.012, 0.03)
    base = [rng.uniform(0, 0.1, (300, 3)) + np.array([0.105 * k, 0.0, 0.0]) for k in range(4)]
    clouds: dict[int, list[np.ndarray | None]] = {0: [], 1: [], 2: []}
    boxes = np.empty((n_frames, 4, 6))
    for f in range(n_frames):
        for k in range(3):
            c = base[k] if k == 0 else base[k] + np.array([-0.004 * f * k, 0.0, 0.0])
            clouds[k].append(c)
            boxes[f, k] = aabb_from_points(c)
        boxes[f, 3] = aabb_from_points(base[3] + np.array([-0.01 * f, 0, 0]))
    cubes = np.full((n_frames, 4, 10), np.nan)
    cubes[:, 3] = np.concatenate(
        ((boxes[:, 3, :3] + boxes[:, 3, 3:]) / 2, boxes[:, 3, 3:] - boxes[:, 3, :3],
         np.tile([np.cos(0.2), 0, 0, np.sin(0.2)], (n_frames, 1))), axis=1)
    pairs = np.array(list(itertools.combinations(range(4), 2)))
    for cached in (False, True):
        cache = CloudCache() if cached else None
        levels = touch_levels_from_geometry(boxes, pairs, tols, cubes, clouds, cache=cache)
        for t, got in zip(tols, levels, strict=True):
            one = touch_from_geometry(boxes, pairs, t, cubes, clouds,
                                      cache=CloudCache() if cached else None)
            assert np.array_equal(got, one)
    # The tolerances differ somewhere (otherwise the test could not fail).
    assert not np.array_equal(levels[0], levels[-1])

"""The composite field against brute-force distances; tube distances are exact."""

from __future__ import annotations

import numpy as np
import pytest

from fpro.geometry.path import PipePath, StartPose
from fpro.layout import LayoutField, Tube, TubeSet, segment_distance, surface_gap


def brute_axis_distance(points: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """Distance of every point to every segment of ``axis``, the smallest kept."""
    a, b = axis[:-1], axis[1:]
    d = [segment_distance(np.repeat(p[None], len(a), 0), a, b).min() for p in points]
    return np.array(d)


class _Plane:
    """A scene field: distance to the plane z = 0 (positive above)."""

    def distance(self, points):
        return np.asarray(points, dtype=np.float64)[..., 2]


def _helix(n: int = 400) -> np.ndarray:
    t = np.linspace(0.0, 3 * np.pi, n)
    return np.column_stack([120 * np.cos(t), 120 * np.sin(t), 40 * t + 100])


def test_tube_axis_distance_matches_brute_force():
    rng = np.random.default_rng(0)
    axis = _helix()
    tube = Tube("h", axis, 12.5)
    points = rng.uniform([-200, -200, 50], [200, 200, 550], size=(400, 3))
    exact = brute_axis_distance(points, axis)
    got = tube.axis_distance(points)
    # within h^2 / (8 d) of the exact distance (tubes.NEAREST_VERTICES), never above it
    h = np.linalg.norm(np.diff(axis, axis=0), axis=1).max()
    assert np.all(got >= exact - 1e-9)
    assert np.all(got - exact <= h**2 / (8 * np.maximum(exact, 1.0)) + 1e-9)
    # an upper bound leaves the far points unmeasured (inf) and the near ones exact
    bounded = tube.axis_distance(points, 60.0)
    near = exact <= 60.0
    assert np.allclose(bounded[near], got[near]) and np.all(np.isinf(bounded[exact > 60.0 + h]))


def test_composite_field_is_the_minimum_of_field_and_inflated_tubes():
    rng = np.random.default_rng(1)
    axis_a = _helix()
    axis_b = np.column_stack([np.linspace(-150, 150, 301), np.full(301, 30.0),
                              np.full(301, 200.0)])  # fmt: skip
    tubes = TubeSet()
    tubes.add(Tube("a", axis_a, 12.5))
    tubes.add(Tube("b", axis_b, 8.0))
    offsets = {"a": 12.5 + 5.0 - 2.0, "b": 8.0 + 7.0 - 2.0}  # r_i + g_i - c
    field = LayoutField(_Plane(), tubes, offsets, reach_mm=100.0)
    points = rng.uniform([-200, -200, -20], [200, 200, 550], size=(600, 3))
    brute = np.minimum.reduce([points[:, 2],
                               brute_axis_distance(points, axis_a) - offsets["a"],
                               brute_axis_distance(points, axis_b) - offsets["b"]])  # fmt: skip
    got = field.distance(points)
    exact_zone = brute < 100.0
    assert exact_zone.sum() > 100 and (~exact_zone).sum() > 50
    assert np.allclose(got[exact_zone], brute[exact_zone], atol=0.01)
    assert np.all(got[~exact_zone] >= 100.0 - 1e-9)  # capped: a lower bound beyond reach
    assert np.array_equal(field.collides(points, 12.5), got < 12.5)
    # rip-up: without tube a, the field is the plane and tube b only
    tubes.remove("a")
    brute_b = np.minimum(points[:, 2], brute_axis_distance(points, axis_b) - offsets["b"])
    zone = brute_b < 100.0
    assert np.allclose(field.distance(points)[zone], brute_b[zone], atol=0.01)


def test_no_tube_leaves_the_scene_field_unchanged():
    points = np.random.default_rng(2).uniform(-300, 300, size=(50, 3))
    field = LayoutField(_Plane(), TubeSet(), {})
    assert np.array_equal(field.distance(points), points[:, 2])


def _straight(start, direction, length=300.0, diameter=25.0) -> PipePath:
    pose = StartPose.from_direction(start, direction)
    zero = np.zeros(2)
    return PipePath(np.array([0.0, length]), zero, zero, pose, diameter)


def test_surface_gap_of_skew_straight_pipes_is_closed_form():
    # axes 30 mm apart at the crossing, radii 12.5 and 5: gap 12.5 mm
    a = _straight([0, 0, 0], [1, 0, 0])
    b = _straight([150, -150, 30], [0, 1, 0], diameter=10.0)
    assert surface_gap(a, b) == pytest.approx(30 - 12.5 - 5, abs=1e-6)
    assert surface_gap(b, a) == pytest.approx(30 - 12.5 - 5, abs=1e-6)
    # overlapping tubes have a negative gap
    c = _straight([150, -150, 10], [0, 1, 0])
    assert surface_gap(a, c) == pytest.approx(10 - 25, abs=1e-6)


def test_incremental_tube_equals_a_rebuilt_field_with_the_tube_as_obstacle(tmp_path):
    """A straight tube added to the field = the field rebuilt with a capsule obstacle of
    radius r + gap - c on the same axis, within the grid's trilinear error."""
    from fpro.scene import load_field, scene_from_dict

    radius, gap, clearance = 12.5, 5.0, 1.0
    scene = {"name": "rebuild", "bounds": {"min": [0, 0, 0], "max": [300, 300, 300]},
             "resolution": 10,
             "obstacles": [{"type": "sphere", "name": "ball", "position": [60, 60, 60],
                            "radius": 30}]}  # fmt: skip
    capsule = {"type": "capsule", "name": "tube", "position": [150, 150, 150],
               "axis": [1, 0, 0], "radius": radius + gap - clearance, "length": 200}
    base = load_field(scene_from_dict(scene), cache_dir=tmp_path)
    rebuilt = load_field(scene_from_dict({**scene, "obstacles": [*scene["obstacles"], capsule]}),
                         cache_dir=tmp_path)  # fmt: skip
    tubes = TubeSet()
    axis = np.column_stack([np.linspace(50, 250, 201), np.full(201, 150.0), np.full(201, 150.0)])
    tubes.add(Tube("tube", axis, radius))
    field = LayoutField(base, tubes, {"tube": radius + gap - clearance})
    points = np.random.default_rng(3).uniform(5, 295, size=(3000, 3))
    ours, theirs = field.distance(points), rebuilt.distance(points)
    # at grid nodes the rebuilt field is exact: equal to ours there
    nodes = np.random.default_rng(4).integers(1, 30, size=(500, 3)) * 10.0
    assert np.allclose(field.distance(nodes), rebuilt.distance(nodes), atol=1e-3)
    # between nodes, trilinear interpolation of the rebuilt field differs by less than
    # half a voxel (5 mm) near the tube, and the two agree on which points collide
    near = np.abs(ours) < 40
    assert np.abs(ours - theirs)[near].max() < 5.0
    assert np.mean((ours < radius) == (theirs < radius)) > 0.99


def test_the_gridded_composite_field_is_the_exact_one_at_nodes_and_near_it_between():
    from fpro.layout import GriddedLayoutField
    from fpro.scene import scene_from_dict
    from fpro.scene.field import build_field

    scene = scene_from_dict({
        "bounds": {"min": [-250, -250, 0], "max": [250, 250, 600]}, "resolution": 5,
        "obstacles": [{"type": "sphere", "name": "ball", "position": [0, 0, 300],
                       "radius": 40}],
    })  # fmt: skip
    base = build_field(scene)
    tubes = TubeSet()
    tubes.add(Tube("a", _helix(), 12.5))
    offsets = {"a": 12.5 + 5.0 - 2.0}
    exact = LayoutField(base, tubes, offsets, reach_mm=100.0)
    gridded = GriddedLayoutField(base, tubes, offsets, reach_mm=100.0)
    # at the nodes: the exact composite distance (float32)
    rng = np.random.default_rng(3)
    idx = rng.integers(0, np.array(base.grid.shape), size=(3000, 3))
    nodes = base.lo + idx * base.spacing
    np.testing.assert_allclose(gridded.distance(nodes), exact.distance(nodes), atol=1e-3)
    # between them, where a pipe's axis keeps clear of the tube (D >= 10 mm): trilinear
    # interpolation of the cone-like tube term is at most a few tenths of a millimetre
    # high (measured 0.20); where the nearest obstacle changes (a kink of D) it is low,
    # by less than a voxel (the safe side)
    points = rng.uniform([-200, -200, 60], [200, 200, 550], size=(20000, 3))
    d_exact = exact.distance(points)
    near = (d_exact >= 10.0) & (d_exact < 40.0)
    err = gridded.distance(points)[near] - d_exact[near]
    assert near.sum() > 1000 and err.max() < 0.3 and err.min() > -5.0, (err.max(), err.min())
    assert np.array_equal(gridded.collides(points, 12.5), gridded.distance(points) < 12.5)
    # the exact tube term is still there for the delivered pipe's exact check
    np.testing.assert_array_equal(gridded.tube_distance(points[:50]),
                                  exact.tube_distance(points[:50]))  # fmt: skip


def test_the_gridded_composite_field_keeps_the_exact_mesh_band(tmp_path):
    """Over a mesh scene the gridded field is never above the scene field's exact mesh
    distance (the trilinear grid alone overestimates at the mesh's convex edges)."""
    import trimesh

    from fpro.layout import GriddedLayoutField
    from fpro.scene import scene_from_dict
    from fpro.scene.field import CollisionField, build_field

    tilt = trimesh.transformations.euler_matrix(0.3, 0.5, 0.2)
    box = trimesh.creation.box(extents=[120, 80, 60], transform=tilt)
    box.apply_translation([0, 0, 300])
    box.export(tmp_path / "box.stl")
    scene = scene_from_dict({
        "bounds": {"min": [-250, -250, 0], "max": [250, 250, 600]}, "resolution": 5,
        "obstacles": [{"type": "mesh", "file": "box.stl"}],
    }, base_dir=tmp_path)  # fmt: skip
    base = build_field(scene)
    assert base.band is not None
    tubes = TubeSet()
    tubes.add(Tube("a", _helix(), 12.5))
    offsets = {"a": 12.5 + 5.0 - 2.0}
    gridded = GriddedLayoutField(base, tubes, offsets, reach_mm=100.0)
    rng = np.random.default_rng(4)
    p, _ = trimesh.sample.sample_surface(box, 4000, seed=5)
    p = p + rng.normal(size=p.shape) * 3.0
    mesh = scene.exact_distance(p, walls=False)
    keep = np.abs(mesh) <= base.band.limits[0]  # the exact band: a voxel with no pipes
    p, mesh = p[keep], mesh[keep]
    ours = gridded.distance(p)
    assert len(p) > 2000 and (ours - mesh).max() < 1e-3
    tube = gridded.tube_distance(p)
    clear_of_tube = tube > np.abs(mesh) + 20
    assert np.abs(ours - mesh)[clear_of_tube].max() < 1e-3
    plain = GriddedLayoutField(CollisionField(base.grid, base.lo, base.spacing), tubes, offsets,
                               reach_mm=100.0)  # fmt: skip
    assert (plain.distance(p) - mesh).max() > 0.5  # what the band corrects
    assert np.array_equal(gridded.collides(p, 12.5), ours < 12.5)

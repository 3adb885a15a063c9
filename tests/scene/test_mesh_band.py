"""Exact mesh distances near the surfaces: the field's mesh band (fpro.scene.mesh_band)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
import yaml

from fpro.scene import load_field, load_scene
from fpro.scene.field import CollisionField, build_field

PIPE = {"name": "P", "start": "A", "target": "B", "diameter": 30, "clearance": 2}
PORTS = [{"name": "A", "position": [-140, -140, -140], "direction": [1, 0, 0]},
         {"name": "B", "position": [140, 140, 140], "direction": [-1, 0, 0]}]  # fmt: skip


def _scene(tmp_path, obstacles):
    doc = {"bounds": {"min": [-150, -150, -150], "max": [150, 150, 150]}, "resolution": 5,
           "obstacles": obstacles, "ports": PORTS, "pipes": [PIPE]}  # fmt: skip
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(doc))
    return load_scene(path)


def _near(scene, n, spread, seed=0):
    """Points within ``spread`` of the mesh surfaces (corners and edges included)."""
    rng = np.random.default_rng(seed)
    out = []
    for body in scene.meshes:
        p, _ = trimesh.sample.sample_surface(body.mesh, n, seed=seed + 1)
        out.append(p + rng.normal(size=p.shape) * spread / 2)
        out.append(body.mesh.vertices + rng.uniform(-spread, spread, body.mesh.vertices.shape))
    return np.vstack(out)


def _plain(field):
    return CollisionField(field.grid, field.lo, field.spacing)


def test_field_matches_the_exact_distance_within_the_band_where_the_grid_does_not(tmp_path):
    tilt = trimesh.transformations.euler_matrix(0.3, 0.5, 0.2)
    trimesh.creation.box(extents=[120, 80, 60], transform=tilt).export(tmp_path / "box.stl")
    trimesh.creation.icosphere(subdivisions=2, radius=30).export(tmp_path / "ball.stl")
    scene = _scene(tmp_path, [{"type": "mesh", "file": "box.stl"},
                              {"type": "mesh", "file": "ball.stl", "position": [90, 90, 80],
                               "clearance": 3}])  # fmt: skip
    field = build_field(scene)
    assert field.band is not None
    p = _near(scene, 3000, 20.0)
    exact = scene.exact_distance(p, walls=False)
    radius = scene.tasks["P"].radius
    walls = (150 - np.abs(p)).min(axis=1)
    band = (np.abs(exact) <= radius + 5) & (walls > np.abs(exact) + 10)
    assert band.sum() > 3000
    err = np.asarray(field.distance(p))[band] - exact[band]
    assert np.abs(err).max() < 1e-3  # a sign tie on the surface itself costs 2|d|
    grid_err = np.asarray(_plain(field).distance(p))[band] - exact[band]
    assert grid_err.max() > 0.5  # the trilinear grid overestimates at the convex edges
    hit = np.asarray(field.collides(p, radius))
    assert np.array_equal(hit[band], exact[band] < radius)


def test_overlapping_bodies_are_a_union_and_other_obstacles_are_kept(tmp_path):
    trimesh.creation.box(extents=[80, 80, 80]).export(tmp_path / "a.stl")
    scene = _scene(tmp_path, [
        {"type": "mesh", "file": "a.stl"},
        {"type": "mesh", "file": "a.stl", "position": [50, 0, 0]},  # overlaps the first
        {"type": "box", "size": [40, 40, 40], "position": [0, 0, 70]},  # a primitive on top
    ])  # fmt: skip
    field = build_field(scene)
    # inside both meshes: the deeper of the two, exactly (x = 20: 20 mm inside each)
    inside = np.array([[20.0, 0, 0], [15.0, 30, 25], [30.0, 35, 0]])
    assert np.allclose(field.distance(inside), scene.exact_distance(inside), atol=1e-6)
    # inside the primitive, just above the mesh: the primitive's (negative) value stays
    above = np.array([[0.0, 0.0, 60.0], [5.0, -5.0, 75.0]])
    d = field.distance(above)
    assert (d < 0).all()
    assert np.allclose(d, scene.exact_distance(above), atol=0.5)


def test_band_is_cached_with_the_grid(tmp_path):
    trimesh.creation.icosphere(subdivisions=2, radius=40).export(tmp_path / "ball.stl")
    scene = _scene(tmp_path, [{"type": "mesh", "file": "ball.stl"}])
    built = load_field(scene, cache_dir=tmp_path / "cache")
    cached = load_field(scene, cache_dir=tmp_path / "cache")
    assert cached.from_cache and cached.band is not None
    for name, array in built.band.arrays().items():
        assert np.array_equal(array, cached.band.arrays()[name]), name
    p = _near(scene, 500, 10.0)
    assert np.array_equal(built.distance(p), cached.distance(p))


def test_open_meshes_stay_in_the_grid(tmp_path):
    cup = trimesh.creation.icosphere(subdivisions=3, radius=50)
    cup.update_faces(np.arange(len(cup.faces)) != 0)
    cup.export(tmp_path / "cup.stl")
    with pytest.warns(UserWarning, match="not watertight"):
        field = build_field(_scene(tmp_path, [{"type": "mesh", "file": "cup.stl"}]))
    assert field.band is None


def test_distance_below_is_exact_up_to_its_bound_and_near_the_grid_above(tmp_path):
    tilt = trimesh.transformations.euler_matrix(0.3, 0.5, 0.2)
    trimesh.creation.box(extents=[120, 80, 60], transform=tilt).export(tmp_path / "box.stl")
    field = build_field(_scene(tmp_path, [{"type": "mesh", "file": "box.stl"}]))
    p = _near(_scene(tmp_path, [{"type": "mesh", "file": "box.stl"}]), 3000, 30.0)
    exact, below = field.distance(p), 8.0
    quick = field.distance_below(p, below)
    low = exact <= below
    assert low.sum() > 1000 and np.array_equal(quick[low], exact[low])
    # a hinge penalty max(0, below - d) is the same with either
    assert np.array_equal(np.maximum(0, below - quick), np.maximum(0, below - exact))
    assert np.abs(quick - exact).max() <= float(field.spacing.max())

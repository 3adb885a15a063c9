"""Analytic signed distances against independent references (closed forms, trimesh meshes)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from pydantic import TypeAdapter

from fpro.scene.model import Obstacle, euler_xyz_deg, rotation_z_to
from fpro.scene.primitives import pack_primitives, primitive_distance
from fpro.scene.tessellate import obstacle_mesh

ADAPTER = TypeAdapter(Obstacle)

SHAPES = [
    {"type": "box", "position": [10, -20, 5], "rotation_deg": [30, -20, 65], "size": [80, 40, 30]},
    {"type": "sphere", "position": [5, 5, 5], "radius": 35},
    {"type": "cylinder", "position": [0, 10, 0], "axis": [1, 2, -1], "radius": 25, "length": 90},
    {
        "type": "cone",
        "position": [0, 0, 20],
        "axis": [0, 1, 1],
        "radius_start": 40,
        "radius_end": 10,
        "length": 70,
    },
    {
        "type": "torus",
        "position": [0, 0, 0],
        "rotation_deg": [90, 10, 0],
        "major_radius": 50,
        "minor_radius": 12,
    },
    {"type": "capsule", "position": [0, 0, 0], "axis": [1, 1, 0], "radius": 15, "length": 80},
    {
        "type": "revolve",
        "position": [-30, 0, 0],
        "axis": [1, 0, 0],
        "profile": [[0, 20], [20, 45], [50, 45], [80, 30], [100, 0]],
    },
]


def _points(mesh: trimesh.Trimesh, n: int, seed: int) -> np.ndarray:
    """Points in and around the mesh, many close to its surface."""
    rng = np.random.default_rng(seed)
    lo, hi = mesh.bounds
    box = rng.uniform(lo - 20, hi + 20, size=(n, 3))
    surface = mesh.sample(n, seed=seed) + rng.normal(scale=4.0, size=(n, 3))
    return np.vstack([box, surface])


@pytest.mark.parametrize("shape", SHAPES, ids=[s["type"] for s in SHAPES])
def test_primitive_matches_trimesh_signed_distance(shape):
    ob = ADAPTER.validate_python(shape)
    mesh = obstacle_mesh(ob, sections=128)
    pts = _points(mesh, 150, seed=len(shape))
    reference = -trimesh.proximity.signed_distance(mesh, pts)  # trimesh: positive inside
    ours = primitive_distance(pack_primitives([ob]), pts)
    chord = 0.002 * max(np.ptp(mesh.bounds, axis=0))  # facet error of the reference
    assert np.abs(ours - reference).max() < chord + 1e-6
    assert (ours < 0).any() and (ours > 0).any()


def test_sphere_and_box_closed_forms():
    sphere = ADAPTER.validate_python({"type": "sphere", "position": [1, 2, 3], "radius": 4})
    box = ADAPTER.validate_python({"type": "box", "position": [0, 0, 0], "size": [2, 4, 6]})
    pts = np.array([[1, 2, 3], [1, 2, 10], [9, 2, 3]], dtype=float)
    assert np.allclose(primitive_distance(pack_primitives([sphere]), pts), [-4, 3, 4])
    q = np.array([[0, 0, 0], [3, 0, 0], [2, 3, 4], [0.5, 0, 0]], dtype=float)
    expected = [-1, 2, np.sqrt(3), -0.5]
    assert np.allclose(primitive_distance(pack_primitives([box]), q), expected)


def test_clearance_inflates_and_union_takes_minimum():
    a = ADAPTER.validate_python({"type": "sphere", "position": [0, 0, 0], "radius": 10})
    b = ADAPTER.validate_python(
        {"type": "sphere", "position": [100, 0, 0], "radius": 10, "clearance": 5}
    )
    pts = np.array([[30, 0, 0], [70, 0, 0], [500, 0, 0]], dtype=float)
    assert np.allclose(primitive_distance(pack_primitives([a, b]), pts), [20, 15, 385])
    assert np.isinf(primitive_distance(pack_primitives([]), pts)).all()


def test_euler_angles_agree_with_trimesh_transformations():
    angles = (25.0, -40.0, 130.0)
    reference = trimesh.transformations.euler_matrix(*np.radians(angles), axes="sxyz")[:3, :3]
    assert np.allclose(euler_xyz_deg(angles), reference)


def test_rotation_z_to_is_a_rotation_onto_the_axis():
    for axis in ([0, 0, 1], [1, 0, 0], [0.3, -0.2, 0.9], [0.95, 0.1, 0.0]):
        r = rotation_z_to(np.asarray(axis, float))
        assert np.allclose(r @ r.T, np.eye(3)) and np.isclose(np.linalg.det(r), 1)
        assert np.allclose(r[:, 2], np.asarray(axis) / np.linalg.norm(axis))

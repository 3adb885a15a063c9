"""A user's CAD mesh as an obstacle: loading, pose, signed distances, open meshes."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
import yaml

from fpro.errors import InputError
from fpro.scene import load_field, load_scene
from fpro.scene.field import build_field


def _scene(tmp_path, obstacles, **extra):
    doc = {
        "bounds": {"min": [-150, -150, -150], "max": [150, 150, 150]},
        "resolution": 5,
        "obstacles": obstacles,
        **extra,
    }
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def test_user_stl_sphere_matches_the_analytic_distance(tmp_path):
    trimesh.creation.icosphere(subdivisions=4, radius=60).export(tmp_path / "ball.stl")
    scene = load_scene(
        _scene(tmp_path, [{"type": "mesh", "file": "ball.stl", "position": [10, -5, 0]}])
    )
    assert scene.meshes[0].watertight
    field = build_field(scene)
    rng = np.random.default_rng(2)
    p = rng.uniform(-150, 150, size=(40000, 3))
    walls = (150 - np.abs(p)).min(axis=1)
    exact = np.minimum(np.linalg.norm(p - [10, -5, 0], axis=1) - 60, walls)
    err = np.abs(field.distance(p) - exact)
    band = np.abs(exact) < 2.5 * 5  # exact triangle distances in the band
    assert err[band].max() <= 0.5 * 5 + 0.3  # + facet error of the icosphere (0.2 mm)
    assert err.max() <= 5.0  # distance transform beyond the band: within a voxel
    inside = np.linalg.norm(p - [10, -5, 0], axis=1) < 55
    assert (field.distance(p[inside]) < 0).all()


def test_mesh_pose_and_scale_match_the_same_box_primitive(tmp_path):
    trimesh.creation.box(extents=[1, 2, 1]).export(tmp_path / "unit.obj")
    pose = {"position": [20, 10, -15], "rotation_deg": [10, 25, -40]}
    mesh_scene = load_scene(
        _scene(tmp_path, [{"type": "mesh", "file": "unit.obj", "scale": [60, 20, 40], **pose}])
    )
    box_scene = load_scene(_scene(tmp_path, [{"type": "box", "size": [60, 40, 40], **pose}]))
    rng = np.random.default_rng(4)
    p = rng.uniform(-100, 100, size=(3000, 3))
    assert np.allclose(mesh_scene.exact_distance(p), box_scene.exact_distance(p), atol=1e-6)
    near = np.abs(box_scene.exact_distance(p)) < 12
    d_mesh = build_field(mesh_scene).distance(p)
    d_box = build_field(box_scene).distance(p)
    assert np.abs(d_mesh - d_box)[near].max() <= 0.5 * 5


def test_mesh_clearance_and_cache_key_follow_the_file(tmp_path):
    trimesh.creation.icosphere(radius=30).export(tmp_path / "m.ply")
    ob = {"type": "mesh", "file": "m.ply", "clearance": 4}
    scene = load_scene(_scene(tmp_path, [ob]))
    assert scene.exact_distance(np.array([[0, 0, 60.0]]))[0] == pytest.approx(26, abs=0.5)
    field = load_field(scene, cache_dir=tmp_path / "c")
    trimesh.creation.icosphere(radius=35).export(tmp_path / "m.ply")  # same scene file
    changed = load_field(load_scene(_scene(tmp_path, [ob])), cache_dir=tmp_path / "c")
    assert changed.key != field.key and not changed.from_cache


def test_open_mesh_is_voxelised_with_a_warning_naming_the_file(tmp_path):
    cup = trimesh.creation.icosphere(subdivisions=4, radius=50)  # edges about 4 mm
    cup.update_faces(np.arange(len(cup.faces)) != 0)  # one triangle less: a small hole
    cup.export(tmp_path / "cup.stl")
    scene = load_scene(_scene(tmp_path, [{"type": "mesh", "file": "cup.stl"}]))
    assert not scene.meshes[0].watertight
    with pytest.warns(UserWarning, match=r"cup\.stl: mesh is not watertight"):
        field = build_field(scene)
    d = field.distance(np.array([[0, 0, 0.0], [0, 0, 100], [0, 0, 50], [30, 0, 0]]))
    assert d[0] < -40 and d[1] > 40  # the small hole does not stop the fill
    assert abs(d[2]) <= 5 and abs(d[3] + 20) <= 5


def test_port_inside_a_mesh_is_an_error(tmp_path):
    trimesh.creation.icosphere(radius=40).export(tmp_path / "ball.stl")
    path = _scene(
        tmp_path,
        [{"type": "mesh", "file": "ball.stl"}],
        ports=[{"name": "p", "position": [0, 0, 10], "direction": [0, 0, 1]}],
    )
    with pytest.raises(InputError, match=r"ports\[0\]\.position .* inside an obstacle"):
        load_scene(path)


def test_empty_mesh_file_is_an_error(tmp_path):
    (tmp_path / "empty.obj").write_text("# nothing here\n")
    with pytest.raises(InputError, match=r"obstacles\[0\]\.file = 'empty.obj'"):
        load_scene(_scene(tmp_path, [{"type": "mesh", "file": "empty.obj"}]))


def test_a_tilted_mesh_is_never_farther_in_the_field_than_it_is():
    """Nodes outside every triangle's band keep the distance transform, not the distance to
    a farther triangle whose box happens to reach them (that overestimated by up to 9 mm)."""
    import tempfile
    from pathlib import Path

    tilt = trimesh.transformations.rotation_matrix(np.radians(30.0), [1, 0, 0])
    mesh = trimesh.creation.cylinder(radius=50.0, height=200.0, sections=96, transform=tilt)
    with tempfile.TemporaryDirectory() as tmp:
        tmp_path = Path(tmp)
        mesh.export(tmp_path / "tube.stl")
        field = build_field(load_scene(_scene(tmp_path, [{"type": "mesh", "file": "tube.stl"}])))
    rng = np.random.default_rng(5)
    p = rng.uniform(-140, 140, size=(20000, 3))
    exact = np.abs(trimesh.proximity.signed_distance(mesh, p))  # unsigned, to the surface
    outside = ~mesh.contains(p)
    walls = (150 - np.abs(p)).min(axis=1)
    exact_field = np.minimum(exact, walls)[outside]
    got = np.asarray(field.distance(p))[outside]
    # the far-field estimate may be low (a lower bound), never high beyond a voxel
    assert (got - exact_field).max() <= 5.0


def test_field_nodes_are_exact_out_to_the_largest_pipe_radius_and_a_voxel(tmp_path):
    """A 50 mm pipe (collision radius 25 + 2 mm clearance) next to a tilted box: every node
    within 27 mm + one voxel of the surface holds the exact distance (before: only within
    2.5 voxels, 12.5 mm; beyond that the distance transform, off by up to a voxel)."""
    tilt = trimesh.transformations.euler_matrix(0.3, 0.5, 0.2)
    trimesh.creation.box(extents=[120, 80, 60], transform=tilt).export(tmp_path / "box.stl")
    ports = [{"name": "A", "position": [-140, -140, -140], "direction": [1, 0, 0]},
             {"name": "B", "position": [140, 140, 140], "direction": [-1, 0, 0]}]
    pipes = [{"name": "P", "start": "A", "target": "B", "diameter": 50, "clearance": 2}]
    scene = load_scene(_scene(tmp_path, [{"type": "mesh", "file": "box.stl"}], ports=ports,
                              pipes=pipes))  # fmt: skip
    field = build_field(scene)
    axes = [field.lo[a] + field.spacing[a] * np.arange(field.grid.shape[a]) for a in range(3)]
    nodes = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    values = field.grid.reshape(-1)
    exact = scene.exact_distance(nodes, walls=False)
    walls = (150 - np.abs(nodes)).min(axis=1)
    band = (exact > 0) & (exact <= 25 + 2 + 5) & (walls > exact)
    assert band.sum() > 5000
    assert np.abs(values[band] - exact[band]).max() < 1e-3  # float32 rounding

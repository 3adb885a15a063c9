"""STEP assemblies as scene obstacles: names, units, tolerance, size warnings."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import trimesh

from fpro.errors import InputError
from fpro.scene import load_scene, scene_from_dict
from fpro.scene.tessellate import scene_meshes

pytest.importorskip("OCP")

BOUNDS = {"min": [-100, -200, -200], "max": [600, 200, 300]}


def _scene(tmp_path, obstacle: dict, **top):
    doc = {"bounds": BOUNDS, "obstacles": [obstacle], **top}
    return scene_from_dict(doc, file="cad.yaml", base_dir=tmp_path)


def _boxes(scene) -> dict[str, np.ndarray]:
    return {name: body.mesh.bounds for name, body in zip(scene.mesh_names, scene.meshes,
                                                          strict=True)}  # fmt: skip


@pytest.mark.parametrize("unit", ["mm", "m"])
def test_assembly_loads_as_three_named_obstacles_in_mm(assembly, tmp_path, unit):
    scene = _scene(tmp_path, {"type": "cad", "file": str(assembly.files[unit])})
    assert scene.mesh_names == ["casing", "bracket-1", "bracket-2"]
    boxes = _boxes(scene)
    for name, box in assembly.boxes.items():
        # flat faces are exact; the casing's circle is within the 0.1 mm chordal tolerance
        np.testing.assert_allclose(boxes[name], box, atol=0.1 + 1e-6, err_msg=name)
    for body in scene.meshes:
        assert body.mesh.is_watertight
    casing = scene.meshes[0].mesh
    exact = assembly.casing_volume
    assert 0.995 * exact < casing.volume < exact  # inscribed facets: a little less
    assert [label for label, _ in scene_meshes(scene)] == scene.mesh_names


def test_metre_file_gives_the_same_field_distances(assembly, tmp_path):
    pts = np.array([[200.0, 0.0, 150.0], [70.0, 0.0, 120.0], [500.0, 0.0, 0.0]])
    d = [_scene(tmp_path, {"type": "cad", "file": str(assembly.files[u])}).exact_distance(pts)
         for u in ("mm", "m")]  # fmt: skip
    np.testing.assert_allclose(d[0], d[1], atol=1e-6)
    np.testing.assert_allclose(d[0][:2], [50.0, -10.0], atol=1e-6)  # off bracket-2; in bracket-1


def test_mesh_type_with_step_file_and_named_obstacle_prefixes(assembly, tmp_path):
    scene = _scene(tmp_path, {"type": "mesh", "name": "engine", "file": str(assembly.files["mm"]),
                              "position": [10, 0, 0]})  # fmt: skip
    assert scene.mesh_names == ["engine/casing", "engine/bracket-1", "engine/bracket-2"]
    x0 = assembly.boxes["bracket-1"][0][0]
    assert scene.meshes[1].mesh.bounds[0][0] == pytest.approx(x0 + 10)


def test_tolerance_controls_the_chordal_deviation(assembly, tmp_path):
    def radii(tol: float) -> np.ndarray:
        ob = {"type": "cad", "file": str(assembly.files["mm"]), "tolerance": tol}
        mesh = _scene(tmp_path, ob).meshes[0].mesh
        # centroid of each side facet: its distance to the axis is the chord's depth
        side = np.abs(mesh.face_normals[:, 0]) < 1e-6
        c = mesh.triangles_center[side]
        radius = assembly.boxes["casing"][1][1]
        return radius - np.hypot(c[:, 1], c[:, 2])

    coarse, fine = radii(2.0), radii(0.05)
    assert coarse.max() <= 2.0 and fine.max() <= 0.05
    assert coarse.max() > 4 * fine.max()


def test_units_override_scales_and_warns(assembly, tmp_path):
    with pytest.warns(UserWarning, match="declares 1000 mm per unit"):
        scene = _scene(tmp_path, {"type": "cad", "file": str(assembly.files["m"]), "units": "mm"})
    length = assembly.boxes["casing"][1][0]
    assert scene.meshes[0].mesh.extents[0] == pytest.approx(length / 1000, rel=1e-6)


def test_mesh_units_scale_stl(tmp_path):
    box = trimesh.creation.box(extents=[0.08, 0.08, 0.08])
    box.export(tmp_path / "pump.stl")
    ob = {"type": "mesh", "file": "pump.stl", "units": "m", "position": [200, 0, 0]}
    scene = _scene(tmp_path, ob)
    np.testing.assert_allclose(scene.meshes[0].mesh.extents, [80, 80, 80])


def test_part_smaller_than_a_voxel_warns(tmp_path):
    trimesh.creation.box(extents=[0.08, 0.08, 0.08]).export(tmp_path / "pump.stl")
    with pytest.warns(UserWarning, match=r"0\.08 mm across, smaller than a voxel"):
        _scene(tmp_path, {"type": "mesh", "file": "pump.stl", "position": [200, 0, 0]})


def test_part_larger_than_the_bounds_warns(assembly, tmp_path):
    with pytest.warns(UserWarning, match="larger than the bounds"):
        _scene(tmp_path, {"type": "cad", "file": str(assembly.files["mm"]), "units": "inch"})


def test_a_well_sized_part_gives_no_warning(assembly, tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _scene(tmp_path, {"type": "cad", "file": str(assembly.files["m"])})


@pytest.mark.parametrize(("obstacle", "field", "message"), [
    ({"type": "cad", "file": "missing.step"}, "obstacles[0].file", "CAD file not found"),
    ({"type": "cad", "file": "part.stl"}, "obstacles[0].file", "CAD files end in"),
    ({"type": "cad", "file": "bad.step"}, "obstacles[0].file", "not a valid STEP"),
    ({"type": "mesh", "file": "x.stl", "units": "cm"}, "obstacles[0].units", "Input should be"),
    ({"type": "cad", "file": "bad.step", "tolerance": 0}, "obstacles[0].tolerance", "greater"),
])  # fmt: skip
def test_bad_cad_obstacles_name_file_and_field(tmp_path, obstacle, field, message):
    (tmp_path / "bad.step").write_text("ISO-10303-21;\nnot really\n")
    (tmp_path / "part.stl").write_text("solid x\nendsolid x\n")
    path = tmp_path / "s.yaml"
    import yaml

    path.write_text(yaml.safe_dump({"bounds": BOUNDS, "obstacles": [obstacle]}))
    with pytest.raises(InputError) as err:
        load_scene(path)
    text = str(err.value)
    assert text.startswith(str(path)) and field in text and message in text

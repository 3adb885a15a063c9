"""``fpro scene check | show | export``, the generator and the documented example."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
import trimesh
from typer.testing import CliRunner

from fpro.cli.scene import app
from fpro.errors import InputError
from fpro.manufacturing.feasible import eq11_ok
from fpro.scene import load_field, load_scene
from fpro.scene.export import scene_mesh
from fpro.scene.generate import random_scene, random_scene_with_witnesses

DOC = Path(__file__).parents[2] / "docs" / "scene-format.md"


def run(*args: str, cache: Path):
    """``fpro scene ARGS`` in-process (test_bad_input.py runs the real console script)."""
    return CliRunner().invoke(app, list(args), env={"FPRO_CACHE_DIR": str(cache)})


def test_check_summarises_tasks(tmp_path):
    result = run("check", "simple", "--strict", cache=tmp_path)
    assert result.exit_code == 0, result.output
    assert "S-1" in result.stdout and "collides" in result.stdout
    assert "5 obstacles" in result.stdout
    again = run("check", "simple", cache=tmp_path)
    assert "loaded from cache" in again.stdout


def test_check_strict_fails_on_a_trivial_task(tmp_path):
    doc = tmp_path / "t.yaml"
    doc.write_text(
        "bounds: {min: [0, 0, 0], max: [300, 300, 300]}\nresolution: 10\n"
        "ports:\n  - {name: a, position: [50, 150, 150], direction: [1, 0, 0]}\n"
        "  - {name: b, position: [250, 150, 150], direction: [-1, 0, 0]}\n"
        "pipes:\n  - {name: t, start: a, target: b}\n"
    )
    assert run("check", str(doc), cache=tmp_path).exit_code == 0
    strict = run("check", str(doc), "--strict", cache=tmp_path)
    assert strict.exit_code == 1 and "FREE (trivial)" in strict.stdout


def test_export_mesh_and_ports_round_trip(tmp_path):
    out, ports = tmp_path / "simple.stl", tmp_path / "ports.json"
    result = run("export", "simple", "--out", str(out), "--ports", str(ports), cache=tmp_path)
    assert result.exit_code == 0, result.output
    mesh = trimesh.load(out)
    scene = load_scene("simple")
    assert np.allclose(mesh.bounds, scene_mesh(scene).bounds, atol=1e-3)
    lo, hi = mesh.bounds
    assert np.all(lo >= scene.bounds[0] - 1e-6) and np.all(hi <= scene.bounds[1] + 1e-6)
    doc = json.loads(ports.read_text())
    assert [p["name"] for p in doc["pipes"]] == list(scene.tasks)
    assert doc["ports"][0]["position"] == scene.ports["A"].position.tolist()


def test_export_rejects_a_bad_suffix_before_writing(tmp_path):
    ports = tmp_path / "ports.json"
    result = run(
        "export", "simple", "--out", str(tmp_path / "x.dwg"), "--ports", str(ports), cache=tmp_path
    )
    assert isinstance(result.exception, InputError) and "--out = " in str(result.exception)
    assert not ports.exists()


def test_show_writes_a_self_contained_html(tmp_path):
    out = tmp_path / "view.html"
    result = run("show", "simple", "--out", str(out), cache=tmp_path)
    assert result.exit_code == 0, result.output
    html = out.read_text()
    assert "<html" in html and "plotly" in html.lower() and "S-1" in html
    assert 'src="https://cdn' not in html  # plotly.js embedded, works offline


def test_random_scene_is_seeded_and_valid(tmp_path):
    a, b, c = random_scene(11), random_scene(11), random_scene(12)
    assert a.digest == b.digest != c.digest
    field = load_field(a, cache_dir=tmp_path)
    assert len(a.tasks) == 2
    kinds = {ob.type for ob in a.obstacles}
    assert {"box", "sphere", "cylinder", "cone", "torus", "capsule"} <= kinds
    for task in a.tasks.values():
        ends = np.array([task.start.position, task.target.position])
        assert not field.collides(ends, task.radius).any()


def test_every_random_task_has_a_collision_free_manufacturable_witness():
    for seed in range(3):
        scene, witnesses = random_scene_with_witnesses(seed)
        for task, pipe in zip(scene.tasks.values(), witnesses, strict=True):
            samples = pipe.sample(1.0)
            np.testing.assert_allclose(samples.xyz[0], task.start.position, atol=1e-3)
            np.testing.assert_allclose(samples.xyz[-1], task.target.position, atol=1e-3)
            np.testing.assert_allclose(samples.tangent[0], task.start.direction, atol=1e-6)
            np.testing.assert_allclose(samples.tangent[-1], -task.target.direction, atol=1e-6)
            assert scene.exact_distance(samples.xyz).min() >= task.radius
            assert eq11_ok(samples.kappa, samples.tau, 100.0).all()


def test_documented_example_loads(tmp_path):
    example = re.search(r"## A complete example\s+```yaml\n(.*?)```", DOC.read_text(), re.S)
    assert example, "docs/scene-format.md lost its example"
    (tmp_path / "meshes").mkdir()
    trimesh.creation.box(extents=[60, 40, 50]).export(tmp_path / "meshes" / "pump.stl")
    path = tmp_path / "example.yaml"
    path.write_text(example.group(1))
    scene = load_scene(path)
    assert len(scene.obstacles) == 9 and list(scene.tasks) == ["S-1"]
    assert scene.tasks["S-1"].radius == pytest.approx(14.5)

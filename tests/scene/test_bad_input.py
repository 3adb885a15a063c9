"""Every kind of bad scene file gets one line naming the file, the field path and the value."""

from __future__ import annotations

import copy
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from fpro.errors import InputError
from fpro.scene import load_field, load_scene

BASE = {
    "bounds": {"min": [0, 0, 0], "max": [200, 200, 200]},
    "resolution": 10,
    "obstacles": [
        {"type": "box", "position": [100, 100, 100], "size": [40, 40, 40]},
        {"type": "sphere", "position": [40, 40, 40], "radius": 15},
        {
            "type": "cylinder",
            "position": [150, 50, 100],
            "axis": [0, 0, 1],
            "radius": 10,
            "length": 50,
        },
        {"type": "torus", "position": [50, 150, 100], "major_radius": 30, "minor_radius": 5},
    ],
    "ports": [
        {"name": "a", "position": [20, 100, 100], "direction": [1, 0, 0]},
        {"name": "b", "position": [180, 100, 100], "direction": [-1, 0, 0]},
    ],
    "pipes": [{"name": "p", "start": "a", "target": "b"}],
}


def _write(tmp_path: Path, doc, name: str = "scene.yaml") -> Path:
    path = tmp_path / name
    path.write_text(doc if isinstance(doc, str) else yaml.safe_dump(doc))
    return path


def _mutated(**changes) -> dict:
    doc = copy.deepcopy(BASE)
    for path, value in changes.items():
        node = doc
        keys = [int(k) if k.isdigit() else k for k in path.split("__")]
        for key in keys[:-1]:
            node = node[key]
        if value is None:
            del node[keys[-1]]
        else:
            node[keys[-1]] = value
    return doc


def _error(tmp_path: Path, doc) -> str:
    path = _write(tmp_path, doc)
    with pytest.raises(InputError) as info:
        load_scene(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(str(path))
    return message


def test_base_scene_is_valid(tmp_path):
    scene = load_scene(_write(tmp_path, BASE))
    assert list(scene.tasks) == ["p"]


@pytest.mark.parametrize(
    ("changes", "expected"),
    [
        ({"colour": "red"}, ": colour = 'red': unknown key"),
        ({"obstacles__1__radiuss": 3}, ": obstacles[1].radiuss = 3: unknown key"),
        ({"obstacles__0__position": [1, 2]}, ": obstacles[0].position = [1, 2]: "),
        ({"ports__1__position": [1, 2, 3, 4]}, ": ports[1].position = [1, 2, 3, 4]: "),
        ({"obstacles__3__minor_radius": -1}, ": obstacles[3].minor_radius = -1: "),
        ({"obstacles__1__radius": 0}, ": obstacles[1].radius = 0: "),
        ({"obstacles__0__size": [40, 0, 40]}, ": obstacles[0].size[1] = 0: "),
        ({"obstacles__2__axis": [0, 0, 0]}, ": obstacles[2].axis = [0, 0, 0]: "),
        ({"ports__0__direction": [0, 0, 0]}, ": ports[0].direction = [0, 0, 0]: "),
        ({"obstacles__1__type": "pyramid"}, ": obstacles[1].type = 'pyramid': "),
        ({"obstacles__1__radius": None}, ": obstacles[1].radius: required key is missing"),
        ({"resolution": "fine"}, ": resolution = 'fine': "),
        ({"resolution": float("nan")}, ": resolution = nan: "),
        ({"bounds__max": [200, 0, 200]}, ": bounds = "),
        ({"pipes__0__target": "z"}, ": pipes[0].target = 'z': no port of that name"),
        ({"ports__1__name": "a"}, ": ports[1].name = 'a': duplicate name"),
        (
            {"ports__1__position": [100, 100, 110]},
            ": ports[1].position = [100.0, 100.0, 110.0]: port lies inside an obstacle",
        ),
        (
            {"ports__0__position": [20, 100, 250]},
            ": ports[0].position = [20.0, 100.0, 250.0]: port lies outside the bounds",
        ),
        ({"manufacturing": {"kappa_range": [0.01, 0.0]}}, ": manufacturing = "),
    ],
)
def test_bad_field_is_named_with_its_value(tmp_path, changes, expected):
    message = _error(tmp_path, _mutated(**changes))
    assert expected in message, message


def test_error_message_text_for_a_negative_radius(tmp_path):
    path = _write(tmp_path, _mutated(obstacles__1__radius=-2.5))
    with pytest.raises(InputError) as info:
        load_scene(path)
    assert str(info.value) == f"{path}: obstacles[1].radius = -2.5: Input should be greater than 0"


def test_missing_mesh_file(tmp_path):
    doc = _mutated()
    doc["obstacles"].append({"type": "mesh", "file": "nowhere.stl"})
    assert "obstacles[4].file = 'nowhere.stl': mesh file not found" in _error(tmp_path, doc)


def test_corrupt_mesh_file(tmp_path):
    (tmp_path / "broken.stl").write_bytes(b"solid x\n facet normal 0 0 1\n garbage\n")
    doc = _mutated()
    doc["obstacles"].append({"type": "mesh", "file": "broken.stl"})
    message = _error(tmp_path, doc)
    assert "obstacles[4].file = 'broken.stl': " in message
    assert "mesh" in message


def test_invalid_yaml_and_non_mapping(tmp_path):
    assert "not valid YAML" in _error(tmp_path, "bounds: [1, 2\nresolution: 5\n")
    assert "a scene must be a mapping" in _error(tmp_path, "- 1\n- 2\n")


def test_missing_file_and_unknown_builtin(tmp_path):
    with pytest.raises(InputError, match="scene file not found"):
        load_scene(tmp_path / "absent.yaml")
    with pytest.raises(InputError, match="no such built-in scene"):
        load_scene("nonexistent-engine")


def test_json_scene_is_accepted_and_its_errors_named(tmp_path):
    import json

    path = tmp_path / "scene.json"
    path.write_text(json.dumps(BASE))
    assert "p" in load_scene(path).tasks
    path.write_text(json.dumps(_mutated(obstacles__1__radius=-1)))
    with pytest.raises(InputError, match=r"scene\.json: obstacles\[1\]\.radius = -1"):
        load_scene(path)


def test_cli_prints_one_line_and_exits_2_without_writing_the_cache(tmp_path):
    path = _write(tmp_path, _mutated(obstacles__1__radius=-1))
    cache = tmp_path / "cache"
    result = subprocess.run(
        [sys.executable, "-m", "fpro", "scene", "check", str(path)],
        capture_output=True,
        text=True,
        env={"FPRO_CACHE_DIR": str(cache), "PATH": "/usr/bin:/bin"},
        check=False,
    )
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "obstacles[1].radius = -1" in lines[0]
    assert not cache.exists() or not any(cache.iterdir())


def test_bad_scene_never_reaches_the_field(tmp_path):
    with pytest.raises(InputError):
        load_field(_write(tmp_path, _mutated(obstacles__1__radius=-1)), cache_dir=tmp_path / "c")
    assert not (tmp_path / "c").exists()


def test_yaml_syntax_error_names_the_line_of_the_file(tmp_path):
    message = _error(tmp_path, "bounds: {min: [0, 0, 0] max: [1, 1, 1]}\nresolution: 5\n")
    assert "not valid YAML at line 1, column" in message
    assert "<unicode string>" not in message


def test_a_bad_mesh_scale_names_the_element_not_the_union_member(tmp_path):
    doc = copy.deepcopy(BASE)
    (tmp_path / "part.stl").write_bytes(b"")  # refused later; the scale is checked first
    doc["obstacles"].append({"type": "mesh", "file": "part.stl", "scale": [1, 1, -2]})
    message = _error(tmp_path, doc)
    assert "obstacles[4].scale[2] = -2: Input should be greater than 0" in message
    assert "constrained-float" not in message and "more problem" not in message
    doc["obstacles"][4]["scale"] = [1, 2]
    assert "obstacles[4].scale = [1, 2]: too few values" in _error(tmp_path, doc)


def test_a_long_value_is_cut_to_one_readable_line(tmp_path):
    doc = copy.deepcopy(BASE)
    doc["pipe"] = [{"name": f"pipe-{i}", "start": "a", "target": "b"} for i in range(20)]
    message = _error(tmp_path, doc)
    assert message.endswith(" ...: unknown key") and len(message) < len(str(tmp_path)) + 200

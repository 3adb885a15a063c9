"""Bad-input corpus of issue 13 that the shared I/O layer answers: an output that is a
folder, a folder that cannot be written, a duplicate YAML key; one line, exit 2, nothing
half-written."""

from __future__ import annotations

import subprocess
import sys

import pytest

from fpro.errors import FproError, InputError
from fpro.io import atomic_write_text, load_yaml, read_mapping

from .validate.conftest import curved_design


def _fpro(*args: object) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "fpro", *map(str, args)],
                          capture_output=True, text=True, check=False)  # fmt: skip


def test_writing_over_a_folder_is_refused_and_leaves_nothing(tmp_path):
    (tmp_path / "out.json").mkdir()
    with pytest.raises(FproError, match="is a folder, not a file"):
        atomic_write_text(tmp_path / "out.json", "{}")
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"]  # no temp file left


def test_a_folder_that_cannot_hold_files_is_one_error(tmp_path):
    (tmp_path / "file").write_text("x")
    with pytest.raises(FproError, match="cannot create output folder"):
        atomic_write_text(tmp_path / "file" / "sub" / "out.json", "{}")


def test_duplicate_yaml_keys_are_refused_with_their_line(tmp_path):
    with pytest.raises(Exception, match="duplicate key 'a'"):
        load_yaml("a: 1\nb: 2\na: 3\n")
    assert load_yaml("a: {x: 1}\nb: {x: 2}\n") == {"a": {"x": 1}, "b": {"x": 2}}
    cfg = tmp_path / "c.yaml"
    cfg.write_text("spacing_mm: 1\nspacing_mm: 2\n")
    with pytest.raises(InputError, match=r"line 2, column 1: duplicate key 'spacing_mm'"):
        read_mapping(cfg)


def test_duplicate_key_in_a_scene_file_is_exit_2_one_line(tmp_path):
    scene = tmp_path / "dup.yaml"
    scene.write_text("name: a\nname: b\nbounds: {min: [0, 0, 0], max: [100, 100, 100]}\n")
    result = _fpro("scene", "check", scene)
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1 and "duplicate key 'name'" in result.stderr
    assert "Traceback" not in result.stderr


def test_scan_simulate_onto_a_folder_is_exit_2_and_writes_nothing(tmp_path):
    design = tmp_path / "pipe.json"
    curved_design().save(design)
    (tmp_path / "scan.ply").mkdir()
    result = _fpro("scan", "simulate", "--design", design, "--out", tmp_path / "scan.ply",
                   "--points", 2000)  # fmt: skip
    assert result.returncode == 2 and "is a folder, not a file" in result.stderr
    assert result.stderr.count("\n") == 1 and "Traceback" not in result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pipe.json", "scan.ply"]


def test_machine_output_onto_a_file_is_one_line(tmp_path):
    design = tmp_path / "pipe.json"
    curved_design().save(design)
    (tmp_path / "afile").write_text("x")
    result = _fpro("machine", design, "--out", tmp_path / "afile", "--allow-violations")
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert result.stderr.count("\n") == 1 and "afile: cannot create output folder" in result.stderr
    assert (tmp_path / "afile").read_text() == "x"

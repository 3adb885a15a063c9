"""The CLI root: version, help, and one-line errors for user mistakes."""

import subprocess
import sys

import pytest

from fpro import __version__
from fpro.errors import InputError
from fpro.io import atomic_open, atomic_write_text


def run_cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "fpro", *args], capture_output=True, text=True, check=False
    )


def test_version_prints_package_version():
    result = run_cli("--version")
    assert result.returncode == 0
    assert result.stdout.strip() == f"fpro {__version__}"


def test_help_lists_commands():
    result = run_cli("--help")
    assert result.returncode == 0
    assert "Usage" in result.stdout


def test_input_error_names_file_field_and_value():
    err = InputError("must be positive", file="a.json", field="nodes[2].s", value=-3.0)
    assert str(err) == "a.json: nodes[2].s = -3.0: must be positive"
    assert str(err.with_file("b.json")).startswith("b.json: nodes[2].s")


def test_atomic_write_leaves_target_untouched_on_failure(tmp_path):
    target = tmp_path / "out.txt"
    atomic_write_text(target, "old")
    with pytest.raises(RuntimeError), atomic_open(target) as handle:
        handle.write("half")
        raise RuntimeError("boom")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"]


def test_atomic_write_gives_umask_mode_not_0600(tmp_path):
    import os

    target = tmp_path / "mode.txt"
    atomic_write_text(target, "x")
    mask = os.umask(0)
    os.umask(mask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~mask

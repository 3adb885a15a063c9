"""Scan files: round trips of every format and one-line errors for bad files."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from fpro.errors import InputError
from fpro.validate.cloud import load_cloud, write_cloud


@pytest.mark.parametrize("suffix", [".ply", ".xyz", ".csv"])
def test_round_trip(tmp_path, suffix):
    pts = np.random.default_rng(0).uniform(-500, 500, (500, 3))
    write_cloud(tmp_path / f"c{suffix}", pts)
    cloud = load_cloud(tmp_path / f"c{suffix}")
    tol = 1e-4 if suffix == ".ply" else 1e-6  # binary PLY stores float32 (trimesh)
    assert cloud.points.shape == (500, 3) and np.abs(cloud.points - pts).max() < tol
    assert cloud.dropped == 0


def test_stl_mesh_is_densified_and_text_drops_non_finite_rows(tmp_path):
    trimesh.creation.cylinder(radius=12.5, height=200).export(tmp_path / "tube.stl")
    cloud = load_cloud(tmp_path / "tube.stl")
    assert len(cloud.points) >= 50_000
    assert np.abs(np.hypot(cloud.points[:, 0], cloud.points[:, 1])).max() <= 12.5 + 1e-6
    rows = np.random.default_rng(1).normal(size=(200, 3))
    rows[[3, 50]] = np.nan
    (tmp_path / "n.xyz").write_text("\n".join(" ".join(map(str, r)) for r in rows))
    cloud = load_cloud(tmp_path / "n.xyz")
    assert len(cloud.points) == 198 and cloud.dropped == 2


@pytest.mark.parametrize(
    ("name", "content", "message"),
    [
        ("missing.ply", None, "file not found"),
        ("scan.txt", "1 2 3\n", "unsupported scan format"),
        ("bad.ply", "garbage", "corrupt PLY"),
        ("short.xyz", "1 2\n3 4\n", "not a table"),
        ("words.csv", "x,y,z\n1,2,a\n", "not a table"),
        ("empty.xyz", "", "0 finite points"),
        ("few.csv", "x,y,z\n1,2,3\n", "1 finite points"),
    ],
)
def test_bad_files_are_one_line_input_errors(tmp_path, name, content, message):
    path = tmp_path / name
    if content is not None:
        path.write_text(content)
    with pytest.raises(InputError) as exc:
        load_cloud(path)
    assert message in str(exc.value) and str(path) in str(exc.value)
    assert "\n" not in str(exc.value)

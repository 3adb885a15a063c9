"""Exports: STEP/IGES B-spline round trips, XYZ spacing, suffix checks, atomic writes."""

from __future__ import annotations

import numpy as np
import pytest

from fpro.cad.curve import MEASURE_SPACING_MM, curve_distance
from fpro.cad.export import ExportOptions, export
from fpro.cli import main

pytest.importorskip("OCP")


def _read_back(file):
    """(name, dense points) of every bare curve in a STEP/IGES file."""
    from fpro.cad import occ

    return [(name, pts) for name, shape in occ.read_named_shapes(file)
            if not occ.has_faces(shape)
            for pts in occ.curve_points(shape, MEASURE_SPACING_MM)]  # fmt: skip


def test_aeroengine_pipes_round_trip_through_step_within_0_01_mm(aeroengine_paths, tmp_path):
    file = tmp_path / "layout.step"
    result = export(aeroengine_paths, "step", file)
    curves = _read_back(file)
    assert [name for name, _ in curves] == [f"{p.name} centre line" for p in aeroengine_paths]
    for path, (_, pts), note in zip(aeroengine_paths, curves, result.notes, strict=True):
        error = curve_distance(pts, path.resample(MEASURE_SPACING_MM).xyz)
        assert error <= 0.01, (path.name, error)
        assert np.linalg.norm(pts[0] - path.start.position) < 1e-6
        assert path.name in note and "mm from the κ/τ centre line" in note


@pytest.mark.parametrize(("fmt", "suffix", "unit"), [("iges", ".igs", "mm"),
                                                     ("step", ".stp", "inch")])
def test_iges_and_other_units_read_back_in_mm(arcs, tmp_path, fmt, suffix, unit):
    file = tmp_path / f"pipe{suffix}"
    export([arcs], fmt, file, ExportOptions(unit=unit))
    if unit == "inch":
        assert "INCH" in file.read_text()  # declared, and converted back to mm on reading
    ((_, pts),) = _read_back(file)
    assert curve_distance(pts, arcs.resample(MEASURE_SPACING_MM).xyz) <= 0.01


def test_xyz_points_are_spacing_apart_on_the_centre_line(arcs, tmp_path):
    file = tmp_path / "pipe.xyz"
    export([arcs], "xyz", file, ExportOptions(spacing=5.0))
    pts = np.loadtxt(file)
    s = np.append(np.arange(0.0, arcs.length, 5.0), arcs.length)
    np.testing.assert_allclose(pts, arcs.sample_at(s).xyz, atol=1e-6)


@pytest.mark.parametrize(("fmt", "out"), [("step", "p.igs"), ("iges", "p.step"),
                                          ("lra", "p.csv"), ("xyz", "p.txt"), ("stl", "p")])
def test_suffix_must_match_the_format(arcs, tmp_path, capsys, fmt, out):
    path_file = tmp_path / "p.json"
    arcs.save(path_file)
    with pytest.raises(SystemExit) as exit_:
        main(["export", str(path_file), "--format", fmt, "--out", str(tmp_path / out)])
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: --out = ") and f"a {fmt} file must end in" in err
    assert "\n" not in err and not (tmp_path / out).exists()


def test_bad_option_writes_nothing(arcs, tmp_path, capsys):
    path_file = tmp_path / "p.json"
    arcs.save(path_file)
    with pytest.raises(SystemExit) as exit_:
        main(["export", str(path_file), "-f", "xyz", "-o", str(tmp_path / "p.xyz"),
              "--spacing", "-1"])  # fmt: skip
    assert exit_.value.code == 2
    assert "--spacing = -1.0" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == [path_file]


def test_cli_writes_a_route_folder_as_one_step(aeroengine_paths, tmp_path, capsys):
    for path in aeroengine_paths[:2]:
        path.save(tmp_path / "route" / path.name / "path.json")
    out = tmp_path / "layout.stp"
    from typer.testing import CliRunner

    from fpro.cli import _register, app

    _register()
    result = CliRunner().invoke(app, ["export", str(tmp_path / "route"), "-f", "step",
                                      "-o", str(out)])  # fmt: skip
    assert result.exit_code == 0, result.output
    assert [name for name, _ in _read_back(out)] == ["Pipe-1 centre line", "Pipe-2 centre line"]


def test_iges_refuses_another_unit(arcs, tmp_path):
    from fpro.errors import InputError

    with pytest.raises(InputError, match="--unit = 'inch': iges files are written in mm"):
        export([arcs], "iges", tmp_path / "p.igs", ExportOptions(unit="inch"))
    assert not (tmp_path / "p.igs").exists()

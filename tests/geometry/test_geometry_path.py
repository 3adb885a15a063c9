"""PipePath: sampling invariants, JSON round trip, exports, and bad input through load()."""

import json
import tempfile
from pathlib import Path

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from fpro.errors import InputError
from fpro.geometry.frenet import integrate_profile
from fpro.geometry.path import CSV_COLUMNS, PipePath, StartPose

finite = {"allow_nan": False, "allow_infinity": False}


@st.composite
def pipe_paths(draw):
    n = draw(st.integers(2, 8))
    steps = draw(st.lists(st.floats(0.5, 40.0), min_size=n - 1, max_size=n - 1))
    s = np.concatenate([[0.0], np.cumsum(steps)])
    kappa = draw(st.lists(st.floats(0.0, 0.02), min_size=n, max_size=n))
    tau = draw(st.lists(st.floats(-0.01, 0.01), min_size=n, max_size=n))
    position = draw(st.lists(st.floats(-1e3, 1e3, **finite), min_size=3, max_size=3))
    tangent = np.array(draw(st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3)))
    helper = np.array(draw(st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3)))
    normal = np.cross(tangent, helper)
    if np.linalg.norm(tangent) < 1e-3 or np.linalg.norm(normal) < 1e-3:
        tangent, normal = np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0])
    theta = draw(st.floats(-np.pi, np.pi))
    name = draw(st.one_of(st.none(), st.text(max_size=12)))
    diameter = draw(st.floats(1.0, 60.0))
    return PipePath(s, np.array(kappa), np.array(tau), StartPose(position, tangent, normal),
                    diameter, name, theta)


def same_bits(a, b) -> bool:
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return a.shape == b.shape and a.tobytes() == b.tobytes()


def assert_same_path(p: PipePath, q: PipePath) -> None:
    for field in ("nodes_s", "nodes_kappa", "nodes_tau"):
        assert same_bits(getattr(p, field), getattr(q, field)), field
    for field in ("position", "tangent", "normal"):
        assert same_bits(getattr(p.start, field), getattr(q.start, field)), field
    assert same_bits(p.diameter, q.diameter) and same_bits(p.theta, q.theta)
    assert p.name == q.name


@given(pipe_paths())
@settings(max_examples=40, deadline=None)
def test_json_round_trip_is_lossless(path):
    for spacing in (None, 2.0):
        text = json.dumps(path.to_dict(spacing))
        assert_same_path(path, PipePath.from_dict(json.loads(text)))
    with tempfile.TemporaryDirectory() as tmp:
        file = Path(tmp) / "p.json"
        path.save(file)
        again = PipePath.load(file)
        assert_same_path(path, again)
        np.testing.assert_array_equal(again.sample().xyz, path.sample().xyz)
        stored = json.loads(file.read_text())["samples"]
        np.testing.assert_array_equal(stored["xyz"], path.sample().xyz)


@given(pipe_paths(), st.sampled_from([0.3, 1.0, 4.0]))
@settings(max_examples=40, deadline=None)
def test_sampling_invariants(path, spacing):
    smp = path.sample(spacing)
    assert path.length == path.nodes_s[-1] == smp.s[-1]
    assert smp.s[0] == 0.0 and np.all(np.isin(path.nodes_s, smp.s))
    assert np.all(np.diff(smp.s) > 0) and np.diff(smp.s).max() <= spacing * (1 + 1e-12)
    np.testing.assert_allclose(np.linalg.norm(smp.tangent, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(np.einsum("ij,ij->i", smp.tangent, smp.normal), 0.0, atol=1e-12)
    np.testing.assert_array_equal(smp.xyz[0], path.start.position)
    np.testing.assert_allclose(smp.frames[0], path.start_frame, atol=1e-15)
    chords = np.linalg.norm(np.diff(smp.xyz, axis=0), axis=1).sum()
    # chord <= arc, and a chord of an arc h at curvature k is short by ~ (k h)^2 / 24
    deficit = (path.nodes_kappa.max() * spacing) ** 2 / 20.0
    assert path.length * (1 - deficit) - 1e-9 <= chords <= path.length * (1 + 1e-12)
    np.testing.assert_array_equal(smp.kappa[np.isin(smp.s, path.nodes_s)], path.nodes_kappa)
    assert path.sample(spacing) is smp  # cached


def sample_path(theta: float = 0.0) -> PipePath:
    return PipePath(np.array([0.0, 40.0, 100.0, 180.0]), np.array([0.0, 0.01, 0.004, 0.0]),
                    np.array([0.0, 0.003, -0.004, 0.0]),
                    StartPose([10.0, 0.0, -5.0], [0.0, 0.0, 3.0], [2.0, 0.0, 0.0]), 25.0,
                    "sample", theta)


def test_start_pose_is_normalised_and_theta_rotates_the_frame():
    path = sample_path(theta=np.pi / 2)
    np.testing.assert_array_equal(path.start.tangent, [0.0, 0.0, 1.0])
    np.testing.assert_array_equal(path.start.normal, [1.0, 0.0, 0.0])
    np.testing.assert_array_equal(path.start.binormal, [0.0, 1.0, 0.0])
    np.testing.assert_allclose(path.sample().normal[0], [0.0, 1.0, 0.0], atol=1e-15)
    plain = sample_path()
    # theta only turns the start frame: the curve is the plain one rotated about T0 by theta
    rot = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    rel = plain.sample().xyz - plain.start.position
    np.testing.assert_allclose(path.sample().xyz - path.start.position, rel @ rot.T, atol=1e-10)


def test_sample_matches_integrate_profile_and_rk4_is_close():
    path = sample_path()
    _, xyz, frames, _, _ = integrate_profile(path.nodes_s, path.nodes_kappa, path.nodes_tau,
                                             path.start.position, path.start_frame, 1.0)
    np.testing.assert_array_equal(path.sample(1.0).xyz, xyz)
    assert np.abs(path.sample(1.0, "rk4").xyz - xyz).max() < 1e-6
    np.testing.assert_array_equal(path.end_position, xyz[-1])
    np.testing.assert_array_equal(path.end_tangent, frames[-1, 0])


def test_resample_and_sample_at_agree_with_the_fine_sampling():
    path = sample_path()
    uniform = path.resample(7.0)
    np.testing.assert_array_equal(uniform.s[:3], [0.0, 7.0, 14.0])
    assert uniform.s[-1] == path.length and np.diff(uniform.s)[:-1].max() == 7.0
    fine = path.sample(0.25)
    on_grid = np.isin(fine.s, uniform.s)
    assert on_grid.sum() == uniform.s.size  # the 7 mm grid and the end lie on the 0.25 grid
    np.testing.assert_allclose(uniform.xyz, fine.xyz[on_grid], rtol=0, atol=1e-6)
    shuffled = np.array([150.3, 0.0, 99.99, 180.0, 40.0])
    at = path.sample_at(shuffled)
    np.testing.assert_array_equal(at.s, shuffled)
    np.testing.assert_allclose(np.linalg.norm(at.tangent, axis=1), 1.0, atol=1e-13)
    np.testing.assert_allclose(at.xyz[[1, 3]], [path.start.position, path.end_position],
                               atol=1e-12)


def test_tube_mesh_is_closed_and_has_the_tube_volume(tmp_path):
    straight = PipePath([0.0, 300.0], [0.0, 0.0], [0.0, 0.0],
                        StartPose([0, 0, 0], [1, 0, 0], [0, 1, 0]), 20.0)
    mesh = straight.to_mesh(spacing=10.0, sections=32)
    assert mesh.is_watertight and mesh.is_winding_consistent
    polygon_area = 0.5 * 32 * 10.0**2 * np.sin(2 * np.pi / 32)
    assert mesh.volume == pytest.approx(polygon_area * 300.0, rel=1e-12)
    bent = sample_path().to_mesh(spacing=1.0, sections=24)
    assert bent.is_watertight and bent.volume > 0
    # swept polygon volume ~ area x centre-line length (Pappus), to discretisation error
    area = 0.5 * 24 * 12.5**2 * np.sin(2 * np.pi / 24)
    assert bent.volume == pytest.approx(area * 180.0, rel=1e-3)
    for suffix in ("stl", "ply", "obj"):
        file = tmp_path / f"tube.{suffix}"
        sample_path().export_mesh(file)
        loaded = trimesh.load(file, force="mesh")
        assert loaded.volume == pytest.approx(bent.volume, rel=1e-6)


def test_centre_line_csv(tmp_path):
    path = sample_path()
    file = tmp_path / "axis.csv"
    path.export_csv(file, spacing=2.0)
    lines = file.read_text().splitlines()
    assert lines[0] == ",".join(CSV_COLUMNS)
    table = np.loadtxt(file, delimiter=",", skiprows=1)
    smp = path.sample(2.0)
    np.testing.assert_array_equal(table[:, 0], smp.s)
    np.testing.assert_array_equal(table[:, 1:4], smp.xyz)
    np.testing.assert_array_equal(table[:, -2], smp.kappa)


def test_bad_values_through_the_python_api():
    pose = StartPose([0, 0, 0], [0, 0, 1], [1, 0, 0])
    with pytest.raises(InputError, match=r"nodes\[1\]\.s"):
        PipePath([0.0, 0.0], [0.0, 0.0], [0.0, 0.0], pose, 10.0)
    with pytest.raises(InputError, match=r"start\.tangent"):
        StartPose([0, 0, 0], [0, 0, 0], [1, 0, 0])
    with pytest.raises(InputError, match="spacing"):
        sample_path().sample(-1.0)
    with pytest.raises(InputError, match="spacing"):
        sample_path().sample(1e-9)  # 1.8e11 samples
    with pytest.raises(InputError, match="mesh"):
        sample_path().export_mesh("tube.step")

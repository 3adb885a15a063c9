"""The collision field: accuracy, bounds, batching, rays, memory and the on-disk cache."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from fpro.scene import default_ray_directions, load_field, scene_from_dict
from fpro.scene.field import build_field, grid_layout

ALL_KINDS = {
    "bounds": {"min": [0, 0, 0], "max": [300, 240, 200]},
    "resolution": 5,
    "obstacles": [
        {"type": "box", "position": [60, 60, 60], "rotation_deg": [0, 0, 30], "size": [50, 40, 30]},
        {"type": "sphere", "position": [200, 60, 60], "radius": 30},
        {
            "type": "cylinder",
            "position": [60, 180, 100],
            "axis": [1, 0, 1],
            "radius": 18,
            "length": 80,
        },
        {
            "type": "cone",
            "position": [150, 150, 60],
            "axis": [0, 0, 1],
            "radius_start": 35,
            "radius_end": 10,
            "length": 60,
        },
        {
            "type": "torus",
            "position": [230, 170, 130],
            "axis": [0, 1, 0],
            "major_radius": 35,
            "minor_radius": 9,
        },
        {
            "type": "capsule",
            "position": [150, 60, 150],
            "axis": [1, 1, 0],
            "radius": 15,
            "length": 60,
            "clearance": 3,
        },
        {
            "type": "revolve",
            "position": [100, 120, 120],
            "axis": [0, 0, 1],
            "profile": [[0, 15], [30, 25], [50, 5]],
        },
    ],
}


@pytest.fixture(scope="module")
def kinds_scene():
    return scene_from_dict(ALL_KINDS, file="all-kinds")


@pytest.fixture(scope="module")
def kinds_field(kinds_scene, tmp_path_factory):
    return load_field(kinds_scene, cache_dir=tmp_path_factory.mktemp("kinds"))


def test_field_agrees_with_analytic_distance_within_half_a_voxel(kinds_scene, kinds_field):
    rng = np.random.default_rng(7)
    lo, hi = kinds_scene.bounds
    p = rng.uniform(lo, hi, size=(50000, 3))
    exact = kinds_scene.exact_distance(p)
    near = np.abs(exact) < 40  # where collisions are decided
    err = np.abs(kinds_field.distance(p) - exact)
    assert near.sum() > 10000
    assert err[near].max() <= 0.5 * kinds_field.spacing.max()
    assert err.max() <= 0.5 * kinds_field.spacing.max()


def test_nodes_hold_the_exact_distance(kinds_scene, kinds_field):
    idx = np.random.default_rng(3).integers(0, np.array(kinds_field.shape), size=(2000, 3))
    nodes = kinds_field.lo + idx * kinds_field.spacing
    exact = kinds_scene.exact_distance(nodes)
    assert np.allclose(kinds_field.distance(nodes), exact, atol=1e-3)


def test_outside_bounds_is_obstacle(kinds_field):
    lo, hi = kinds_field.lo, kinds_field.hi
    out = np.array([lo - [10, 0, 0], hi + np.array([0, 0, 25]), [150, -3, 100], hi + 4])
    d = kinds_field.distance(out)
    assert np.allclose(d, [-10, -25, -3, -np.sqrt(48)])
    assert kinds_field.collides(out, 0.0).all()
    assert kinds_field.distance(np.array([[150, 0.0, 100]]))[0] == pytest.approx(0, abs=1e-4)


def test_leading_shapes_and_collides_match_distance(kinds_field):
    rng = np.random.default_rng(0)
    p = rng.uniform(kinds_field.lo, kinds_field.hi, size=(4, 50, 3))
    d = kinds_field.distance(p)
    assert d.shape == (4, 50)
    assert np.array_equal(d.reshape(-1), kinds_field.distance(p.reshape(-1, 3)))
    assert np.array_equal(kinds_field.collides(p, 12.5), d < 12.5)
    radii = rng.uniform(0, 30, size=(4, 50))
    assert np.array_equal(kinds_field.collides(p, radii), d < radii)
    with pytest.raises(ValueError, match="radius"):
        kinds_field.collides(p, np.ones(7))
    with pytest.raises(ValueError, match="points"):
        kinds_field.distance(np.zeros((5, 2)))


def test_default_ray_directions():
    d = default_ray_directions()
    assert d.shape == (26, 3)
    assert np.allclose(np.linalg.norm(d, axis=1), 1)
    assert len({tuple(v) for v in d.round(6)}) == 26
    assert np.allclose(d.sum(axis=0), 0)
    f = default_ray_directions(40)
    assert f.shape == (40, 3) and np.allclose(np.linalg.norm(f, axis=1), 1)


def test_ray_distances_match_ray_sphere_intersection():
    scene = scene_from_dict(
        {
            "bounds": {"min": [-300, -300, -300], "max": [300, 300, 300]},
            "resolution": 5,
            "obstacles": [{"type": "sphere", "position": [0, 0, 0], "radius": 80}],
        }
    )
    field = build_field(scene)
    rng = np.random.default_rng(5)
    p = rng.uniform(-200, 200, size=(300, 3))
    p = p[np.linalg.norm(p, axis=1) > 100]
    dirs = default_ray_directions()
    got = field.ray_distances(p, dirs, max_range=1000.0)
    # exact: the first hit of the sphere, else of the box walls
    b = np.einsum("mi,ki->mk", p, dirs)
    c = np.einsum("mi,mi->m", p, p)[:, None] - 80.0**2
    disc = b * b - c
    t_sphere = np.where((disc >= 0) & (b < 0), -b - np.sqrt(np.maximum(disc, 0)), np.inf)
    t_wall = np.full_like(got, np.inf)
    for a in range(3):
        da, pa = dirs[None, :, a], p[:, None, a]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(da > 0, (300 - pa) / da, (-300 - pa) / da)
        t_wall = np.minimum(t_wall, np.where(da == 0, np.inf, t))
    exact = np.minimum(t_sphere, t_wall)
    # a ray that grazes the sphere within a voxel may count as hit or miss
    miss = np.sqrt(np.maximum(c + 80.0**2 - b * b, 0)) - 80.0
    clear = (b > 0) | (np.abs(miss) > field.spacing.max())
    assert clear.mean() > 0.9
    assert np.abs(got - exact)[clear].max() < 0.5 * field.spacing.max()


def test_ray_distances_cap_at_range_and_start_inside_gives_zero(kinds_field):
    inside = np.array([[200.0, 60.0, 60.0]])  # sphere centre
    assert (kinds_field.ray_distances(inside) == 0).all()
    free = np.array([[150.0, 120.0, 190.0]])
    r = kinds_field.ray_distances(free, max_range=5.0)
    assert r.shape == (1, 26) and r.max() == 5.0
    many = kinds_field.ray_distances(np.tile(free, (2, 3, 1)))
    assert many.shape == (2, 3, 26)


def test_field_of_the_paper_sized_box_fits_100_mb():
    scene = scene_from_dict({"bounds": {"min": [0, 0, 0], "max": [1600, 1200, 1200]}})
    shape, spacing = grid_layout(scene)
    assert np.allclose(spacing, 5.0)
    assert 4 * np.prod(shape) / 2**20 < 100


def test_max_memory_coarsens_with_a_warning():
    scene = scene_from_dict(
        {"bounds": {"min": [0, 0, 0], "max": [1600, 1200, 1200]}, "max_memory_mb": 10}
    )
    with pytest.warns(UserWarning, match="coarsened"):
        shape, spacing = grid_layout(scene)
    assert 4 * np.prod(shape) / 2**20 <= 10
    assert spacing.min() > 5.0


def test_cache_round_trip_and_corrupt_cache_is_rebuilt(kinds_scene, tmp_path):
    first = load_field(kinds_scene, cache_dir=tmp_path)
    assert not first.from_cache
    (entry,) = list(tmp_path.iterdir())
    assert entry.suffix == ".npz"  # and no temporary files left behind
    second = load_field(kinds_scene, cache_dir=tmp_path)
    assert second.from_cache and np.array_equal(second.grid, first.grid)

    data = bytearray(entry.read_bytes())
    data[len(data) // 2] ^= 0xFF  # a flipped byte inside the grid
    entry.write_bytes(bytes(data))
    with pytest.warns(UserWarning, match="corrupt"):
        third = load_field(kinds_scene, cache_dir=tmp_path)
    assert not third.from_cache and np.array_equal(third.grid, first.grid)

    entry.write_bytes(entry.read_bytes()[:1000])  # truncated
    with pytest.warns(UserWarning, match="corrupt"):
        assert not load_field(kinds_scene, cache_dir=tmp_path).from_cache
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert load_field(kinds_scene, cache_dir=tmp_path).from_cache


def test_cache_key_follows_the_scene_content(kinds_scene, tmp_path):
    changed = dict(ALL_KINDS, obstacles=ALL_KINDS["obstacles"][:-1])
    a = load_field(kinds_scene, cache_dir=tmp_path)
    b = load_field(scene_from_dict(changed, file="changed"), cache_dir=tmp_path)
    assert a.key != b.key and not b.from_cache
    assert len(list(tmp_path.iterdir())) == 2


def test_cache_dir_from_environment(kinds_scene, tmp_path, monkeypatch):
    monkeypatch.setenv("FPRO_CACHE_DIR", str(tmp_path / "env-cache"))
    load_field(kinds_scene)
    assert len(list((tmp_path / "env-cache").iterdir())) == 1

"""What the benchmark scene generators (``engine2/make_engine2.py``,
``engine3/make_engine3.py``) and their checks (``verify_engine*.py``) share: mesh
building blocks, the YAML number format, the ports/pipes/manufacturing tail of the scene
file, writing the meshes, and exact distances per obstacle. Each script puts this folder
on ``sys.path`` and imports from here."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import trimesh
from numpy.typing import ArrayLike

SECTIONS = 96  # tessellation around a revolved body
#: The manufacturing line both benchmark engines use (engine2's settings).
MANUFACTURING = ("manufacturing: {R_min_mm: 100, kappa_range: [0, 0.01], "
                 "tau_range: [-0.005, 0.005], k: 1.5, A0_mm: 40, v_z_mm_s: 1.5}")  # fmt: skip


def frame_to(axis: ArrayLike, origin: ArrayLike) -> np.ndarray:
    """4x4 transform taking local z onto ``axis`` and the local origin onto ``origin``."""
    m = trimesh.geometry.align_vectors([0.0, 0.0, 1.0], np.asarray(axis, float))
    m[:3, 3] = origin
    return m


def revolved(profile_rz: list[tuple[float, float]], sections: int = SECTIONS) -> trimesh.Trimesh:
    """Solid of revolution about local z of an (r, z) profile that starts and ends on the
    axis (r = 0)."""
    mesh = trimesh.creation.revolve(np.array(profile_rz, float), sections=sections)
    mesh.fix_normals()
    return mesh


def on_axis(mesh: trimesh.Trimesh, axis: ArrayLike, origin: ArrayLike) -> trimesh.Trimesh:
    mesh = mesh.copy()
    mesh.apply_transform(frame_to(axis, origin))
    return mesh


def union_disjoint(*meshes: trimesh.Trimesh) -> trimesh.Trimesh:
    """Several bodies that do not touch in one file (ray parity stays right)."""
    return trimesh.util.concatenate(meshes)


def num(x: float, digits: int) -> str:
    x = round(float(x), digits)
    return f"{x + 0.0:.{digits}f}".rstrip("0").rstrip(".") if x else "0"


def vec(a: ArrayLike, digits: int = 1) -> str:
    """A position, rounded to 0.1 mm."""
    return "[" + ", ".join(num(x, digits) for x in a) + "]"


def direction(a: ArrayLike) -> str:
    """A direction, 4 decimals (fpro normalises it on load)."""
    return vec(a, 4)


def yaml_tail(ports: dict[str, tuple[np.ndarray, np.ndarray]],
              tasks: Sequence[tuple[str, str, str, float, float, str]]) -> list[str]:  # fmt: skip
    """The scene file's ``ports``, ``pipes`` (name, start, target, diameter, clearance,
    comment) and ``manufacturing`` lines."""
    lines = ["", "ports:"]
    for name, (pos, d) in ports.items():
        lines.append(f"  - {{name: {name}, position: {vec(pos)}, direction: {direction(d)}}}")
    lines += ["", "pipes:"]
    for name, a, b, dia, clr, what in tasks:
        lines.append(
            f"  - {{name: {name}, start: {a}, target: {b}, diameter: {dia}, clearance: {clr}}}"
            f"  # {what}"
        )
    return [*lines, "", MANUFACTURING, ""]


def write_scene(here: Path, yaml_name: str, meshes: dict[str, trimesh.Trimesh],
                write_yaml: Callable[[Path, list[str]], None]) -> None:  # fmt: skip
    """Write every mesh as ``here/<stem>.stl`` (refusing one that is not a watertight
    volume), then the scene file, printing a table of the files."""
    total = 0
    for stem, mesh in meshes.items():
        if not (mesh.is_watertight and mesh.is_volume):
            raise SystemExit(f"{stem}: not a watertight volume")
        path = here / f"{stem}.stl"
        mesh.export(path, file_type="stl")
        total += path.stat().st_size
        print(
            f"{stem + '.stl':<28} {len(mesh.faces):>6} triangles  "
            f"{path.stat().st_size / 1024:7.1f} KiB"
        )
    write_yaml(here / yaml_name, list(meshes))
    print(
        f"{'total':<28} {sum(len(m.faces) for m in meshes.values()):>6} triangles  "
        f"{total / 1024:7.1f} KiB; wrote {yaml_name}"
    )


def per_obstacle_distance(scene, points: np.ndarray) -> tuple[np.ndarray, list[str]]:
    """(n_obstacles, M) exact signed distance of points to each obstacle (no clearance)."""
    from fpro.scene.meshes import mesh_distance
    from fpro.scene.model import MeshObstacle
    from fpro.scene.primitives import pack_primitives, primitive_distance

    rows, names, meshes = [], [], iter(scene.meshes)
    for i, ob in enumerate(scene.obstacles):
        names.append(ob.name or f"obstacles[{i}]")
        if isinstance(ob, MeshObstacle):
            rows.append(mesh_distance(next(meshes), points))
        else:
            table = pack_primitives([ob.model_copy(update={"clearance": 0.0})])
            rows.append(primitive_distance(table, points))
    return np.array(rows), names


def check_meshes(here: Path, max_total_bytes: int | None = None) -> bool:
    """Every STL file in ``here`` is a watertight volume (and, with ``max_total_bytes``,
    they are no larger than that in all); prints the count and size."""
    ok, total = True, 0
    files = sorted(here.glob("*.stl"))
    for f in files:
        mesh = trimesh.load(f, force="mesh")
        total += f.stat().st_size
        if not (mesh.is_watertight and mesh.is_volume):
            print(f"  FAIL {f.name}: not a watertight volume")
            ok = False
    print(
        f"  {len(files)} STL files, {total / 1024:.0f} KiB in all, "
        f"{'all watertight volumes' if ok else 'NOT all watertight'}"
    )
    return ok and (max_total_bytes is None or total < max_total_bytes)


def field_errors(scene, field, per_mesh: int, uniform: int, seed: int = 0
                 ) -> tuple[int, dict[float, float]]:  # fmt: skip
    """The collision field against exact distances at ``per_mesh`` jittered surface
    samples of every mesh and ``uniform`` points in the bounds; prints the errors and
    returns (points inside an obstacle that the field calls free, the deepest missed
    collision per task tube radius)."""
    rng = np.random.default_rng(seed)
    lo, hi = scene.bounds
    surf = []
    for body in scene.meshes:
        pts, _ = trimesh.sample.sample_surface(body.mesh, per_mesh, seed=int(rng.integers(1 << 31)))
        surf.append(pts + rng.normal(0, 20, pts.shape))
    pts = np.vstack([*surf, rng.uniform(lo, hi, (uniform, 3))])
    pts = pts[np.all((pts > lo) & (pts < hi), axis=1)]
    exact = scene.exact_distance(pts)
    grid = np.asarray(field.distance(pts), float)
    near = np.abs(exact) < 60
    over = grid - exact  # > 0: the field says farther than it is (unsafe)
    sign_err = int(((grid > 1.0) & (exact < -1.0)).sum())
    radii = sorted({t.radius for t in scene.tasks.values()})
    missed = {
        r: float(np.max(r - exact, initial=0.0, where=(exact < r) & (grid >= r))) for r in radii
    }
    print(
        f"  {len(pts)} points, {near.sum()} within 60 mm: "
        f"field - exact max {over[near].max():+.2f} mm "
        f"(> 5 mm at {(over[near] > 5).sum()}), mean |err| {np.abs(over[near]).mean():.2f} mm"
    )
    print(
        f"  inside but free in the field: {sign_err}; deepest missed collision per tube radius: "
        + ", ".join(f"r {r:g}: {m:.2f} mm" for r, m in missed.items())
    )
    return sign_err, missed


def timed_field(scene):
    """The scene's collision field, with a line saying how it was had and how long it took."""
    import time

    from fpro.scene import load_field

    t0 = time.perf_counter()
    field = load_field(scene)
    print(
        f"field {field.shape} at {field.spacing.max():g} mm "
        f"({'cache' if field.from_cache else 'built'}, {time.perf_counter() - t0:.1f} s)"
    )
    return field

"""Accuracy and cost of the collision field near CAD mesh surfaces (between grid nodes).

Exports a scene's obstacles as one STL per body (``fpro scene export``) and loads them back
as a mesh scene. Points are placed around every surface (random surface samples moved by
a random 3-D offset, so edges and corners are covered on both sides) and kept where the
exact distance is within the largest pipe's collision radius (d/2 + clearance) and the
bounds walls are farther. For those points the field's distance (with its exact mesh band,
``fpro.scene.mesh_band``) and the trilinear grid alone are compared with
``Scene.exact_distance`` (exact point-triangle distances, ray-parity sign); then both are
timed on the same points.

    .venv/bin/python benchmarks/bench_mesh_field.py --scene aeroengine --samples 300
"""

from __future__ import annotations

import argparse
import os
import shlex
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import trimesh


def _stats(err: np.ndarray) -> str:
    a = np.abs(err)
    return (f"|error| median {np.median(a):.3f} mm, 99th percentile {np.percentile(a, 99):.3f}"
            f" mm, max {a.max():.3f} mm; above exact (unsafe) max {max(err.max(), 0.0):.3f} mm")


def _per_point_us(query, pts: np.ndarray, repeats: int = 5) -> float:
    query(pts[:10])  # compiled
    times = []
    for _ in range(repeats):
        tick = time.perf_counter()
        query(pts)
        times.append(time.perf_counter() - tick)
    return float(np.median(times)) / len(pts) * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="aeroengine")
    parser.add_argument("--samples", type=int, default=300, help="surface samples per body")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    from fpro.scene import load_field, load_scene
    from fpro.scene.export import export_scene
    from fpro.scene.field import FIELD_VERSION, CollisionField

    print("command:", shlex.join([sys.executable, *sys.argv]))
    print(f"cores: {os.cpu_count()}  (load average {os.getloadavg()[0]:.2f} at start); "
          f"FIELD_VERSION {FIELD_VERSION}")
    with tempfile.TemporaryDirectory() as tmp:
        export_scene(load_scene(args.scene), Path(tmp) / "meshes", None)
        scene = load_scene(Path(tmp) / "meshes" / "scene.yaml")
        tick = time.perf_counter()
        field = load_field(scene, use_cache=False)
        build = time.perf_counter() - tick
    grid_only = CollisionField(field.grid, field.lo, field.spacing)
    n_tri = sum(len(b.mesh.faces) for b in scene.meshes)
    band_mb = field.band.nbytes / 2**20 if field.band else 0.0
    print(f"{len(scene.meshes)} mesh bodies, {n_tri} triangles; field built in {build:.1f} s; "
          f"grid {field.grid.nbytes / 2**20:.1f} MB, mesh band {band_mb:.1f} MB")
    radius = max(task.radius for task in scene.tasks.values())
    rng = np.random.default_rng(args.seed)
    points = []
    for body in scene.meshes:
        p, _ = trimesh.sample.sample_surface(body.mesh, args.samples, seed=args.seed + 1)
        offset = rng.normal(size=p.shape)
        offset /= np.linalg.norm(offset, axis=1, keepdims=True)
        offset *= rng.uniform(0, radius, len(p))[:, None]
        points.append(p + offset)
    pts = np.vstack(points)
    tick = time.perf_counter()
    exact = scene.exact_distance(pts, walls=False)
    lo, hi = scene.bounds
    walls = np.minimum(pts - lo, hi - pts).min(axis=1)
    keep = (np.abs(exact) <= radius) & (walls > np.abs(exact) + 2 * field.spacing.max())
    print(f"exact distances of {len(pts)} points in {time.perf_counter() - tick:.0f} s")
    pts, exact = pts[keep], exact[keep]
    print(f"{len(pts)} points within {radius:g} mm (the largest collision radius) of the "
          "surfaces, both sides:")
    print("  field (exact band):", _stats(np.asarray(field.distance(pts)) - exact))
    print("  grid alone:        ", _stats(np.asarray(grid_only.distance(pts)) - exact))
    hit = np.asarray(field.collides(pts, radius / 2))
    print(f"  collides(r = {radius / 2:g} mm) disagrees with the exact test at "
          f"{int((hit != (exact < radius / 2)).sum())} points")
    near = np.repeat(pts, max(1, 200_000 // len(pts)), axis=0)
    far = rng.uniform(lo, hi, size=(200_000, 3))
    for name, q in (("near the surfaces", near), ("uniform in the bounds", far)):
        ours = _per_point_us(field.distance, q)
        base = _per_point_us(grid_only.distance, q)
        col = _per_point_us(lambda x: field.collides(x, radius), q)
        col_base = _per_point_us(lambda x: grid_only.collides(x, radius), q)
        print(f"  {name}: distance {ours:.3f} us/point vs grid alone {base:.3f} "
              f"({ours / base:.1f}x); collides {col:.3f} vs {col_base:.3f} "
              f"({col / col_base:.1f}x)")


if __name__ == "__main__":
    main()

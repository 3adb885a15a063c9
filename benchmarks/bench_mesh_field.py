"""Accuracy of the collision field near CAD mesh surfaces (between grid nodes).

Exports a scene's obstacles as one STL per body (``fpro scene export``), loads them back
as a mesh scene, places points 0 .. r (the first task's collision radius) off every
surface along the face normals of random surface samples, and compares the field's
trilinear distance with ``Scene.exact_distance`` (the exact point-triangle distance).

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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="aeroengine")
    parser.add_argument("--samples", type=int, default=300, help="surface samples per body")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    from fpro.scene import load_field, load_scene
    from fpro.scene.export import export_scene
    from fpro.scene.field import FIELD_VERSION

    print("command:", shlex.join([sys.executable, *sys.argv]))
    print(f"cores: {os.cpu_count()}  (load average {os.getloadavg()[0]:.2f} at start); "
          f"FIELD_VERSION {FIELD_VERSION}")
    with tempfile.TemporaryDirectory() as tmp:
        export_scene(load_scene(args.scene), Path(tmp) / "meshes", None)
        scene = load_scene(Path(tmp) / "meshes" / "scene.yaml")
        tick = time.perf_counter()
        field = load_field(scene, use_cache=False)
        print(f"{len(scene.meshes)} mesh bodies; field built in {time.perf_counter() - tick:.1f} s")
    band = next(iter(scene.tasks.values())).radius
    rng = np.random.default_rng(args.seed)
    points = []
    for body in scene.meshes:
        p, faces = trimesh.sample.sample_surface(body.mesh, args.samples, seed=args.seed + 1)
        points.append(p + body.mesh.face_normals[faces] * rng.uniform(0, band, len(p))[:, None])
    pts = np.vstack(points)
    tick = time.perf_counter()
    exact = scene.exact_distance(pts, walls=False)
    lo, hi = scene.bounds
    keep = (exact >= 0) & (exact <= band) & np.all((pts > lo + band) & (pts < hi - band), axis=1)
    err = np.asarray(field.distance(pts))[keep] - exact[keep]
    print(f"exact distances of {len(pts)} points in {time.perf_counter() - tick:.0f} s")
    print(f"{keep.sum()} points 0-{band:g} mm off the surfaces: |error| median "
          f"{np.median(np.abs(err)):.3f} mm, 99th percentile {np.percentile(np.abs(err), 99):.3f}"
          f" mm, max {np.abs(err).max():.3f} mm; field above exact (unsafe) max {err.max():.3f} mm")


if __name__ == "__main__":
    main()

"""Export a scene for outside tools: all obstacles as one mesh, ports and tasks as JSON."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import trimesh

from fpro.errors import InputError
from fpro.io import atomic_write_bytes, atomic_write_json
from fpro.scene.loader import Scene
from fpro.scene.tessellate import scene_meshes

MESH_FORMATS = ("stl", "obj", "ply")


def mesh_format(path: str | Path) -> str:
    """The mesh format named by the file suffix, or InputError."""
    suffix = Path(path).suffix.lower().lstrip(".")
    if suffix not in MESH_FORMATS:
        raise InputError(
            "mesh export needs a .stl, .obj or .ply file", field="--out", value=str(path)
        )
    return suffix


def scene_mesh(scene: Scene) -> trimesh.Trimesh:
    """Every obstacle (without clearance) concatenated into one mesh, mm."""
    return trimesh.util.concatenate([mesh for _, mesh in scene_meshes(scene)])


def ports_document(scene: Scene) -> dict[str, Any]:
    """Ports and tasks as plain JSON data (mm; directions are unit vectors)."""
    return {
        "scene": scene.name,
        "units": "mm",
        "ports": [
            {
                "name": p.name,
                "position": p.position.tolist(),
                "direction": p.direction.tolist(),
                "diameter": p.diameter,
            }
            for p in scene.ports.values()
        ],
        "pipes": [
            {
                "name": t.name,
                "start": t.start.name,
                "target": t.target.name,
                "diameter": t.diameter,
                "clearance": t.clearance,
                "port_distance": t.port_distance,
            }
            for t in scene.tasks.values()
        ],
    }


def export_scene(scene: Scene, mesh_path: str | Path | None, ports_path: str | Path | None) -> None:
    """Write the obstacle mesh and/or the ports JSON; both names are checked first."""
    fmt = mesh_format(mesh_path) if mesh_path is not None else None
    if ports_path is not None and Path(ports_path).suffix.lower() != ".json":
        raise InputError("the ports file must end in .json", field="--ports", value=str(ports_path))
    if mesh_path is not None:
        data = scene_mesh(scene).export(file_type=fmt)
        atomic_write_bytes(mesh_path, data if isinstance(data, bytes) else data.encode())
    if ports_path is not None:
        atomic_write_json(ports_path, ports_document(scene))

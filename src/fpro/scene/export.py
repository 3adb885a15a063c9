"""Export a scene for outside tools: the obstacles as separate bodies, ports and tasks as JSON.

Every obstacle (every solid of a CAD assembly) stays its own body, so that overlapping
parts never merge into one mesh whose inside test breaks: an ASCII STL with one named
``solid`` per body, an OBJ with one named object (``o``) per body, or a folder with one STL
per body and a ``scene.yaml`` that loads them back as separate mesh obstacles (ports,
pipes and manufacturing settings kept). A PLY file holds a single mesh, so it is refused
for a scene of more than one body.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import trimesh
import yaml

from fpro.errors import InputError
from fpro.io import atomic_write_bytes, atomic_write_json, atomic_write_text
from fpro.scene.loader import Scene
from fpro.scene.tessellate import scene_meshes

MESH_FORMATS = ("stl", "obj", "ply")


def mesh_format(path: str | Path) -> str:
    """The mesh format named by the file suffix (``dir`` for a name without one), or
    InputError."""
    suffix = Path(path).suffix.lower().lstrip(".")
    if not suffix:
        return "dir"
    if suffix not in MESH_FORMATS:
        raise InputError("mesh export needs a .stl, .obj or .ply file or a folder",
                         field="--out", value=str(path))  # fmt: skip
    return suffix


def bodies(scene: Scene) -> list[tuple[str, trimesh.Trimesh]]:
    """(unique file-safe name, mesh) of every obstacle body, in file order, mm."""
    out: list[tuple[str, trimesh.Trimesh]] = []
    seen: set[str] = set()
    for label, mesh in scene_meshes(scene):
        base = re.sub(r"[^A-Za-z0-9_.-]+", "_", label).strip("_.") or "body"
        name, n = base, 1
        while name.lower() in seen:
            n += 1
            name = f"{base}_{n}"
        seen.add(name.lower())
        out.append((name, mesh))
    return out


def stl_text(parts: list[tuple[str, trimesh.Trimesh]]) -> str:
    """ASCII STL with one named ``solid`` per body."""
    chunks = []
    for name, mesh in parts:
        body = trimesh.exchange.stl.export_stl_ascii(mesh)
        body = body.split("\n", 1)[1].rsplit("endsolid", 1)[0]  # facets only
        chunks.append(f"solid {name}\n{body}endsolid {name}\n")
    return "".join(chunks)


def obj_text(parts: list[tuple[str, trimesh.Trimesh]]) -> str:
    """Wavefront OBJ with one named object (``o``) per body."""
    group = trimesh.Scene()
    for name, mesh in parts:
        group.add_geometry(mesh, geom_name=name)
    return group.export(file_type="obj")


def folder_files(scene: Scene) -> dict[str, bytes | str]:
    """File name -> content of a folder export: one binary STL per body and ``scene.yaml``,
    the scene with each body a mesh obstacle of its own (clearance kept)."""
    spec = scene.spec.model_dump(mode="json", exclude_none=True)
    parts = bodies(scene)
    clearance = {name: c for (name, _), c in zip(parts, _clearances(scene), strict=True)}
    files: dict[str, bytes | str] = {f"{name}.stl": mesh.export(file_type="stl")
                                     for name, mesh in parts}  # fmt: skip
    spec["obstacles"] = [{"type": "mesh", "name": name, "file": f"{name}.stl",
                          **({"clearance": clearance[name]} if clearance[name] else {})}
                         for name, _ in parts]  # fmt: skip
    spec["description"] = f"{spec.get('description', '')} (exported by fpro scene export: " \
        "one mesh per obstacle)".strip()
    files["scene.yaml"] = yaml.safe_dump(spec, sort_keys=False)
    return files


def _clearances(scene: Scene) -> list[float]:
    """The clearance of each body's obstacle, in the order of :func:`scene_meshes`."""
    out: list[float] = []
    for i, ob in enumerate(scene.spec.obstacles):
        owned = sum(owner == i for owner in scene.mesh_obstacles)
        out += [float(getattr(ob, "clearance", 0.0) or 0.0)] * (owned or 1)
    return out


def scene_mesh(scene: Scene) -> trimesh.Trimesh:
    """Every obstacle (without clearance) concatenated into one mesh, mm (for views and
    bounds; exports keep the bodies apart)."""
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
    if fmt is not None:
        parts = bodies(scene)
        if fmt == "ply" and len(parts) > 1:
            raise InputError(f"a PLY file holds one body and the scene has {len(parts)}: use "
                             ".stl or .obj (one named body each) or a folder",
                             field="--out", value=str(mesh_path))  # fmt: skip
        if Path(mesh_path).exists() and (fmt == "dir") != Path(mesh_path).is_dir():  # type: ignore[arg-type]
            raise InputError("exists and is a " + ("file" if fmt == "dir" else "folder"),
                             field="--out", value=str(mesh_path))  # fmt: skip
    if fmt == "dir":
        files = folder_files(scene)  # everything rendered before the first write
        for name, data in files.items():
            target = Path(mesh_path) / name  # type: ignore[arg-type]
            if isinstance(data, str):
                atomic_write_text(target, data)
            else:
                atomic_write_bytes(target, data)
    elif fmt is not None:
        data = {"stl": stl_text, "obj": obj_text}[fmt](parts) if fmt != "ply" \
            else parts[0][1].export(file_type="ply")
        atomic_write_bytes(mesh_path, data if isinstance(data, bytes) else data.encode())  # type: ignore[arg-type]
    if ports_path is not None:
        atomic_write_json(ports_path, ports_document(scene))

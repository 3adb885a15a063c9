"""Mesh and CAD obstacles placed in the scene: units, STEP/IGES assemblies, size checks.

A ``mesh`` obstacle is read by :func:`fpro.scene.meshes.load_mesh` after its ``units``
are folded into its scale; a ``cad`` obstacle (or a ``mesh`` whose file is STEP/IGES)
is read through OpenCASCADE (:mod:`fpro.cad.read`) into one :class:`MeshBody` per solid.
Every body is then checked against the voxel size and the bounds (docs/scene-format.md).
"""

from __future__ import annotations

import hashlib
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from fpro.errors import InputError
from fpro.scene.meshes import MeshBody, load_mesh
from fpro.scene.model import (
    CAD_SUFFIXES,
    LENGTH_UNITS_MM,
    CadObstacle,
    MeshObstacle,
    SceneSpec,
)

#: Relative mismatch above which a file's declared unit and ``units:`` disagree.
_UNIT_RTOL = 1e-6


@dataclass(frozen=True, eq=False)
class PlacedBody:
    """A mesh body with the name it goes by and the index of its scene obstacle."""

    body: MeshBody
    name: str
    obstacle: int


def is_cad(ob: MeshObstacle | CadObstacle) -> bool:
    """Whether the obstacle's file is read through OpenCASCADE."""
    return isinstance(ob, CadObstacle) or Path(ob.file).suffix.lower() in CAD_SUFFIXES


def place_bodies(ob: MeshObstacle | CadObstacle, index: int, spec: SceneSpec, base_dir: Path,
                 *, file: str) -> list[PlacedBody]:  # fmt: skip
    """The bodies of obstacle ``index`` in world mm, each size-checked (warnings)."""
    where = f"obstacles[{index}]"
    if is_cad(ob):
        placed = _cad_bodies(ob, index, base_dir, file=file, field=where)
    else:
        scaled = ob.model_copy(update={"scale": ob.scale_mm})
        body = load_mesh(scaled, base_dir, file=file, field=where)
        placed = [PlacedBody(body, ob.name or ob.file, index)]
    for item in placed:
        _check_size(item, spec, file=file, field=where)
    return placed


def _cad_bodies(ob: MeshObstacle | CadObstacle, index: int, base_dir: Path, *, file: str,
                field: str) -> list[PlacedBody]:  # fmt: skip
    from fpro.cad import occ
    from fpro.cad.read import read_parts

    path = Path(ob.file) if Path(ob.file).is_absolute() else base_dir / ob.file
    if not path.is_file():
        raise InputError("CAD file not found", file=file, field=f"{field}.file", value=ob.file)
    if path.suffix.lower() not in CAD_SUFFIXES:
        raise InputError(f"CAD files end in {', '.join(CAD_SUFFIXES)}", file=file,
                         field=f"{field}.file", value=ob.file)  # fmt: skip
    occ.require()
    unit_factor = _unit_factor(ob, path, file=file, field=field)
    scale = np.broadcast_to(np.asarray(ob.scale, dtype=np.float64), 3)
    tolerance = getattr(ob, "tolerance", CadObstacle.model_fields["tolerance"].default)
    angular = getattr(ob, "angular_tolerance_deg",
                      CadObstacle.model_fields["angular_tolerance_deg"].default)  # fmt: skip
    try:
        parts = read_parts(path, tolerance=tolerance / float(scale.max()),
                           angular_tolerance_deg=angular, scale=unit_factor)  # fmt: skip
    except InputError as exc:
        raise InputError(exc.reason, file=file, field=f"{field}.file", value=ob.file) from None
    transform = np.eye(4)
    transform[:3, :3] = ob.rotation() @ np.diag(scale)
    transform[:3, 3] = ob.position
    digest = hashlib.sha256(path.read_bytes())
    digest.update(f"{tolerance}|{angular}|{unit_factor}".encode())
    out = []
    for part in parts:
        mesh = trimesh.Trimesh(part.vertices, part.faces, process=True)
        mesh.apply_transform(transform)
        name = f"{ob.name}/{part.name}" if ob.name else part.name
        body = MeshBody(mesh, f"{ob.file}#{part.name}", ob.clearance,
                        digest.hexdigest() + part.name)  # fmt: skip
        out.append(PlacedBody(body, name, index))
    return out


def _unit_factor(ob: MeshObstacle | CadObstacle, path: Path, *, file: str, field: str) -> float:
    """Extra factor on OCC's mm: 1 unless ``units`` overrides the file's declared unit."""
    from fpro.cad import occ

    if isinstance(ob, MeshObstacle):
        given = ob.units if ob.units != "mm" else None  # mesh's default is no override
    else:
        given = ob.units
    if given is None:
        return 1.0
    declared = occ.declared_unit_mm(path)
    if declared is None:
        raise InputError("this file declares no unit that can be overridden; remove units",
                         file=file, field=f"{field}.units", value=given)  # fmt: skip
    wanted = LENGTH_UNITS_MM[given]
    if abs(wanted / declared - 1.0) > _UNIT_RTOL:
        warnings.warn(
            f"{file}: {field}.units = {given!r}: {ob.file} declares {declared:g} mm per unit; "
            f"read as {given} as told", stacklevel=4)  # fmt: skip
    return wanted / declared


def _check_size(item: PlacedBody, spec: SceneSpec, *, file: str, field: str) -> None:
    """Warn when a part is smaller than a voxel, larger than the bounds, or outside them
    (the usual sign of a file drawn in another unit)."""
    lo, hi = item.body.mesh.bounds
    size = hi - lo
    b_lo, b_hi = np.array(spec.bounds.min), np.array(spec.bounds.max)
    label = f"{file}: {field} ({item.name})"
    if size.max() < spec.resolution:
        warnings.warn(f"{label} is {size.max():.3g} mm across, smaller than a voxel "
                      f"({spec.resolution:g} mm): check its units (mm, m, inch)",
                      stacklevel=3)  # fmt: skip
    elif np.any(size > b_hi - b_lo):
        warnings.warn(f"{label} is {np.round(size, 1).tolist()} mm, larger than the bounds "
                      f"{np.round(b_hi - b_lo, 1).tolist()} mm: check its units (mm, m, inch)",
                      stacklevel=3)  # fmt: skip
    elif np.any(hi < b_lo) or np.any(lo > b_hi):
        warnings.warn(f"{label} lies wholly outside the bounds", stacklevel=3)

"""Load a scene (built-in name, YAML or JSON file, or a dict) into a checked :class:`Scene`."""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from functools import cached_property
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from pydantic import ValidationError

from fpro.errors import InputError
from fpro.io import input_error, load_yaml, read_mapping, yaml_problem
from fpro.scene.cad import place_bodies
from fpro.scene.extends import resolve_extends
from fpro.scene.meshes import MeshBody, mesh_distance
from fpro.scene.model import CadObstacle, ManufacturingSpec, MeshObstacle, SceneSpec
from fpro.scene.primitives import (
    AnalyticObstacle,
    PrimitiveTable,
    pack_primitives,
    primitive_distance,
)

_SUFFIXES = (".yaml", ".yml", ".json")



#: Manufacturing settings that the learning environment never reads (the closure's torsion
#: cone, the die program's chatter thresholds): a policy trained before they existed, or
#: with other values, routes the same task. Paths into ``ManufacturingSpec``'s dump.
ROUTER_ONLY_SETTINGS = (("torsion_ratio_max",), ("axes", "chatter"))


def _policy_manufacturing(spec: Any) -> dict[str, Any]:
    """``spec``'s settings as JSON, less ``ROUTER_ONLY_SETTINGS``."""
    dump = spec.model_dump(mode="json")
    for path in ROUTER_ONLY_SETTINGS:
        parent = dump
        for key in path[:-1]:
            parent = parent.get(key, {})
        parent.pop(path[-1], None)
    return dump


@dataclass(frozen=True, eq=False)
class Port:
    """A pipe end: ``direction`` (unit) points out of the part into free space."""

    name: str
    position: np.ndarray  # (3,) float64, mm
    direction: np.ndarray  # (3,) unit
    diameter: float


#: Band (in voxels beyond the pipe radius) inside which a delivered pipe's clearance is
#: recomputed against the exact obstacle geometry (``Scene.exact_clearance``).
EXACT_BAND_VOXELS = 4


@dataclass(frozen=True, eq=False)
class PipeTask:
    """A routing task: a pipe from ``start`` (leaving along its direction) to ``target``
    (entering against its direction)."""

    name: str
    start: Port
    target: Port
    diameter: float
    clearance: float

    @property
    def radius(self) -> float:
        """Collision radius of the pipe axis: diameter/2 + clearance."""
        return self.diameter / 2 + self.clearance

    @property
    def port_distance(self) -> float:
        """Straight-line distance between the two ports, mm."""
        return float(np.linalg.norm(self.target.position - self.start.position))


@dataclass(eq=False)
class Scene:
    """A validated scene. ``source`` is the file (or ``builtin:NAME``) it came from.

    ``meshes`` holds every mesh and CAD body (one per solid of a CAD assembly);
    ``mesh_names[i]`` is body i's name and ``mesh_obstacles[i]`` the index of the
    obstacle in ``spec.obstacles`` it came from.
    """

    spec: SceneSpec
    source: str
    meshes: list[MeshBody]
    ports: dict[str, Port]
    tasks: dict[str, PipeTask]
    digest: str = field(repr=False)
    mesh_names: list[str] = field(default_factory=list)
    mesh_obstacles: list[int] = field(default_factory=list)

    @property
    def name(self) -> str:
        return self.spec.name

    def exact_clearance(self, points: np.ndarray, radius: float, field: Any) -> float:
        """The smallest exact clearance (mm) of a tube of axis ``points`` (M, 3) and collision
        radius ``radius``: :meth:`exact_distance` minus the radius, evaluated only where
        the collision ``field`` puts a point within ``radius`` + :data:`EXACT_BAND_VOXELS`
        voxels of an obstacle (the field is exact near surfaces and never off by more
        than a voxel or two beyond: docs/benchmarks.md), so a pipe is checked in seconds
        instead of a minute. ``inf`` when no point comes that near."""
        pts = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
        band = EXACT_BAND_VOXELS * float(self.spec.resolution)
        near = np.asarray(field.distance(pts)) < radius + band
        if not near.any():
            return float("inf")
        return float(self.exact_distance(pts[near]).min()) - radius

    def task_fingerprint(self, name: str) -> str:
        """A digest of what a policy for task ``name`` depends on: its ports (positions,
        directions), diameter and clearance, and the scene's manufacturing settings but
        those only the router and the die program read (``ROUTER_ONLY_SETTINGS``). Two
        tasks with the same fingerprint are the same routing problem up to obstacles."""
        task = self.tasks[name]
        content = {
            "start": [task.start.position.tolist(), task.start.direction.tolist()],
            "target": [task.target.position.tolist(), task.target.direction.tolist()],
            "diameter": task.diameter, "clearance": task.clearance,
            "manufacturing": _policy_manufacturing(self.spec.manufacturing),
        }  # fmt: skip
        return hashlib.sha256(json.dumps(content, sort_keys=True).encode()).hexdigest()[:16]

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(lo (3,), hi (3,)) corners of the routing box, mm."""
        return np.array(self.spec.bounds.min), np.array(self.spec.bounds.max)

    @property
    def resolution(self) -> float:
        return self.spec.resolution

    @property
    def obstacles(self) -> list[Any]:
        return list(self.spec.obstacles)

    @property
    def manufacturing(self) -> ManufacturingSpec:
        return self.spec.manufacturing

    @cached_property
    def primitives(self) -> PrimitiveTable:
        """The analytic obstacles, packed for the compiled kernels."""
        return pack_primitives(self.analytic_obstacles)

    @property
    def analytic_obstacles(self) -> list[AnalyticObstacle]:
        return [ob for ob in self.spec.obstacles
                if not isinstance(ob, MeshObstacle | CadObstacle)]  # fmt: skip

    def exact_distance(self, points: np.ndarray, *, walls: bool = True) -> np.ndarray:
        """Signed distance (M,) of points (M, 3) to the obstacles (each inflated by its
        clearance), computed exactly rather than from the field grid; with ``walls`` the
        bounds are obstacles too (negative outside). Slower than the field: for checks."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        d = primitive_distance(self.primitives, pts)
        for body in self.meshes:
            d = np.minimum(d, mesh_distance(body, pts) - body.clearance)
        if walls:
            lo, hi = self.bounds
            d = np.minimum(d, box_inside_distance(pts, lo, hi))
        return d


def box_inside_distance(points: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Signed distance to the outside of the box [lo, hi]: positive inside, negative out."""
    inside = np.minimum(points - lo, hi - points)
    outside = np.linalg.norm(np.maximum(-inside, 0.0), axis=-1)
    return np.where(outside > 0, -outside, inside.min(axis=-1))


def builtin_names() -> list[str]:
    """Names of the scenes shipped with fpro."""
    folder = resources.files("fpro.scene") / "builtin"
    return sorted(p.name.rsplit(".", 1)[0] for p in folder.iterdir() if p.name.endswith(".yaml"))


def _read(source: str | Path) -> tuple[Any, str, Path]:
    """Parsed file content, the label used in messages and the folder meshes are relative to."""
    text_source = str(source)
    is_name = (
        isinstance(source, str) and "/" not in text_source and not text_source.endswith(_SUFFIXES)
    )
    if is_name:
        if text_source not in builtin_names():
            raise InputError(
                f"no such built-in scene (built-in: {', '.join(builtin_names())}) "
                "and not a .yaml/.yml/.json file",
                field="scene",
                value=text_source,
            )
        res = resources.files("fpro.scene") / "builtin" / f"{text_source}.yaml"
        with resources.as_file(res) as path:
            return read_mapping(path), f"builtin:{source}", path.parent
    path = Path(source)
    if path.suffix.lower() not in _SUFFIXES:
        raise InputError("scene files end in .yaml, .yml or .json", field="scene", value=str(path))
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError("scene file not found", field="scene", value=str(path)) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read scene file: {exc}", file=path) from None
    try:
        data = json.loads(text) if path.suffix.lower() == ".json" else load_yaml(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"not valid JSON: {_one_line(exc)}", file=path) from None
    except yaml.YAMLError as exc:
        raise InputError(f"not valid YAML{yaml_problem(exc)}", file=path) from None
    return data, str(path), path.parent


def _one_line(exc: Exception) -> str:
    return " ".join(str(exc).split())


def load_scene(source: str | Path) -> Scene:
    """Load and check a scene: a built-in name (``"aeroengine"``, ``"simple"``) or a path to
    a .yaml/.yml/.json file. Raises :class:`InputError` naming file, field and value."""
    data, label, base = _read(source)
    return scene_from_dict(data, file=label, base_dir=base)


def scene_from_dict(data: Any, *, file: str = "<dict>", base_dir: str | Path = ".") -> Scene:
    """Validate a parsed scene document (as from YAML) and build the :class:`Scene`."""
    if not isinstance(data, dict):
        raise InputError("a scene must be a mapping of keys", file=file, value=type(data).__name__)
    data = resolve_extends(data, file=file, base_dir=Path(base_dir), read=_read)
    try:
        spec = SceneSpec.model_validate(data)
    except ValidationError as exc:
        raise input_error(exc, file=file, data=data) from None
    return build_scene(spec, file=file, base_dir=Path(base_dir))


def build_scene(spec: SceneSpec, *, file: str = "<scene>", base_dir: Path = Path(".")) -> Scene:
    """Check the cross references of a validated spec and build the :class:`Scene`."""
    _unique(spec.obstacles, "obstacles", file)
    _unique(spec.ports, "ports", file)
    _unique(spec.pipes, "pipes", file)
    meshes: list[MeshBody] = []
    names: list[str] = []
    owners: list[int] = []
    digest = hashlib.sha256(json.dumps(spec.model_dump(mode="json"), sort_keys=True).encode())
    for i, ob in enumerate(spec.obstacles):
        if isinstance(ob, MeshObstacle | CadObstacle):
            for placed in place_bodies(ob, i, spec, base_dir, file=file):
                digest.update(placed.body.digest.encode())
                meshes.append(placed.body)
                names.append(placed.name)
                owners.append(placed.obstacle)
    ports = {
        p.name: Port(
            p.name,
            np.array(p.position, dtype=np.float64),
            np.array(p.direction, dtype=np.float64),
            float(p.diameter),
        )
        for p in spec.ports
    }
    tasks: dict[str, PipeTask] = {}
    for i, pipe in enumerate(spec.pipes):
        for end in ("start", "target"):
            name = getattr(pipe, end)
            if name not in ports:
                raise InputError(
                    f"no port of that name (ports: {', '.join(ports) or 'none'})",
                    file=file,
                    field=f"pipes[{i}].{end}",
                    value=name,
                )
        tasks[pipe.name] = PipeTask(
            pipe.name, ports[pipe.start], ports[pipe.target], pipe.diameter, pipe.clearance
        )
    scene = Scene(spec, file, meshes, ports, tasks, digest.hexdigest(), names, owners)
    _check_ports(scene, file)
    return scene


def _unique(items: list[Any], key: str, file: str) -> None:
    seen: set[str] = set()
    for i, item in enumerate(items):
        if item.name is None:
            continue
        if item.name in seen:
            raise InputError("duplicate name", file=file, field=f"{key}[{i}].name", value=item.name)
        seen.add(item.name)


def _check_ports(scene: Scene, file: str) -> None:
    """Every port lies inside the bounds and outside every obstacle (clearance aside)."""
    if not scene.ports:
        return
    lo, hi = scene.bounds
    positions = np.array([p.position for p in scene.ports.values()])
    outside = np.any((positions < lo) | (positions > hi), axis=1)
    if outside.any():
        i = int(np.argmax(outside))
        raise InputError(
            f"port lies outside the bounds {lo.tolist()}..{hi.tolist()}",
            file=file,
            field=f"ports[{i}].position",
            value=list(scene.spec.ports[i].position),
        )
    bare = pack_primitives(
        [ob.model_copy(update={"clearance": 0.0}) for ob in scene.analytic_obstacles]
    )
    d = primitive_distance(bare, positions)
    for body in scene.meshes:
        d = np.minimum(d, mesh_distance(body, positions))
    if (d < 0).any():
        i = int(np.argmax(d < 0))
        raise InputError(
            f"port lies inside an obstacle ({-d[i]:.1f} mm deep)",
            file=file,
            field=f"ports[{i}].position",
            value=list(scene.spec.ports[i].position),
        )

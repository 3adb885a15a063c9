"""Triangle meshes of the obstacles (trimesh), for export, viewing and reference checks."""

from __future__ import annotations

import numpy as np
import trimesh

from fpro.scene.loader import Scene
from fpro.scene.model import (
    BoxObstacle,
    CadObstacle,
    CapsuleObstacle,
    ConeObstacle,
    CylinderObstacle,
    MeshObstacle,
    RevolveObstacle,
    SphereObstacle,
    TorusObstacle,
)
from fpro.scene.primitives import AnalyticObstacle

#: Facets around a circle; the chord error is r (1 - cos(pi / SECTIONS)), 0.1 % of r at 64.
SECTIONS = 64


def _pose(ob: AnalyticObstacle) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3] = ob.rotation()
    m[:3, 3] = ob.position
    return m


def _revolved(stations: list[tuple[float, float]], sections: int) -> trimesh.Trimesh:
    """Closed solid of revolution about local z from [z, r] stations."""
    z0, zn = stations[0][0], stations[-1][0]
    outline = [(0.0, z0), *[(r, z) for z, r in stations], (0.0, zn), (0.0, z0)]
    return trimesh.creation.revolve(np.array(outline), sections=sections)


def obstacle_mesh(ob: AnalyticObstacle, sections: int = SECTIONS) -> trimesh.Trimesh:
    """A closed triangle mesh of one analytic obstacle (clearance not included)."""
    if isinstance(ob, BoxObstacle):
        mesh = trimesh.creation.box(extents=ob.size)
    elif isinstance(ob, SphereObstacle):
        mesh = trimesh.creation.icosphere(subdivisions=4, radius=ob.radius)
    elif isinstance(ob, CylinderObstacle):
        mesh = trimesh.creation.cylinder(radius=ob.radius, height=ob.length, sections=sections)
    elif isinstance(ob, ConeObstacle):
        h = ob.length / 2
        mesh = _revolved([(-h, ob.radius_start), (h, ob.radius_end)], sections)
    elif isinstance(ob, RevolveObstacle):
        mesh = _revolved(list(ob.profile), sections)
    elif isinstance(ob, TorusObstacle):
        mesh = trimesh.creation.torus(
            ob.major_radius, ob.minor_radius, major_sections=sections, minor_sections=sections // 2
        )
    elif isinstance(ob, CapsuleObstacle):
        mesh = trimesh.creation.capsule(
            height=ob.length, radius=ob.radius, count=[sections, sections]
        )
    else:
        raise TypeError(f"not an analytic obstacle: {type(ob).__name__}")
    mesh.apply_transform(_pose(ob))
    return mesh


def scene_meshes(scene: Scene, sections: int = SECTIONS) -> list[tuple[str, trimesh.Trimesh]]:
    """(label, mesh) of every obstacle, in file order; labels are names or ``obstacles[i]``
    (a CAD assembly gives one entry per solid, labelled with the solid's name)."""
    out = []
    for i, ob in enumerate(scene.spec.obstacles):
        if isinstance(ob, MeshObstacle | CadObstacle):
            out += [(name, body.mesh) for body, name, owner in
                    zip(scene.meshes, scene.mesh_names, scene.mesh_obstacles, strict=True)
                    if owner == i]  # fmt: skip
        else:
            out.append((ob.name or f"obstacles[{i}]", obstacle_mesh(ob, sections)))
    return out

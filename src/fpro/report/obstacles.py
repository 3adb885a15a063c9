"""Display meshes of a scene: obstacles (from their analytic shape or CAD mesh) and port cones.

For drawing only, never for collision tests (the collision field does those): shapes are
tessellated coarsely and CAD meshes are thinned to MAX_MESH_FACES, so an HTML report stays
a few MB.
"""

from __future__ import annotations

import numpy as np
import trimesh
from trimesh import creation

from fpro.scene import Scene
from fpro.scene.tessellate import scene_meshes

#: Segments around each round shape (fewer across a torus tube and along a capsule cap).
SECTIONS = 24
#: A CAD mesh with more faces than this is thinned (vertex clustering) for display.
MAX_MESH_FACES = 20_000
#: Port cones: length and base radius in port diameters.
PORT_CONE_LENGTH = 2.0
PORT_CONE_RADIUS = 0.6
#: Vertex-clustering cells grow by this factor until the face budget is met.
_PITCH_GROWTH = 1.4


def obstacle_meshes(scene: Scene, sections: int = SECTIONS,
                    max_faces: int = MAX_MESH_FACES) -> list[tuple[str, trimesh.Trimesh]]:
    """(label, world-space mesh) of every obstacle, in scene order (the scene's own
    tessellation, coarser, with CAD meshes thinned to ``max_faces``)."""
    return [(label, decimate(mesh, max_faces)) for label, mesh in scene_meshes(scene, sections)]


def port_cones(scene: Scene) -> list[tuple[str, trimesh.Trimesh]]:
    """(port name, cone) per port: base on the port, tip along its direction (out of the
    part, into free space), sized by the port diameter."""
    out = []
    for name, port in scene.ports.items():
        length = PORT_CONE_LENGTH * port.diameter
        cone = creation.cone(radius=PORT_CONE_RADIUS * port.diameter, height=length,
                             sections=SECTIONS)  # base at z = 0, tip at z = height
        transform = np.eye(4)
        transform[:3, :3] = _rotation_z_to(port.direction)
        transform[:3, 3] = port.position
        cone.apply_transform(transform)
        out.append((name, cone))
    return out


def _rotation_z_to(direction: np.ndarray) -> np.ndarray:
    return trimesh.geometry.align_vectors([0.0, 0.0, 1.0], direction)[:3, :3]


def decimate(mesh: trimesh.Trimesh, max_faces: int) -> trimesh.Trimesh:
    """``mesh`` with at most ``max_faces`` faces, by vertex clustering on a growing grid.

    Hand-written because trimesh's quadric decimation needs an extra package
    (fast_simplification) and a display mesh needs no more than this: vertices in one cell
    merge to their mean, faces that collapse are dropped. The shape moves by less than a
    cell diagonal.
    """
    if len(mesh.faces) <= max_faces:
        return mesh
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces)
    lo = vertices.min(axis=0)
    pitch = float(np.max(np.ptp(vertices, axis=0))) / np.sqrt(max_faces / 2.0)
    while True:
        cell = np.floor((vertices - lo) / pitch).astype(np.int64)
        _, inverse, counts = np.unique(cell, axis=0, return_inverse=True, return_counts=True)
        inverse = inverse.reshape(-1)
        merged = np.stack([np.bincount(inverse, weights=vertices[:, a]) for a in range(3)],
                          axis=1) / counts[:, None]
        f = inverse[faces]
        f = f[(f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])]
        _, first = np.unique(np.sort(f, axis=1), axis=0, return_index=True)
        f = f[np.sort(first)]
        if len(f) <= max_faces:
            return trimesh.Trimesh(merged, f, process=False)
        pitch *= _PITCH_GROWTH

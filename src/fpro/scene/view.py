"""Interactive 3D view of a scene (plotly, one self-contained HTML file)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import plotly.graph_objects as go

from fpro.io import atomic_write_text
from fpro.scene.loader import Scene
from fpro.scene.tessellate import scene_meshes

VIEW_SECTIONS = 48
ARROW_MM = 60.0


def scene_figure(scene: Scene) -> go.Figure:
    """Obstacles (grey meshes), ports (arrows along their directions) and tasks (dashed
    lines from start to target port)."""
    fig = go.Figure()
    for label, mesh in scene_meshes(scene, VIEW_SECTIONS):
        v, f = mesh.vertices, mesh.faces
        fig.add_trace(
            go.Mesh3d(
                x=v[:, 0],
                y=v[:, 1],
                z=v[:, 2],
                i=f[:, 0],
                j=f[:, 1],
                k=f[:, 2],
                name=label,
                color="lightsteelblue",
                opacity=0.6,
                flatshading=True,
                hovertext=label,
                hoverinfo="text",
                showlegend=False,
            )
        )
    if scene.ports:
        pos = np.array([p.position for p in scene.ports.values()])
        vec = np.array([p.direction for p in scene.ports.values()]) * ARROW_MM
        fig.add_trace(
            go.Cone(
                x=pos[:, 0],
                y=pos[:, 1],
                z=pos[:, 2],
                u=vec[:, 0],
                v=vec[:, 1],
                w=vec[:, 2],
                anchor="tail",
                sizemode="absolute",
                sizeref=ARROW_MM / 2,
                showscale=False,
                colorscale=[[0, "crimson"], [1, "crimson"]],
                name="port directions",
            )
        )
        fig.add_trace(
            go.Scatter3d(
                x=pos[:, 0],
                y=pos[:, 1],
                z=pos[:, 2],
                mode="markers+text",
                text=list(scene.ports),
                marker={"size": 4, "color": "crimson"},
                name="ports",
            )
        )
    for task in scene.tasks.values():
        a, b = task.start.position, task.target.position
        fig.add_trace(
            go.Scatter3d(
                x=[a[0], b[0]],
                y=[a[1], b[1]],
                z=[a[2], b[2]],
                mode="lines",
                line={"dash": "dash", "width": 4},
                name=f"{task.name}: {task.start.name} -> "
                f"{task.target.name} ({task.port_distance:.0f} mm)",
            )
        )
    lo, hi = scene.bounds
    fig.update_layout(
        title=f"{scene.name}: {len(scene.obstacles)} obstacles, {len(scene.tasks)} tasks (mm)",
        scene={
            "aspectmode": "data",
            "xaxis": {"range": [lo[0], hi[0]], "title": "x"},
            "yaxis": {"range": [lo[1], hi[1]], "title": "y"},
            "zaxis": {"range": [lo[2], hi[2]], "title": "z"},
        },
        legend={"itemsizing": "constant"},
    )
    return fig


def write_scene_html(scene: Scene, path: str | Path) -> None:
    """Write the view as one self-contained HTML file (plotly.js embedded), atomically."""
    html = scene_figure(scene).to_html(include_plotlyjs=True, full_html=True)
    atomic_write_text(path, html)

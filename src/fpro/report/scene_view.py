"""Interactive 3D view of a scene (``fpro scene show``): one self-contained HTML file.

Obstacles are drawn in named, coloured groups (legend entries that toggle them), ports as
cones with their names at the tip of an arrow along the port direction, each task as a
dashed line in its pipe's colour (:mod:`fpro.report.palette`, as in the report), the
scene's bounds as a wire box, all at true scale with the whole box in view.

An obstacle's group is its scene field ``group`` when the schema has one, else the first
word of its name (``flange-fan-rear`` → ``flange``; the solids of a CAD file, ``engine/casing``,
share their file's obstacle name), else its shape type.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import plotly.graph_objects as go

from fpro.io import atomic_write_text
from fpro.report.interactive import CAMERA_EYE, f32, mesh3d, true_scale_scene
from fpro.report.obstacles import obstacle_meshes, port_cones
from fpro.report.palette import LIMIT_COLOUR, PORT_COLOUR, group_colour, pipe_colours
from fpro.scene import Scene

#: Display meshes: segments around round shapes.
VIEW_SECTIONS = 48
OBSTACLE_OPACITY = 0.55
#: Length of the arrow from a port to its label, mm.
ARROW_MM = 60.0
VIEW_HEIGHT_PX = 860
#: Port labels: approximate size on screen (px per character, height) and the step by
#: which a label that would cover another moves up or down.
LABEL_CHAR_PX = 6.5
LABEL_HEIGHT_PX = 18.0
LABEL_STEP_PX = 18.0
_WORD = re.compile(r"[-_ ./]")


def obstacle_group(scene: Scene, index: int) -> str:
    """The group of obstacle ``index`` (see the module docstring)."""
    spec = scene.spec.obstacles[index]
    group = getattr(spec, "group", None)
    if isinstance(group, str) and group.strip():
        return group.strip()
    name = getattr(spec, "name", None)
    if isinstance(name, str) and name.strip():
        return _WORD.split(name.strip(), maxsplit=1)[0] or name.strip()
    return str(getattr(spec, "type", "obstacle"))


def _box_edges(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The 12 edges of the box as one polyline with NaN breaks, (n, 3)."""
    corners = np.array([[(hi if (k >> a) & 1 else lo)[a] for a in range(3)] for k in range(8)])
    edges = [(a, b) for a in range(8) for b in range(a + 1, 8) if bin(a ^ b).count("1") == 1]
    gap = np.full(3, np.nan)
    return np.array([p for a, b in edges for p in (corners[a], corners[b], gap)])


def _screen(points: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Rough screen positions (px, y up) of ``points`` seen from :data:`CAMERA_EYE`
    (orthographic, scaled as plotly's true-scale box at :data:`VIEW_HEIGHT_PX`)."""
    size = hi - lo
    unit = (points - (lo + hi) / 2) / size.max()  # the box as plotly draws it, centred
    eye = np.array([CAMERA_EYE[a] for a in "xyz"])
    view = -eye / np.linalg.norm(eye)
    right = np.cross(view, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, view)
    scale = 1.2 * VIEW_HEIGHT_PX / np.linalg.norm(eye)
    return scale * np.stack([unit @ right, unit @ up], axis=1)


def label_shifts(names: list[str], screen: np.ndarray) -> list[float]:
    """Vertical shift (px) of each label so that no two labels' boxes overlap on screen:
    labels are placed one by one, each moved by LABEL_STEP_PX steps, alternately up and
    down, until it is clear of those placed before."""
    placed: list[tuple[float, float, float, float]] = []
    shifts = []
    for name, (x, y) in zip(names, screen, strict=True):
        half_w, half_h = LABEL_CHAR_PX * len(name) / 2 + 4, LABEL_HEIGHT_PX / 2
        for k in range(40):
            dy = LABEL_STEP_PX * ((k + 1) // 2) * (1 if k % 2 else -1)
            box = (x - half_w, x + half_w, y + dy - half_h, y + dy + half_h)
            if not any(box[0] < b[1] and b[0] < box[1] and box[2] < b[3] and b[2] < box[3]
                       for b in placed):
                break
        placed.append(box)
        shifts.append(float(dy))
    return shifts


def scene_figure(scene: Scene) -> go.Figure:
    """The view: obstacle groups, ports with labels, tasks, bounds (see the module)."""
    fig = go.Figure()
    meshes = obstacle_meshes(scene, sections=VIEW_SECTIONS)
    groups = [obstacle_group(scene, i) for i in range(len(meshes))]
    order = list(dict.fromkeys(groups))
    counts = {g: groups.count(g) for g in order}
    seen: set[str] = set()
    for (label, mesh), group in zip(meshes, groups, strict=True):
        fig.add_trace(mesh3d(mesh, name=f"{group} ({counts[group]})", legendgroup=group,
                             showlegend=group not in seen,
                             color=group_colour(order.index(group)),
                             opacity=OBSTACLE_OPACITY, flatshading=True,
                             hovertext=f"{label} ({group})", hoverinfo="text"))
        seen.add(group)
    annotations = []
    for i, (name, cone) in enumerate(port_cones(scene)):
        port = scene.ports[name]
        tip = np.asarray(port.position) + ARROW_MM * np.asarray(port.direction)
        fig.add_trace(mesh3d(cone, name="ports", legendgroup="ports", showlegend=i == 0,
                             color=PORT_COLOUR, hovertext=f"port {name}", hoverinfo="text"))
        line = f32(np.array([port.position, tip]))
        fig.add_trace(go.Scatter3d(x=line[:, 0], y=line[:, 1], z=line[:, 2], mode="lines",
                                   line={"color": PORT_COLOUR, "width": 2}, legendgroup="ports",
                                   showlegend=False, hoverinfo="skip"))
        annotations.append({
            "x": float(tip[0]), "y": float(tip[1]), "z": float(tip[2]), "text": name,
            "showarrow": False, "font": {"size": 11, "color": "#111"},
            "bgcolor": "rgba(255,255,255,0.85)", "bordercolor": PORT_COLOUR, "borderpad": 2,
            "borderwidth": 1,
        })
    if annotations:
        lo, hi = (np.asarray(b, dtype=float) for b in scene.bounds)
        tips = np.array([[a["x"], a["y"], a["z"]] for a in annotations])
        shifts = label_shifts([a["text"] for a in annotations], _screen(tips, lo, hi))
        for annotation, dy in zip(annotations, shifts, strict=True):
            annotation["yshift"] = dy
    colours = pipe_colours(scene.tasks, list(scene.tasks))
    for task in scene.tasks.values():
        ends = f32(np.array([task.start.position, task.target.position]))
        fig.add_trace(go.Scatter3d(
            x=ends[:, 0], y=ends[:, 1], z=ends[:, 2], mode="lines",
            line={"dash": "dash", "width": 6, "color": colours[task.name]},
            name=f"{task.name}: {task.start.name} → {task.target.name} "
                 f"({task.port_distance:.0f} mm)"))  # fmt: skip
    lo, hi = scene.bounds
    box = f32(_box_edges(np.asarray(lo), np.asarray(hi)))
    fig.add_trace(go.Scatter3d(x=box[:, 0], y=box[:, 1], z=box[:, 2], mode="lines",
                               line={"color": LIMIT_COLOUR, "width": 2}, name="bounds",
                               hoverinfo="skip"))
    layout = true_scale_scene(lo, hi)
    layout["annotations"] = annotations
    fig.update_layout(
        title=f"{scene.name}: {len(scene.obstacles)} obstacles in {len(order)} groups, "
              f"{len(scene.ports)} ports, {len(scene.tasks)} tasks (true scale, mm)",
        scene=layout, height=VIEW_HEIGHT_PX, margin={"l": 0, "r": 0, "t": 40, "b": 0},
        legend={"itemsizing": "constant", "groupclick": "togglegroup"})
    return fig


def write_scene_html(scene: Scene, path: str | Path) -> None:
    """Write the view as one self-contained HTML file (plotly.js embedded), atomically."""
    html = scene_figure(scene).to_html(include_plotlyjs=True, full_html=True,
                                       config={"displaylogo": False, "responsive": True},
                                       default_width="100%")
    atomic_write_text(path, html)

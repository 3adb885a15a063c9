"""Tube surface around a sampled centre line (the pipe wall at its outer diameter)."""

from __future__ import annotations

import numpy as np
import trimesh
from numpy.typing import NDArray

MIN_SECTIONS = 3


def tube_mesh(
    xyz: NDArray[np.float64],
    normal: NDArray[np.float64],
    binormal: NDArray[np.float64],
    radius: float,
    sections: int = 24,
) -> trimesh.Trimesh:
    """Closed, outward-oriented tube: a ring of ``sections`` vertices per sample, end caps.

    Ring j of sample i is ``xyz[i] + radius (cos(phi_j) N_i + sin(phi_j) B_i)``; the frame
    comes from the integrator, so it is continuous even where kappa = 0.
    """
    if int(sections) != sections or sections < MIN_SECTIONS:
        raise ValueError(f"sections must be an integer >= {MIN_SECTIONS}, got {sections!r}")
    n, m = xyz.shape[0], int(sections)
    if n < 2:
        raise ValueError("a tube needs at least 2 samples")
    phi = 2.0 * np.pi * np.arange(m) / m
    ring = (np.cos(phi)[None, :, None] * normal[:, None, :]
            + np.sin(phi)[None, :, None] * binormal[:, None, :])
    vertices = np.concatenate([(xyz[:, None, :] + radius * ring).reshape(-1, 3),
                               xyz[[0, -1]]])
    i = np.arange(n - 1)[:, None]
    j = np.arange(m)[None, :]
    a = i * m + j
    b = i * m + (j + 1) % m
    c, d = a + m, b + m
    wall = np.concatenate([np.stack([a, b, d], -1).reshape(-1, 3),
                           np.stack([a, d, c], -1).reshape(-1, 3)])
    jj = np.arange(m)
    start_cap = np.stack([np.full(m, n * m), (jj + 1) % m, jj], -1)
    end_cap = np.stack([np.full(m, n * m + 1), (n - 1) * m + jj, (n - 1) * m + (jj + 1) % m], -1)
    faces = np.concatenate([wall, start_cap, end_cap])
    return trimesh.Trimesh(vertices=vertices, faces=faces, process=False)

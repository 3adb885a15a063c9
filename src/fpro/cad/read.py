"""CAD in: a STEP or IGES part or assembly as named, tessellated solids (mm).

Each solid of the file is one :class:`CadPart`, named after its instance in the assembly
or else its product (the STEP PRODUCT / IGES entity name); a product holding several
solids gives ``name#1``, ``name#2``...; an unnamed one takes the file's stem. A shape
with no solid (an open shell) is tessellated as it is and left to the mesh loader's
open-mesh handling.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from fpro.cad import occ
from fpro.errors import InputError


@dataclass(frozen=True, eq=False)
class CadPart:
    """One solid of a CAD file: its name and its triangle mesh in mm (file frame)."""

    name: str
    vertices: NDArray[np.float64]  # (V, 3) mm
    faces: NDArray[np.int64]  # (F, 3), outward


def read_parts(path: Path, *, tolerance: float = 0.1, angular_tolerance_deg: float = 20.0,
               scale: float = 1.0) -> list[CadPart]:  # fmt: skip
    """The solids of ``path`` tessellated within ``tolerance`` mm (chordal deviation) and
    ``angular_tolerance_deg``; coordinates in mm (the file's declared unit converted),
    times ``scale``. Raises :class:`InputError` for a file with no shapes."""
    named = occ.read_named_shapes(path)
    solids: list[tuple[str, object]] = []
    for name, shape in named:
        inner = occ.solids_of(shape)
        base = name or path.stem
        for k, solid in enumerate(inner, start=1):
            solids.append((base if len(inner) == 1 else f"{base}#{k}", solid))
    counts = Counter(name for name, _ in solids)
    seen: Counter[str] = Counter()
    parts = []
    for name, solid in solids:
        seen[name] += 1
        unique = name if counts[name] == 1 else f"{name}#{seen[name]}"
        # the mesh is cut at the scaled tolerance so the stated deviation holds in mm
        vertices, faces = occ.tessellate(solid, tolerance / scale,
                                         math.radians(angular_tolerance_deg))  # fmt: skip
        if len(faces):
            parts.append(CadPart(unique, vertices * scale, faces))
    if not parts:
        raise InputError("holds no surfaces to tessellate", file=path)
    return parts

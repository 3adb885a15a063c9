"""The machine's five axes (Section 2) and their units: ``Z`` pusher feed, ``X``/``Y`` die
translation, ``A``/``B`` die rotation (Eq. 9); angles are radians inside, degrees in files."""

from __future__ import annotations

import numpy as np

#: Axis name -> (unit inside, unit in files, factor inside -> files).
AXES: dict[str, tuple[str, str, float]] = {
    "z": ("mm", "mm", 1.0),
    "x": ("mm", "mm", 1.0),
    "y": ("mm", "mm", 1.0),
    "a": ("rad", "deg", float(np.degrees(1.0))),
    "b": ("rad", "deg", float(np.degrees(1.0))),
}

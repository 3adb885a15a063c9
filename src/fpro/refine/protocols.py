"""What the closure needs from a collision field (``fpro.scene.CollisionField`` has it)."""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import NDArray


class DistanceField(Protocol):
    """Signed distance to the nearest obstacle, negative inside (the scene's SDF)."""

    def distance(self, points: NDArray[np.float64]) -> NDArray[np.floating]:
        """Distances ``(M,)`` of the points ``(M, 3)`` in mm."""
        ...

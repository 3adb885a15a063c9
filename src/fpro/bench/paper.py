"""The paper's reported numbers (Tables 2-3, Section 4.2-4.3), for side-by-side tables.

Table 2 per pipe: (PL mm, collision-free, MVR %). Table 3 per method: (l_align, PL mm,
collisions out of 8, MVR %). The paper's Table 3 holds the RL methods; the Cartesian
routers' averages come from Table 2's last row (no l_align there). fpro's built-in
``aeroengine`` scene is a reconstruction of the paper's layout, not its exact geometry, so
the numbers are a reference, not a target.
"""

from __future__ import annotations

PIPES = tuple(f"Pipe-{i}" for i in range(1, 9))

TABLE2: dict[str, dict[str, tuple[float, bool, float]]] = {
    "fpro": dict(zip(PIPES, [
        (717.46, True, 0.0), (861.76, True, 0.0), (634.76, True, 0.0), (656.37, True, 0.0),
        (805.43, True, 0.0), (1025.77, True, 0.0), (742.25, True, 0.0), (1039.90, True, 0.0),
    ], strict=True)),
    "m-slpr": dict(zip(PIPES, [
        (681.05, True, 22.2), (849.98, True, 33.2), (598.66, True, 41.8), (561.45, False, 40.0),
        (810.49, True, 26.0), (1016.48, True, 19.8), (647.02, True, 35.8), (1177.39, True, 29.0),
    ], strict=True)),
    "slpr": dict(zip(PIPES, [
        (662.24, True, 69.0), (854.05, True, 57.8), (571.63, True, 58.6), (642.15, True, 77.2),
        (740.33, True, 49.0), (960.87, True, 58.8), (629.63, True, 50.0), (1076.85, True, 52.6),
    ], strict=True)),
}  # fmt: skip

#: Table 3 (and Table 2's averages for the Cartesian routers): l_align (None: not
#: reported), PL mm, collisions of 8 tasks, MVR %.
TABLE3: dict[str, tuple[float | None, float, int, float]] = {
    "td3": (0.476, 935.57, 0, 0.50),
    "sac": (0.617, 874.36, 3, 2.09),
    "ppg": (0.397, 849.75, 0, 0.14),
    "fpro-n": (0.140, 834.92, 0, 0.0),
    "fpro-r": (0.165, 834.91, 0, 0.0),
    "fpro": (0.084, 810.46, 0, 0.0),
    "m-slpr": (None, 792.82, 1, 31.0),
    "slpr": (None, 767.22, 0, 59.1),
}

#: The paper's names of the methods.
LABELS = {"fpro": "FPRO", "fpro-n": "FPRO-N", "fpro-r": "FPRO-R", "sac": "SAC", "td3": "TD3",
          "ppg": "PPG", "slpr": "SLPR", "m-slpr": "m-SLPR", "search": "search"}  # fmt: skip

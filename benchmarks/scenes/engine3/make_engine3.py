"""Generate the ``engine3`` benchmark scene: its STL meshes and ``engine3.yaml``.

A turbofan-like engine lying down: the engine axis is +y (intake lip at y = 0, exhaust
at y = 1760 mm), z up, x to the right. It differs from engine2 (axis +z) and from the
built-in ``aeroengine`` (axis +x, analytic primitives only). Angles below (``th``) are
positions around the axis, measured in the x-z plane from +x towards +z, in degrees
(90: top, 180: the -x side, 270: bottom).

Parts: one revolved casing mesh (intake lip, fan case r 500 with its rear flange, an
intermediate cone down to the core, compressor r 320, combustor r 340, turbine case
350 to 330, exhaust cone to r 220; four flange lips 16-20 mm thick); a chamfered
accessory gearbox under the core carrying the fuel pump (aft face), hydraulic pump
(-x face) and starter (front face); a chamfered pylon on top; an ellipsoidal oil tank
on the +x side with two brackets; a precooler at 165° with two tangential header
cylinders and a bracket; a fuel ring manifold at y = 1300 with five stubs to the casing
and an inlet fitting; a fan-case valve and a hydraulic block behind the fan case; four
hexagonal casing bosses. Analytic primitives: bleed valve and duct, harness ring with
clamps, a strut over the ring manifold with two legs, drain mast, rear mount beam and
links, and a fuel filter, its bracket and a hydraulic line bracket that block the
straight lines of E3-6 and E3-8. Eight pipe tasks E3-1 ... E3-8 (``TASKS``): one longer
than 1.5 m, two round the casing, a U-turn to an aft-facing boss; three tube sizes
(radius 11.5, 12.5, 14.5 mm).

Every body is built here from a few numbers, so ports are derived from the same
geometry as the meshes. The output is deterministic (no randomness, fixed tessellation):
running this script again rewrites byte-identical STL files and the same YAML.

    .venv/bin/python benchmarks/scenes/engine3/make_engine3.py

Meshes are written in engine coordinates (mm) and placed with the identity pose, except
``boss.stl``: one hexagonal boss, modelled once along its local z axis and placed four
times by ``position`` + ``axis`` in the YAML, two of them stretched along the axis by
``scale``.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import trimesh
from numpy.typing import ArrayLike

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the shared scene_kit
from scene_kit import direction, num, on_axis, revolved, union_disjoint, vec, write_scene, yaml_tail

HERE = Path(__file__).resolve().parent
PORT_OFFSET = 17.0  # port: this far out of the fitting face along the tube axis (mm)
Y = np.array([0.0, 1.0, 0.0])  # the engine axis


# --- small geometry helpers (engine axis = y) ------------------------------------------


def radial(th: float) -> np.ndarray:
    t = math.radians(th)
    return np.array([math.cos(t), 0.0, math.sin(t)])


def tangential(th: float) -> np.ndarray:
    t = math.radians(th)
    return np.array([-math.sin(t), 0.0, math.cos(t)])


def pol(r: float, th: float, y: float) -> np.ndarray:
    return r * radial(th) + y * Y


def tilted(th: float, tilt_deg: float) -> np.ndarray:
    """Radial at ``th`` tilted ``tilt_deg`` towards +y (aft)."""
    a = math.radians(tilt_deg)
    return math.cos(a) * radial(th) + math.sin(a) * Y


def chamfered_box(lo: ArrayLike, hi: ArrayLike, c: float) -> trimesh.Trimesh:
    """Axis-aligned box lo..hi with every edge chamfered by ``c`` (convex hull)."""
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    pts = []
    for xs, ys, zs in (
        ((x0, x1), (y0 + c, y1 - c), (z0 + c, z1 - c)),
        ((x0 + c, x1 - c), (y0, y1), (z0 + c, z1 - c)),
        ((x0 + c, x1 - c), (y0 + c, y1 - c), (z0, z1)),
    ):
        pts += [(x, y, z) for x in xs for y in ys for z in zs]
    mesh = trimesh.convex.convex_hull(np.array(pts, float))
    mesh.fix_normals()
    return mesh


def radial_box(
    r_center: float, th: float, y_center: float, size_r: float, size_y: float, size_t: float
) -> trimesh.Trimesh:
    """Box with its local x radial at ``th``, local y along the engine axis and local z
    tangential."""
    tf = trimesh.transformations.rotation_matrix(math.radians(-th), [0, 1, 0])
    tf[:3, 3] = pol(r_center, th, y_center)
    return trimesh.creation.box(extents=[size_r, size_y, size_t], transform=tf)


def rod(
    p0: ArrayLike, p1: ArrayLike, radius: float, count: tuple[int, int] = (16, 8)
) -> trimesh.Trimesh:
    """Capsule (bracket) from p0 to p1 (sphere centres)."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    length = float(np.linalg.norm(p1 - p0))
    caps = trimesh.creation.capsule(height=length, radius=radius, count=list(count))
    return on_axis(caps, (p1 - p0) / length, (p0 + p1) / 2)


def cyl(p0: ArrayLike, p1: ArrayLike, radius: float, sections: int = 32) -> trimesh.Trimesh:
    """Cylinder from p0 to p1 (end face centres)."""
    return trimesh.creation.cylinder(radius=radius, segment=[p0, p1], sections=sections)


# --- the engine ------------------------------------------------------------------------

# Casing profile (r, y): intake lip, fan case r 500, fan-case rear flange, intermediate
# cone down to the core, compressor r 320, flange, combustor r 340, flange, turbine case
# 350 -> 330, rear flange, exhaust cone to r 220; flanges as 12-25 mm lips, 16-20 mm thick.
CASING = [
    (0, 0),
    (470, 0),
    (500, 40),
    (500, 400),
    (525, 400),
    (525, 420),
    (500, 420),  # flange: fan case rear
    (320, 600),
    (320, 880),
    (342, 880),
    (342, 898),
    (340, 898),  # flange: compressor / combustor
    (340, 1120),
    (362, 1120),
    (362, 1138),
    (350, 1138),  # flange: combustor / turbine
    (330, 1480),
    (355, 1480),
    (355, 1496),
    (330, 1496),  # flange: turbine rear
    (220, 1760),
    (0, 1760),
]

#: Outer radius of the casing shell (y, r), flanges left out: for placing parts on it.
SHELL = [
    (0, 470),
    (40, 500),
    (420, 500),
    (600, 320),
    (880, 320),
    (898, 340),
    (1120, 340),
    (1138, 350),
    (1480, 330),
    (1496, 330),
    (1760, 220),
]


def casing_radius(y: float) -> float:
    """Outer radius of the casing shell at y, flanges ignored."""
    ys, rs = zip(*SHELL, strict=True)
    return float(np.interp(y, ys, rs))


# accessory gearbox under the core and pylon on top: chamfered boxes (lo, hi corners)
GEARBOX_LO, GEARBOX_HI, GEARBOX_C = (-170.0, 720.0, -540.0), (170.0, 1060.0, -200.0), 40.0
PYLON_LO, PYLON_HI, PYLON_C = (-70.0, 480.0, 280.0), (70.0, 880.0, 800.0), 25.0

# units on the gearbox faces: mounting flange centre; profiles (r, local z)
FUEL_PUMP_AT = np.array([80.0, 1060.0, -400.0])  # aft face, axis +y
HYD_PUMP_AT = np.array([-170.0, 880.0, -400.0])  # -x face, axis -x
STARTER_AT = np.array([60.0, 720.0, -440.0])  # front face, axis -y
PUMP_PROFILE = [(0, 0), (58, 0), (58, 14), (45, 14), (45, 112), (12, 112), (12, 127), (0, 127)]
HYD_PROFILE = [(0, 0), (55, 0), (55, 12), (45, 12), (45, 102), (12, 102), (12, 114), (0, 114)]
STARTER_PROFILE = [(0, 0), (60, 0), (60, 12), (50, 12), (50, 70), (25, 70), (25, 90), (0, 90)]

TANK_C, TANK_SEMI = np.array([430.0, 1000.0, 40.0]), (70.0, 150.0, 100.0)  # ellipsoid
PRECOOLER_TH, PRECOOLER_R, PRECOOLER_Y = 165.0, 450.0, 1000.0
PRECOOLER_SIZE = (80.0, 220.0, 220.0)  # radial, y, tangential
HEADER_R, HEADER_LEN, HEADER_DY = 25.0, 260.0, 115.0  # tangential headers at y -+ HEADER_DY
RING_Y, RING_R, RING_MINOR = 1300.0, 372.0, 10.0
RING_INLET_TH = 240.0
RING_INLET_DIR = 0.8 * radial(RING_INLET_TH) - 0.6 * Y
FAN_VALVE = dict(r=540.0, th=210.0, y=230.0, size=(90.0, 120.0, 100.0))  # size: r, y, t
HYD_BLOCK = dict(r=530.0, th=240.0, y=445.0, size=(100.0, 50.0, 90.0))
BLEED_TH, BLEED_R, BLEED_Y, BLEED_RADIUS = 45.0, 420.0, 820.0, 40.0
STRUT_TH, STRUT_R = 330.0, 500.0  # strut over the ring manifold, its middle at STRUT_R

# casing bosses: one hexagonal boss.stl, local z = boss axis, scaled along z where taller
BOSS_PROFILE = [(0, 0), (22, 0), (22, 30), (14, 30), (14, 50), (0, 50)]  # (r, local z)
#: name -> (th, y, tilt towards aft in degrees, z scale, sink into the casing shell in mm)
BOSSES = {
    "boss-ring-fwd": (330.0, 1180.0, 30.0, 1.0, 16.0),
    "boss-ring-aft": (330.0, 1420.0, -30.0, 1.0, 16.0),
    "boss-uturn": (45.0, 980.0, 60.0, 2.0, 40.0),
    "boss-cooling": (345.0, 1560.0, 20.0, 1.2, 14.0),
}


def boss_axis(name: str) -> np.ndarray:
    th, _, tilt, _, _ = BOSSES[name]
    return tilted(th, tilt)


def boss_base(name: str) -> np.ndarray:
    th, y, _, _, sink = BOSSES[name]
    return pol(casing_radius(y), th, y) - sink * boss_axis(name)


def boss_port(name: str) -> tuple[np.ndarray, np.ndarray]:
    height = BOSS_PROFILE[-1][1] * BOSSES[name][3]
    return boss_base(name) + (height + PORT_OFFSET) * boss_axis(name), boss_axis(name)


def build_meshes() -> dict[str, trimesh.Trimesh]:
    """File stem -> mesh (engine coordinates, except ``boss``: local)."""
    m: dict[str, trimesh.Trimesh] = {}
    m["casing"] = on_axis(revolved(CASING, sections=128), Y, [0, 0, 0])
    m["gearbox"] = chamfered_box(GEARBOX_LO, GEARBOX_HI, GEARBOX_C)
    m["pylon"] = chamfered_box(PYLON_LO, PYLON_HI, PYLON_C)
    m["fuel-pump"] = on_axis(revolved(PUMP_PROFILE), Y, FUEL_PUMP_AT)
    m["hydraulic-pump"] = on_axis(revolved(HYD_PROFILE), [-1, 0, 0], HYD_PUMP_AT)
    m["starter"] = on_axis(revolved(STARTER_PROFILE), -Y, STARTER_AT)

    tank = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
    tank.apply_scale(TANK_SEMI)
    tank.apply_translation(TANK_C)
    m["oil-tank"] = tank
    th_t = math.degrees(math.atan2(TANK_C[2], TANK_C[0]))
    m["oil-tank-brackets"] = union_disjoint(
        rod(pol(casing_radius(910) - 10, th_t, 910), pol(395, th_t, 910), 12),
        rod(pol(casing_radius(1090) - 10, th_t, 1090), pol(395, th_t, 1090), 12),
    )

    sr, sy, st = PRECOOLER_SIZE
    m["precooler"] = radial_box(PRECOOLER_R, PRECOOLER_TH, PRECOOLER_Y, sr, sy, st)
    t = tangential(PRECOOLER_TH)
    headers = []
    for s in (-1, 1):
        c = pol(PRECOOLER_R, PRECOOLER_TH, PRECOOLER_Y + s * HEADER_DY)
        headers.append(cyl(c - HEADER_LEN / 2 * t, c + HEADER_LEN / 2 * t, HEADER_R, 48))
    m["precooler-headers"] = union_disjoint(*headers)
    r_in = casing_radius(PRECOOLER_Y) - 10
    r_out = PRECOOLER_R - sr / 2 + 5
    m["precooler-bracket"] = radial_box(
        (r_in + r_out) / 2, PRECOOLER_TH, PRECOOLER_Y, r_out - r_in, 60, 30
    )

    ring = trimesh.creation.torus(RING_R, RING_MINOR, major_sections=128, minor_sections=12)
    m["ring-manifold"] = on_axis(ring, Y, [0, RING_Y, 0])
    r_c = casing_radius(RING_Y) - 10
    m["ring-manifold-stubs"] = union_disjoint(
        *(
            cyl(pol(r_c, th, RING_Y), pol(RING_R, th, RING_Y), 6, sections=16)
            for th in (0.0, 60.0, 120.0, 180.0, 300.0)
        )
    )
    c_in = pol(RING_R, RING_INLET_TH, RING_Y)
    m["ring-manifold-inlet"] = cyl(c_in, c_in + 45 * RING_INLET_DIR, 10, sections=24)

    fv, hb = FAN_VALVE, HYD_BLOCK
    m["fan-case-valve"] = radial_box(fv["r"], fv["th"], fv["y"], *fv["size"])
    m["hydraulic-block"] = radial_box(hb["r"], hb["th"], hb["y"], *hb["size"])

    m["boss"] = revolved(BOSS_PROFILE, sections=6)  # six sections: a hexagonal boss
    return m


# --- ports and tasks -------------------------------------------------------------------


def ports() -> dict[str, tuple[np.ndarray, np.ndarray]]:
    p: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    fv = FAN_VALVE
    p["fan-valve-out"] = (
        pol(fv["r"] + 15, fv["th"], fv["y"] + fv["size"][1] / 2 + PORT_OFFSET),
        Y.copy(),
    )
    p["cooling-in"] = boss_port("boss-cooling")
    p["tank-aft-out"] = (TANK_C + np.array([0, TANK_SEMI[1] + PORT_OFFSET, 0]), Y.copy())
    t = tangential(PRECOOLER_TH)
    hc_aft = pol(PRECOOLER_R, PRECOOLER_TH, PRECOOLER_Y + HEADER_DY)
    hc_fwd = pol(PRECOOLER_R, PRECOOLER_TH, PRECOOLER_Y - HEADER_DY)
    p["precooler-oil-in"] = (hc_aft + (HEADER_LEN / 2 + PORT_OFFSET) * t, t.copy())
    p["precooler-air-out"] = (hc_fwd - (HEADER_LEN / 2 + PORT_OFFSET) * t, -t)
    p["ring-tap-fwd"] = boss_port("boss-ring-fwd")
    p["ring-tap-aft"] = boss_port("boss-ring-aft")
    p["bleed-out"] = (
        pol(BLEED_R + BLEED_RADIUS + PORT_OFFSET, BLEED_TH, BLEED_Y),
        radial(BLEED_TH),
    )
    p["uturn-boss-in"] = boss_port("boss-uturn")
    p["tank-bottom-out"] = (
        TANK_C - np.array([0, 0, TANK_SEMI[2] + PORT_OFFSET]),
        np.array([0.0, 0, -1]),
    )
    # on the middle of the gearbox's lower +x chamfer face, along its normal
    n = np.array([1.0, 0, -1]) / math.sqrt(2)
    x1, z0, c = GEARBOX_HI[0], GEARBOX_LO[2], GEARBOX_C
    p["agb-oil-in"] = (np.array([x1 - c / 2, 950.0, z0 + c / 2]) + PORT_OFFSET * n, n)
    p["fuel-pump-out"] = (FUEL_PUMP_AT + (PUMP_PROFILE[-1][1] + PORT_OFFSET) * Y, Y.copy())
    c_in = pol(RING_R, RING_INLET_TH, RING_Y)
    p["ring-inlet"] = (c_in + (45 + PORT_OFFSET) * RING_INLET_DIR, RING_INLET_DIR.copy())
    p["starter-air-in"] = (STARTER_AT - (STARTER_PROFILE[-1][1] + PORT_OFFSET) * Y, -Y)
    minus_x = np.array([-1.0, 0, 0])
    p["hyd-pump-out"] = (HYD_PUMP_AT + (HYD_PROFILE[-1][1] + PORT_OFFSET) * minus_x, minus_x)
    hb = HYD_BLOCK
    p["hyd-block-in"] = (
        pol(hb["r"] + 10, hb["th"], hb["y"] + hb["size"][1] / 2 + PORT_OFFSET),
        Y.copy(),
    )
    return p


#: name, start, target, diameter, clearance, what it is
TASKS = [
    (
        "E3-1",
        "fan-valve-out",
        "cooling-in",
        25,
        0,
        "fan-case valve to exhaust cooling boss (long, >1.5 m)",
    ),
    (
        "E3-2",
        "tank-aft-out",
        "precooler-oil-in",
        25,
        2,
        "oil tank (+x) round the casing to the precooler (-x)",
    ),
    (
        "E3-3",
        "ring-tap-fwd",
        "ring-tap-aft",
        19,
        2,
        "short hop over the ring manifold under a strut",
    ),
    ("E3-4", "bleed-out", "uturn-boss-in", 25, 0, "bleed valve to an aft-facing boss (U-turn)"),
    ("E3-5", "tank-bottom-out", "agb-oil-in", 25, 0, "oil tank to the gearbox chamfer face"),
    ("E3-6", "fuel-pump-out", "ring-inlet", 19, 2, "fuel pump to the ring manifold inlet"),
    (
        "E3-7",
        "precooler-air-out",
        "starter-air-in",
        25,
        0,
        "precooler air round the casing to the starter",
    ),
    (
        "E3-8",
        "hyd-pump-out",
        "hyd-block-in",
        25,
        0,
        "hydraulic pump to the fan-case hydraulic block",
    ),
]


# --- writing ---------------------------------------------------------------------------


def _capsule(name: str, p0: ArrayLike, p1: ArrayLike, radius: float) -> str:
    """A capsule obstacle line from p0 to p1 (segment ends)."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    length = float(np.linalg.norm(p1 - p0))
    return (
        f"  - {{type: capsule, name: {name}, position: {vec((p0 + p1) / 2)}, "
        f"axis: {direction((p1 - p0) / length)}, radius: {radius:g}, length: {num(length, 1)}}}"
    )


def strut_ends() -> tuple[np.ndarray, np.ndarray]:
    """Ends of the straight strut over the ring manifold: a 30° chord of radius STRUT_R
    at STRUT_TH, y = RING_Y."""
    half = math.radians(15)
    mid = pol(STRUT_R * math.cos(half), STRUT_TH, RING_Y)
    side = STRUT_R * math.sin(half) * tangential(STRUT_TH)
    return mid - side, mid + side


def write_yaml(path: Path, mesh_files: list[str]) -> None:
    L = [
        "# engine3: fpro benchmark scene generated by make_engine3.py (edit that, not this file).",
        "# Engine axis = +y (horizontal turbofan: intake lip y = 0, exhaust y = 1760), z up.",
        "# Angles th: around the axis in the x-z plane from +x towards +z. Units: mm.",
        "name: engine3",
        "description: >",
        "  Horizontal turbofan-like engine (fan case, intermediate cone, core, flanges as one",
        "  revolved mesh), chamfered gearbox under the core with fuel pump, hydraulic pump and",
        "  starter, a pylon on top, ellipsoidal oil tank, precooler with headers, ring",
        "  manifold, fan-case valve and hydraulic block, hexagonal bosses; tasks E3-1..E3-8.",
        "bounds: {min: [-800, -100, -850], max: [800, 1850, 750]}",
        "resolution: 5",
        "max_memory_mb: 256",
        "",
        "obstacles:",
        "  # --- CAD meshes (engine coordinates) ---",
    ]
    for stem in mesh_files:
        if stem != "boss":
            L.append(f"  - {{type: mesh, name: {stem}, file: {stem}.stl}}")
    L.append(
        "  # --- one hex boss mesh (local z = boss axis), placed and stretched along its axis ---"
    )
    for name, (_, _, _, s, _) in BOSSES.items():
        scale = "" if s == 1.0 else f", scale: [1, 1, {s:g}]"
        L.append(
            f"  - {{type: mesh, name: {name}, file: boss.stl, position: {vec(boss_base(name))}, "
            f"axis: {direction(boss_axis(name))}{scale}}}"
        )
    L += [
        "  # --- analytic primitives ---",
        f"  - {{type: sphere, name: bleed-valve, position: {vec(pol(BLEED_R, BLEED_TH, BLEED_Y))}, "
        f"radius: {BLEED_RADIUS:g}}}",
        f"  - {{type: cylinder, name: bleed-duct, position: {vec(pol(350, BLEED_TH, BLEED_Y))}, "
        f"axis: {direction(radial(BLEED_TH))}, radius: 22, length: 80}}",
        "  - {type: torus, name: harness-ring, position: [0, 760, 0], axis: [0, 1, 0], "
        "major_radius: 332, minor_radius: 8}",
    ]
    for i, th in enumerate((0.0, 135.0, 225.0), 1):
        L.append(
            f"  - {{type: box, name: harness-clamp-{i}, position: {vec(pol(332, th, 760))}, "
            f"rotation_deg: [0, {-th + 0.0:g}, 0], size: [30, 26, 26]}}"
        )
    L.append(
        f"  - {{type: box, name: ring-clamp, position: {vec(pol(RING_R + 8, STRUT_TH, RING_Y))}, "
        f"rotation_deg: [0, {-STRUT_TH:g}, 0], size: [30, 26, 26]}}"
    )
    # the strut over the ring manifold, tied to the casing at both ends
    e0, e1 = strut_ends()
    L.append(_capsule("harness-strut", e0, e1, 8))
    r_c = casing_radius(RING_Y) - 10
    for i, e in enumerate((e0, e1), 1):
        th_e = math.degrees(math.atan2(e[2], e[0]))
        L.append(_capsule(f"harness-strut-leg-{i}", pol(r_c, th_e, RING_Y), e, 8))
    L += [
        f"  - {{type: cone, name: drain-mast, position: "
        f"{vec(pol(casing_radius(1600) + 40, 270, 1600))}, "
        "axis: [0, 0, -1], radius_start: 30, radius_end: 12, length: 100}",
        "  - {type: box, name: mount-beam, position: [0, 1488, 440], size: [300, 80, 60]}",
    ]
    for i, (th, x) in enumerate(((70.0, 100.0), (110.0, -100.0)), 1):
        L.append(_capsule(f"mount-link-{i}", pol(345, th, 1488), [x, 1488, 415], 14))
    # obstacles that block the straight lines of E3-6 and E3-8
    L += [
        "  - {type: cylinder, name: fuel-filter, position: [-60, 1235, -420], "
        "axis: [0, 0, 1], radius: 30, length: 110}",
        _capsule("fuel-filter-bracket", [-60, 1235, -380], [-40, 1235, -330], 8),
        _capsule(
            "hyd-line-bracket", pol(casing_radius(683) - 10, 236.7, 683), pol(585, 236.7, 683), 10
        ),
    ]
    L += yaml_tail(ports(), TASKS)
    path.write_text("\n".join(L), encoding="utf-8")


def main() -> None:
    write_scene(HERE, "engine3.yaml", build_meshes(), write_yaml)


if __name__ == "__main__":
    main()

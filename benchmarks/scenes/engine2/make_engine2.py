"""Generate the ``engine2`` benchmark scene: its STL meshes and ``engine2.yaml``.

A turboshaft-like core standing up: the engine axis is +z (intake at z = 0, exhaust at
z = 1420 mm), x and y across it. Angles below (``th``) are positions around the axis,
measured in the x-y plane from +x towards +y, in degrees.

Every body is built here from a few numbers, so ports are derived from the same
geometry as the meshes. The output is deterministic (no randomness, fixed tessellation):
running this script again rewrites byte-identical STL files and the same YAML.

    .venv/bin/python benchmarks/scenes/engine2/make_engine2.py

Meshes are written in engine coordinates (mm) and placed with the identity pose, except
``boss.stl``: one casing boss, modelled once along its local z axis and placed four
times by ``position`` + ``axis`` in the YAML (as a CAD assembly reuses a part).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import trimesh

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the shared scene_kit
from scene_kit import direction, on_axis, revolved, union_disjoint, vec, write_scene, yaml_tail

HERE = Path(__file__).resolve().parent
PORT_OFFSET = 17.0  # port: this far out of the fitting face along the tube axis (mm)


# --- small geometry helpers ------------------------------------------------------------


def radial(th_deg: float) -> np.ndarray:
    t = math.radians(th_deg)
    return np.array([math.cos(t), math.sin(t), 0.0])


def tangential(th_deg: float) -> np.ndarray:
    t = math.radians(th_deg)
    return np.array([-math.sin(t), math.cos(t), 0.0])


def pol(r: float, th_deg: float, z: float) -> np.ndarray:
    return r * radial(th_deg) + np.array([0.0, 0.0, z])


def sector_block(r0, r1, th0, th1, z0, z1, n: int = 24) -> trimesh.Trimesh:
    """A curved box hugging the casing: r0..r1, th0..th1 (deg), z0..z1."""
    corners = [(r0, z0), (r1, z0), (r1, z1), (r0, z1)]
    verts = [pol(r, th, z) for th in np.linspace(th0, th1, n + 1) for r, z in corners]
    faces = []
    for i in range(n):
        for c in range(4):
            a, b = 4 * i + c, 4 * i + (c + 1) % 4
            faces += [[a, b, b + 4], [a, b + 4, a + 4]]
    faces += [[0, 2, 1], [0, 3, 2], [4 * n, 4 * n + 1, 4 * n + 2], [4 * n, 4 * n + 2, 4 * n + 3]]
    mesh = trimesh.Trimesh(np.array(verts), np.array(faces), process=True)
    mesh.fix_normals()
    return mesh


def box(center, size, th_deg: float = 0.0) -> trimesh.Trimesh:
    """Box with its local x radial at angle ``th_deg`` (x: radial, y: tangential, z: z)."""
    tf = trimesh.transformations.rotation_matrix(math.radians(th_deg), [0, 0, 1])
    tf[:3, 3] = center
    return trimesh.creation.box(extents=size, transform=tf)


def rod(p0, p1, radius: float, count=(16, 8)) -> trimesh.Trimesh:
    """Capsule (strut, bracket, lead) from p0 to p1 (sphere centres)."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    length = float(np.linalg.norm(p1 - p0))
    caps = trimesh.creation.capsule(height=length, radius=radius, count=list(count))
    return on_axis(caps, (p1 - p0) / length, (p0 + p1) / 2)


# --- the engine ------------------------------------------------------------------------

# Casing profile (r, z): intake lip, compressor case, conical HP compressor, diffuser,
# combustor, turbine case, exhaust cone; flanges as 22 mm lips, 20 mm thick.
CASING = [
    (0, 0),
    (300, 0),
    (330, 40),
    (330, 290),
    (352, 290),
    (352, 310),
    (330, 310),  # flange: compressor front/rear
    (250, 620),
    (272, 620),
    (272, 640),
    (255, 640),  # flange: HPC rear
    (290, 680),
    (290, 900),
    (312, 900),
    (312, 920),
    (295, 920),  # flange: combustor / turbine
    (320, 1160),
    (342, 1160),
    (342, 1180),
    (320, 1180),  # flange: turbine rear
    (230, 1420),
    (0, 1420),
]


#: Outer radius of the casing shell (z, r), flanges left out: for placing parts on it.
SHELL = [
    (0, 300),
    (40, 330),
    (310, 330),
    (620, 250),
    (640, 255),
    (680, 290),
    (900, 290),
    (920, 295),
    (1160, 320),
    (1180, 320),
    (1420, 230),
]


def casing_radius(z: float) -> float:
    """Outer radius of the casing shell at z, flanges ignored."""
    zs, rs = zip(*SHELL, strict=True)
    return float(np.interp(z, zs, rs))


# accessory gearbox (AGB): a curved block on the -x side, under the compressor flange
AGB = dict(r0=345, r1=460, th0=150, th1=210, z0=80, z1=260)

# units on the AGB: (angle, z) on its outer face, or (angle, r) under it
PUMP_TH, PUMP_Z = 195.0, 170.0
GEN_TH, GEN_Z = 160.0, 170.0
STARTER_TH, STARTER_R = 180.0, 400.0

OIL_TANK_TH, OIL_TANK_R, OIL_TANK_Z = 60.0, 480.0, (180.0, 420.0)
OIL_TANK_RADIUS = 75.0
HX_TH, HX_R, HX_Z, HX_WIDTH = 235.0, 445.0, (430.0, 590.0), 220.0
ECU = dict(x=(420.0, 500.0), y=(-130.0, 130.0), z=(700.0, 940.0))
BLEED_TH, BLEED_R, BLEED_Z, BLEED_RADIUS = 45.0, 420.0, 650.0, 45.0
IGNITER_TH = 270.0
HARNESS_Z, HARNESS_R = 760.0, 330.0
MANIFOLD_Z, MANIFOLD_R = 850.0, 318.0

# casing bosses: name -> (angle, z); one boss.stl placed radially on the casing
BOSS_PROFILE = [(0, 0), (20, 0), (20, 35), (14, 35), (14, 50), (0, 50)]  # (r, local z)
BOSS_SINK = 10.0  # the boss base sits this far inside the casing shell
BOSSES = {
    "boss-fuel-manifold": (120.0, 820.0),
    "boss-p3-tap": (330.0, 600.0),
    "boss-turbine-sump": (340.0, 1250.0),
    "boss-breather": (165.0, 1040.0),
}


def boss_base(name: str) -> np.ndarray:
    th, z = BOSSES[name]
    return pol(casing_radius(z) - BOSS_SINK, th, z)


def boss_port(name: str) -> tuple[np.ndarray, np.ndarray]:
    th, _ = BOSSES[name]
    return boss_base(name) + (BOSS_PROFILE[-1][1] + PORT_OFFSET) * radial(th), radial(th)


def build_meshes() -> dict[str, trimesh.Trimesh]:
    """File stem -> mesh (engine coordinates, except ``boss``: local)."""
    m: dict[str, trimesh.Trimesh] = {}
    m["casing"] = revolved(CASING, sections=128)

    m["agb"] = sector_block(**AGB)
    # fuel pump: mounting flange, body, outlet fitting; radial on the AGB outer face
    m["fuel-pump"] = on_axis(
        revolved([(0, 0), (68, 0), (68, 17), (50, 17), (50, 105), (14, 105), (14, 115), (0, 115)]),
        radial(PUMP_TH),
        pol(AGB["r1"] - 5, PUMP_TH, PUMP_Z),
    )
    m["generator"] = on_axis(
        revolved([(0, 0), (80, 0), (80, 12), (68, 12), (68, 130), (50, 130), (50, 140), (0, 140)]),
        radial(GEN_TH),
        pol(AGB["r1"] - 5, GEN_TH, GEN_Z),
    )
    # starter: hangs under the AGB, air inlet duct at its lower end
    m["starter"] = on_axis(
        revolved([(0, 0), (70, 0), (70, 12), (55, 12), (55, 130), (30, 130), (30, 150), (0, 150)]),
        [0, 0, -1],
        pol(STARTER_R, STARTER_TH, AGB["z0"] + 5),
    )

    z0, z1 = OIL_TANK_Z
    tank = trimesh.creation.capsule(height=z1 - z0, radius=OIL_TANK_RADIUS, count=[32, 16])
    m["oil-tank"] = on_axis(tank, [0, 0, 1], pol(OIL_TANK_R, OIL_TANK_TH, (z0 + z1) / 2))
    m["oil-tank-brackets"] = union_disjoint(
        rod(
            pol(casing_radius(220) - 10, OIL_TANK_TH, 220),
            pol(OIL_TANK_R - 60, OIL_TANK_TH, 220),
            12,
        ),
        rod(
            pol(casing_radius(380) - 10, OIL_TANK_TH, 380),
            pol(OIL_TANK_R - 60, OIL_TANK_TH, 380),
            12,
        ),
    )

    hz0, hz1 = HX_Z
    m["fuel-oil-hx"] = box(pol(HX_R, HX_TH, (hz0 + hz1) / 2), [90, HX_WIDTH, hz1 - hz0], HX_TH)
    headers = [
        trimesh.creation.cylinder(
            radius=28,
            segment=[c + np.array([0, 0, hz0 - 5]), c + np.array([0, 0, hz1 + 5])],
            sections=48,
        )
        for c in (pol(HX_R, HX_TH, 0) + s * HX_WIDTH / 2 * tangential(HX_TH) for s in (-1, 1))
    ]
    m["fuel-oil-hx-headers"] = union_disjoint(*headers)
    m["fuel-oil-hx-bracket"] = box(
        pol(0.5 * (casing_radius(510) - 10 + HX_R - 40), HX_TH, 510),
        [HX_R - 40 - casing_radius(510) + 10, 60, 20],
        HX_TH,
    )

    (x0, x1), (y0, y1), (ez0, ez1) = ECU["x"], ECU["y"], ECU["z"]
    m["ecu"] = box([(x0 + x1) / 2, (y0 + y1) / 2, (ez0 + ez1) / 2], [x1 - x0, y1 - y0, ez1 - ez0])
    m["ecu-brackets"] = union_disjoint(
        rod([casing_radius(720) - 10, -90, 720], [x0 + 10, -90, 720], 12),
        rod([casing_radius(920) - 10, 90, 920], [x0 + 10, 90, 920], 12),
    )

    m["igniter-exciter"] = box(pol(435, IGNITER_TH, 830), [70, 110, 100], IGNITER_TH)
    m["igniter-lead"] = rod(
        pol(410, IGNITER_TH, 790), pol(casing_radius(780) - 5, IGNITER_TH - 12, 780), 8
    )

    m["harness-ring"] = on_axis(
        trimesh.creation.torus(HARNESS_R, 9, major_sections=128, minor_sections=12),
        [0, 0, 1],
        [0, 0, HARNESS_Z],
    )
    m["fuel-manifold-ring"] = on_axis(
        trimesh.creation.torus(MANIFOLD_R, 8, major_sections=128, minor_sections=12),
        [0, 0, 1],
        [0, 0, MANIFOLD_Z],
    )

    # mount beam over the turbine on the +y side, with two links to the rear flange
    m["mount-beam"] = box([0, 520, 1340], [100, 360, 80])
    m["mount-links"] = union_disjoint(
        rod([-40, 330, 1172], [-40, 400, 1300], 15),
        rod([40, 330, 1172], [40, 400, 1300], 15),
    )

    m["boss"] = revolved(BOSS_PROFILE, sections=48)
    return m


# --- ports and tasks -------------------------------------------------------------------


def ports() -> dict[str, tuple[np.ndarray, np.ndarray]]:
    p: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    # fuel pump outlet fitting ends at r = AGB r1 - 5 + 115
    p["pump-outlet"] = (pol(AGB["r1"] - 5 + 115 + PORT_OFFSET, PUMP_TH, PUMP_Z), radial(PUMP_TH))
    hz0, hz1 = HX_Z
    side = HX_WIDTH / 2 * tangential(HX_TH)
    p["hx-fuel-in"] = (pol(HX_R, HX_TH, hz0 - 5 - PORT_OFFSET) - side, np.array([0.0, 0, -1]))
    p["hx-fuel-out"] = (pol(HX_R, HX_TH, hz1 + 5 + PORT_OFFSET) + side, np.array([0.0, 0, 1]))
    p["manifold-in"] = boss_port("boss-fuel-manifold")
    z0, z1 = OIL_TANK_Z
    p["tank-out"] = (
        pol(OIL_TANK_R, OIL_TANK_TH, z0 - OIL_TANK_RADIUS - PORT_OFFSET),
        np.array([0.0, 0, -1]),
    )
    p["tank-vent"] = (
        pol(OIL_TANK_R, OIL_TANK_TH, z1 + OIL_TANK_RADIUS + PORT_OFFSET),
        np.array([0.0, 0, 1]),
    )
    p["agb-oil-in"] = (pol(420, 158, AGB["z0"] - PORT_OFFSET), np.array([0.0, 0, -1]))
    p["agb-scavenge"] = (pol(420, 172, AGB["z1"] + PORT_OFFSET), np.array([0.0, 0, 1]))
    p["turbine-sump"] = boss_port("boss-turbine-sump")
    p["breather"] = boss_port("boss-breather")
    (x0, x1), _, (_, ez1) = ECU["x"], ECU["y"], ECU["z"]
    p["ecu-p3-sense"] = (np.array([(x0 + x1) / 2, 80.0, ez1 + PORT_OFFSET]), np.array([0.0, 0, 1]))
    p["p3-tap"] = boss_port("boss-p3-tap")
    p["bleed-out"] = (
        pol(BLEED_R + BLEED_RADIUS + PORT_OFFSET, BLEED_TH, BLEED_Z),
        radial(BLEED_TH),
    )
    p["starter-air-in"] = (
        pol(STARTER_R, STARTER_TH, AGB["z0"] + 5 - 150 - PORT_OFFSET),
        np.array([0.0, 0, -1]),
    )
    return p


#: name, start, target, diameter, clearance, what it is
TASKS = [
    ("E2-1", "pump-outlet", "hx-fuel-in", 25, 0, "fuel pump to fuel-oil heat exchanger"),
    (
        "E2-2",
        "hx-fuel-out",
        "manifold-in",
        25,
        0,
        "heat exchanger to fuel manifold, round the casing",
    ),
    ("E2-3", "tank-out", "agb-oil-in", 25, 2, "oil tank feed to the gearbox, under the intake lip"),
    ("E2-4", "agb-scavenge", "turbine-sump", 25, 0, "gearbox to turbine sump, up and round (long)"),
    ("E2-5", "ecu-p3-sense", "p3-tap", 19, 2, "ECU P3 sense line to the compressor exit tap"),
    (
        "E2-6",
        "bleed-out",
        "starter-air-in",
        25,
        0,
        "bleed valve to starter air inlet, down and round (long)",
    ),
    ("E2-7", "tank-vent", "breather", 25, 0, "oil tank vent to the turbine breather boss"),
]


# --- writing ---------------------------------------------------------------------------


def write_yaml(path: Path, mesh_files: list[str]) -> None:
    L = [
        "# engine2: fpro benchmark scene, generated by make_engine2.py (edit that, not this file).",
        "# Engine axis = +z (a core standing up: intake at z = 0, exhaust at z = 1420 mm);",
        "# x and y across the axis. Angles in comments are positions around the axis in the",
        "# x-y plane, measured from +x towards +y. Units: mm. Meshes: binary STL files next to",
        "# this file (engine coordinates; boss.stl is placed by position + axis).",
        "name: engine2",
        "description: >",
        "  Vertical turboshaft-like core (casing with flanges as one revolved mesh), a curved",
        "  accessory gearbox with fuel pump, generator and starter, oil tank, fuel-oil heat",
        "  exchanger, ECU, bleed valve, igniter exciter, harness and fuel manifold rings, a",
        "  mount beam and four casing bosses; seven pipe tasks E2-1 ... E2-7.",
        "bounds: {min: [-700, -700, -250], max: [700, 700, 1550]}",
        "resolution: 5",
        "max_memory_mb: 256",
        "",
        "obstacles:",
        "  # --- CAD meshes (engine coordinates) ---------------------------------------------",
    ]
    for stem in mesh_files:
        if stem != "boss":
            L.append(f"  - {{type: mesh, name: {stem}, file: {stem}.stl}}")
    L.append(
        "  # --- one boss mesh (local z = boss axis) placed radially on the casing -------------"
    )
    for name, (th, _) in BOSSES.items():
        L.append(
            f"  - {{type: mesh, name: {name}, file: boss.stl, position: {vec(boss_base(name))}, "
            f"axis: {direction(radial(th))}}}"
        )
    L += [
        "  # --- analytic primitives -----------------------------------------------------------",
        f"  - {{type: sphere, name: bleed-valve, position: {vec(pol(BLEED_R, BLEED_TH, BLEED_Z))}, "
        f"radius: {BLEED_RADIUS:g}}}",
        f"  - {{type: cylinder, name: bleed-duct, position: {vec(pol(320, BLEED_TH, BLEED_Z))}, "
        f"axis: {direction(radial(BLEED_TH))}, radius: 25, length: 140}}",
    ]
    for i, th in enumerate((30.0, 150.0, 270.0), 1):
        L.append(
            f"  - {{type: box, name: harness-clamp-{i}, "
            f"position: {vec(pol(HARNESS_R, th, HARNESS_Z))}, "
            f"rotation_deg: [0, 0, {th:g}], size: [30, 26, 26]}}"
        )
    L += yaml_tail(ports(), TASKS)
    path.write_text("\n".join(L), encoding="utf-8")


def main() -> None:
    write_scene(HERE, "engine2.yaml", build_meshes(), write_yaml)


if __name__ == "__main__":
    main()

"""A STEP assembly built with the OpenCASCADE binding: a casing and two brackets."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

#: Casing: a cylinder of radius 100 mm, 400 mm along +x from the origin.
CASING_RADIUS, CASING_LENGTH = 100.0, 400.0
#: Bracket: a 40 x 40 x 30 mm block on top of the casing, instanced at x = 50 and 250.
BRACKET = (40.0, 40.0, 30.0)
BRACKET_X = (50.0, 250.0)


def write_assembly(path: Path, unit: str) -> Path:
    """Write the assembly (products casing, bracket; instances bracket-1, bracket-2)."""
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCylinder
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt, gp_Trsf, gp_Vec
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.Interface import Interface_Static
    from OCP.STEPCAFControl import STEPCAFControl_Writer
    from OCP.STEPControl import STEPControl_AsIs
    from OCP.TCollection import TCollection_ExtendedString
    from OCP.TDataStd import TDataStd_Name
    from OCP.TDocStd import TDocStd_Document
    from OCP.TopLoc import TopLoc_Location
    from OCP.XCAFDoc import XCAFDoc_DocumentTool

    from fpro.cad import occ

    occ.require()  # quiet OCC's console
    doc = TDocStd_Document(TCollection_ExtendedString("XmlOcaf"))
    tool = XCAFDoc_DocumentTool.ShapeTool_s(doc.Main())

    def named(label, name):
        TDataStd_Name.Set_s(label, TCollection_ExtendedString(name))
        return label

    top = named(tool.NewShape(), "engine")
    casing = BRepPrimAPI_MakeCylinder(
        gp_Ax2(gp_Pnt(0, 0, 0), gp_Dir(1, 0, 0)), CASING_RADIUS, CASING_LENGTH
    ).Shape()
    bracket = BRepPrimAPI_MakeBox(gp_Pnt(0, -BRACKET[1] / 2, CASING_RADIUS), *BRACKET).Shape()
    tool.AddComponent(top, named(tool.AddShape(casing, False), "casing"), TopLoc_Location())
    bracket_label = named(tool.AddShape(bracket, False), "bracket")
    for i, x in enumerate(BRACKET_X, start=1):
        move = gp_Trsf()
        move.SetTranslation(gp_Vec(x, 0, 0))
        named(tool.AddComponent(top, bracket_label, TopLoc_Location(move)), f"bracket-{i}")
    tool.UpdateAssemblies()
    writer = STEPCAFControl_Writer()  # its first construction resets the statics
    Interface_Static.SetCVal_s("write.step.unit", unit)
    writer.SetNameMode(True)
    assert writer.Transfer(doc, STEPControl_AsIs)
    assert writer.Write(str(path)) == IFSelect_RetDone
    return path


@dataclass(frozen=True)
class Assembly:
    """The assembly's files (by unit) and the bounding box of each solid, mm."""

    files: dict[str, Path]
    boxes: dict[str, np.ndarray]
    casing_volume: float


def _boxes() -> dict[str, np.ndarray]:
    r, (bx, by, bz) = CASING_RADIUS, BRACKET
    out = {"casing": np.array([[0, -r, -r], [CASING_LENGTH, r, r]])}
    for i, x in enumerate(BRACKET_X, start=1):
        out[f"bracket-{i}"] = np.array([[x, -by / 2, r], [x + bx, by / 2, r + bz]])
    return out


@pytest.fixture(autouse=True)
def _private_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("FPRO_CACHE_DIR", str(tmp_path_factory.getbasetemp() / "fpro-cache"))


@pytest.fixture(scope="module")
def assembly(tmp_path_factory) -> Assembly:
    """The assembly saved in mm and in metres."""
    pytest.importorskip("OCP")
    folder = tmp_path_factory.mktemp("cad")
    files = {unit: write_assembly(folder / f"engine-{unit}.step", unit.upper())
             for unit in ("mm", "m")}  # fmt: skip
    return Assembly(files, _boxes(), np.pi * CASING_RADIUS**2 * CASING_LENGTH)


ROUTES_FILE = Path(__file__).parents[1] / "scene" / "aeroengine_routes.json"


@pytest.fixture(scope="session")
def aeroengine_paths():
    """The stored collision-free routes of the aeroengine's Pipe-1..8 as paths."""
    import json

    from fpro.geometry.path import PipePath, StartPose
    from fpro.scene import load_scene

    scene = load_scene("aeroengine")
    routes = json.loads(ROUTES_FILE.read_text(encoding="utf-8"))
    return [PipePath(np.array(r["s"]), np.array(r["kappa"]), np.array(r["tau"]),
                     StartPose.from_frame(scene.tasks[name].start.position, r["frame"]),
                     scene.tasks[name].diameter, name)
            for name, r in routes.items()]  # fmt: skip


def arcs_path():
    """Straights and exact arcs: 50 mm, 90 deg at R 125, 80 mm twisted by 0.8 rad (torsion
    on the straight turns the next bend's plane), 60 deg at R 200, 40 mm. The curvature
    steps over 1e-6 mm (an exact arc up to that)."""
    from fpro.geometry.path import PipePath, StartPose

    e, (r1, a1), (r2, a2) = 1e-6, (125.0, np.pi / 2), (200.0, np.pi / 3)
    b1 = 50 + r1 * a1
    b2 = b1 + 80 + r2 * a2
    s = [0, 50, 50 + e, b1, b1 + e, b1 + 80, b1 + 80 + e, b2, b2 + e, b2 + 40]
    kappa = [0, 0, 1 / r1, 1 / r1, 0, 0, 1 / r2, 1 / r2, 0, 0]
    tau = [0, 0, 0, 0, 0.01, 0.01, 0, 0, 0, 0]
    start = StartPose.from_direction([10.0, 20.0, 30.0], [0.0, 1.0, 1.0])
    return PipePath(np.array(s, float), np.array(kappa, float), np.array(tau, float), start,
                    25.0, "arcs")  # fmt: skip


@pytest.fixture
def arcs():
    return arcs_path()

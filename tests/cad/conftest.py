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
    Interface_Static.SetCVal_s("write.step.unit", unit)
    writer = STEPCAFControl_Writer()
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

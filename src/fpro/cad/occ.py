"""The one module that talks to OpenCASCADE, through the ``cadquery-ocp-novtk`` binding
(the optional extra ``fpro[cad]``; docs/export.md says why this binding).

Everything here is in millimetres: OpenCASCADE converts a file's declared length unit to
mm on reading (its default session unit), and the writers declare the unit they are given
and scale to it. OCC's console chatter (transfer statistics) is silenced on import.
"""

from __future__ import annotations

import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fpro.errors import FproError, InputError

FloatArray = NDArray[np.float64]

#: The optional dependency, as ``pip`` names it.
EXTRA_HINT = "pip install 'fpro[cad]' (the cadquery-ocp-novtk OpenCASCADE binding)"
#: File suffix -> CAD format.
CAD_FORMATS = {".step": "step", ".stp": "step", ".iges": "iges", ".igs": "iges"}
#: Writer unit names (STEP ``write.step.unit``, IGES ``write.iges.unit``) of fpro's units.
_WRITE_UNITS = {"mm": "MM", "m": "M", "inch": "INCH"}
#: Millimetres per length unit, by the names STEP and IGES files declare.
FILE_UNITS_MM = {
    "millimetre": 1.0, "millimeter": 1.0, "mm": 1.0, "metre": 1000.0, "meter": 1000.0,
    "m": 1000.0, "centimetre": 10.0, "centimeter": 10.0, "cm": 10.0, "micrometre": 1e-3,
    "inch": 25.4, "in": 25.4, "foot": 304.8, "ft": 304.8,
}  # fmt: skip


def require() -> None:
    """Raise a one-line :class:`FproError` when the OCC binding is not installed."""
    try:
        import OCP  # noqa: F401
    except ImportError:
        raise FproError(f"STEP and IGES need the optional CAD extra: {EXTRA_HINT}") from None
    _quiet()


_QUIET = False


def _quiet() -> None:
    """Send only failures of OCC's default messenger to the console (once per process)."""
    global _QUIET
    if _QUIET:
        return
    from OCP.Message import Message, Message_Gravity

    for printer in Message.DefaultMessenger_s().Printers():
        printer.SetTraceLevel(Message_Gravity.Message_Fail)
    _QUIET = True


def cad_format(file: str | Path) -> str | None:
    """``"step"``, ``"iges"`` or None from the suffix of ``file``."""
    return CAD_FORMATS.get(Path(file).suffix.lower())


# --- reading ------------------------------------------------------------------------------


def _label_name(label: Any) -> str | None:
    """A label's TDataStd_Name, None for none or OCC's generated names (``=>[0:1:1:2]``)."""
    from OCP.TDataStd import TDataStd_Name

    attr = TDataStd_Name()
    if not label.FindAttribute(TDataStd_Name.GetID_s(), attr):
        return None
    text = attr.Get().ToExtString().strip()
    return None if not text or text.startswith(("=>", "[")) else text


def read_named_shapes(path: Path) -> list[tuple[str | None, Any]]:
    """(name or None, located shape in mm) of every leaf of the file's assembly tree
    (STEP or IGES, read into an XCAF document so names survive): the instance's name
    where the assembly names it (STEP NEXT_ASSEMBLY_USAGE_OCCURRENCE), else the product's."""
    from OCP.collections import Sequence_TDF_Label
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.TCollection import TCollection_ExtendedString
    from OCP.TDF import TDF_Label
    from OCP.TDocStd import TDocStd_Document
    from OCP.TopLoc import TopLoc_Location
    from OCP.XCAFDoc import XCAFDoc_DocumentTool, XCAFDoc_ShapeTool

    require()
    if cad_format(path) == "step":
        from OCP.STEPCAFControl import STEPCAFControl_Reader as Reader
    else:
        from OCP.IGESCAFControl import IGESCAFControl_Reader as Reader
    reader = Reader()
    reader.SetNameMode(True)
    if reader.ReadFile(str(path)) != IFSelect_RetDone:
        raise InputError("cannot read: not a valid STEP/IGES file", file=path)
    doc = TDocStd_Document(TCollection_ExtendedString("XmlOcaf"))
    if not reader.Transfer(doc):
        raise InputError("cannot read: OpenCASCADE transferred no shapes", file=path)
    tool = XCAFDoc_DocumentTool.ShapeTool_s(doc.Main())
    out: list[tuple[str | None, Any]] = []

    def walk(label: Any, loc: Any, name: str | None) -> None:
        if XCAFDoc_ShapeTool.IsReference_s(label):
            ref = TDF_Label()
            XCAFDoc_ShapeTool.GetReferredShape_s(label, ref)
            own = XCAFDoc_ShapeTool.GetLocation_s(label)
            walk(ref, loc.Multiplied(own), _label_name(label) or _label_name(ref))
        elif XCAFDoc_ShapeTool.IsAssembly_s(label):
            parts = Sequence_TDF_Label()
            XCAFDoc_ShapeTool.GetComponents_s(label, parts, False)
            for i in range(1, parts.Length() + 1):
                walk(parts.Value(i), loc, None)
        else:
            shape = XCAFDoc_ShapeTool.GetShape_s(label)
            out.append((name or _label_name(label), shape.Moved(loc)))

    free = Sequence_TDF_Label()
    tool.GetFreeShapes(free)
    for i in range(1, free.Length() + 1):
        walk(free.Value(i), TopLoc_Location(), None)
    return out


def declared_unit_mm(path: Path) -> float | None:
    """Millimetres per length unit the STEP file declares (None: IGES, none or unknown)."""
    if cad_format(path) != "step":
        return None
    from OCP.collections import Sequence_TCollection_AsciiString as Names
    from OCP.STEPControl import STEPControl_Reader

    require()
    reader = STEPControl_Reader()
    reader.ReadFile(str(path))
    length, angle, solid = Names(), Names(), Names()
    reader.FileUnits(length, angle, solid)
    names = {length.Value(i).ToCString().lower() for i in range(1, length.Length() + 1)}
    factors = {FILE_UNITS_MM.get(n) for n in names}
    return factors.pop() if len(factors) == 1 else None


def solids_of(shape: Any) -> list[Any]:
    """The solids inside ``shape`` (the shape itself when it holds none: a shell, faces)."""
    from OCP.TopAbs import TopAbs_SOLID
    from OCP.TopExp import TopExp_Explorer

    found = []
    explorer = TopExp_Explorer(shape, TopAbs_SOLID)
    while explorer.More():
        found.append(explorer.Current())
        explorer.Next()
    return found or [shape]


def has_faces(shape: Any) -> bool:
    """Whether ``shape`` holds a face (a surface or solid, not a bare curve)."""
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer

    return bool(TopExp_Explorer(shape, TopAbs_FACE).More())


def tessellate(shape: Any, tolerance: float, angular_rad: float) -> tuple[FloatArray, NDArray]:
    """Vertices (V, 3) mm and outward triangles (F, 3) of ``shape``, meshed by
    BRepMesh within ``tolerance`` mm chordal deviation and ``angular_rad``."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepMesh import BRepMesh_IncrementalMesh
    from OCP.TopAbs import TopAbs_FACE, TopAbs_REVERSED
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopLoc import TopLoc_Location
    from OCP.TopoDS import TopoDS

    BRepMesh_IncrementalMesh(shape, tolerance, False, angular_rad, True)
    vertices: list[FloatArray] = []
    faces: list[NDArray] = []
    count = 0
    explorer = TopExp_Explorer(shape, TopAbs_FACE)
    while explorer.More():
        face = TopoDS.Face(explorer.Current())
        loc = TopLoc_Location()
        tri = BRep_Tool.Triangulation_s(face, loc)
        explorer.Next()
        if tri is None:
            continue
        trsf = loc.Transformation()
        pts = [tri.Node(k).Transformed(trsf) for k in range(1, tri.NbNodes() + 1)]
        vertices.append(np.array([(p.X(), p.Y(), p.Z()) for p in pts], dtype=np.float64))
        idx = np.array([tri.Triangle(k).Get() for k in range(1, tri.NbTriangles() + 1)]) - 1
        if face.Orientation() == TopAbs_REVERSED:
            idx = idx[:, ::-1]
        faces.append(idx + count)
        count += len(pts)
    if not faces:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    return np.concatenate(vertices), np.concatenate(faces).astype(np.int64)


def curve_points(shape: Any, spacing: float) -> list[FloatArray]:
    """Points (M, 3) at most ``spacing`` mm apart along every edge of ``shape``, each from
    its start vertex to its end vertex (edge orientation honoured)."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.GCPnts import GCPnts_AbscissaPoint
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_REVERSED
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS

    out = []
    explorer = TopExp_Explorer(shape, TopAbs_EDGE)
    while explorer.More():
        edge = TopoDS.Edge(explorer.Current())
        explorer.Next()
        curve = BRepAdaptor_Curve(edge)
        a, b = curve.FirstParameter(), curve.LastParameter()
        length = GCPnts_AbscissaPoint.Length_s(curve, a, b)
        if not np.isfinite(length) or length <= 0.0:
            continue
        n = max(2, int(np.ceil(length / spacing)) + 1)
        params = [GCPnts_AbscissaPoint(curve, length * i / (n - 1), a).Parameter()
                  for i in range(1, n - 1)]  # fmt: skip
        pts = [curve.Value(u) for u in (a, *params, b)]
        xyz = np.array([(p.X(), p.Y(), p.Z()) for p in pts], dtype=np.float64)
        out.append(xyz[::-1] if edge.Orientation() == TopAbs_REVERSED else xyz)
    return out


# --- writing ------------------------------------------------------------------------------


def bspline(s: FloatArray, xyz: FloatArray, tolerance: float) -> Any:
    """A C2 B-spline (degree 3..8) through ``xyz`` (M, 3) within ``tolerance`` mm at the
    points, parametrised by their arc lengths ``s`` (GeomAPI_PointsToBSpline)."""
    from OCP.collections import Array1_double, Array1_gp_Pnt
    from OCP.GeomAbs import GeomAbs_C2
    from OCP.GeomAPI import GeomAPI_PointsToBSpline
    from OCP.gp import gp_Pnt

    require()
    points, params = Array1_gp_Pnt(1, len(xyz)), Array1_double(1, len(s))
    for i, (p, u) in enumerate(zip(xyz.tolist(), s.tolist(), strict=True), start=1):
        points.SetValue(i, gp_Pnt(*p))
        params.SetValue(i, u)
    fit = GeomAPI_PointsToBSpline(points, params, 3, 8, GeomAbs_C2, tolerance)
    if not fit.IsDone():
        raise FproError("OpenCASCADE could not approximate the centre line by a B-spline")
    return fit.Curve()


def evaluate(curve: Any, u: FloatArray) -> FloatArray:
    """Points (M, 3) of a Geom curve at parameters ``u``."""
    pts = [curve.Value(float(v)) for v in u]
    return np.array([(p.X(), p.Y(), p.Z()) for p in pts], dtype=np.float64)


def edge(curve: Any) -> Any:
    """A topological edge on a Geom curve."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge

    return BRepBuilderAPI_MakeEdge(curve).Edge()


def write_named(shapes: Sequence[tuple[str, Any]], fmt: str, unit: str = "mm") -> bytes:
    """A STEP or IGES file (bytes) holding ``shapes`` (mm) as products named as given,
    declared in ``unit`` (mm, m or inch; coordinates scaled to it)."""
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.Interface import Interface_Static
    from OCP.TCollection import TCollection_ExtendedString
    from OCP.TDataStd import TDataStd_Name
    from OCP.TDocStd import TDocStd_Document
    from OCP.XCAFDoc import XCAFDoc_DocumentTool

    require()
    doc = TDocStd_Document(TCollection_ExtendedString("XmlOcaf"))
    tool = XCAFDoc_DocumentTool.ShapeTool_s(doc.Main())
    for name, shape in shapes:
        label = tool.AddShape(shape, False)
        TDataStd_Name.Set_s(label, TCollection_ExtendedString(name))
    with tempfile.TemporaryDirectory(prefix="fpro-cad-") as folder:
        target = str(Path(folder) / f"out.{'stp' if fmt == 'step' else 'igs'}")
        if fmt == "step":
            from OCP.STEPCAFControl import STEPCAFControl_Writer
            from OCP.STEPControl import STEPControl_AsIs

            writer = STEPCAFControl_Writer()  # its first construction resets the statics
            Interface_Static.SetCVal_s("write.step.unit", _WRITE_UNITS[unit])
            writer.SetNameMode(True)
            ok = writer.Transfer(doc, STEPControl_AsIs) and writer.Write(target) == IFSelect_RetDone
        else:
            from OCP.IGESCAFControl import IGESCAFControl_Writer

            writer = IGESCAFControl_Writer()
            Interface_Static.SetCVal_s("write.iges.unit", _WRITE_UNITS[unit])
            writer.SetNameMode(True)
            ok = writer.Transfer(doc) and writer.Write(target)
        if not ok:
            raise FproError(f"OpenCASCADE could not write the {fmt.upper()} file")
        return Path(target).read_bytes()

"""``PipePath``: a pipe as Hermite nodes (s, kappa, tau) plus a start pose (Section 3.1-3.2).

The nodes and the start pose alone determine the path; samples (s, xyz, T, N, B, kappa,
tau) are derived by integrating Eq. (12) from the start frame, rotated by theta about T0
(Eq. 23). The JSON exchange format is documented in ``docs/path-format.md``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fpro.errors import InputError
from fpro.io import atomic_write_bytes, atomic_write_text

if TYPE_CHECKING:
    import trimesh

# fpro.geometry.frenet (numba) and trimesh are imported where they are used, so loading
# and validating a path file (and every CLI error path) does not pay their import time.

UNITS = "mm"
#: tolerance on |T.N| after normalising (the start normal must be perpendicular)
PERPENDICULAR_TOL = 1e-6
#: a start vector shorter than this (mm) has no direction
MIN_VECTOR_NORM = 1e-12
#: more samples than this is a spacing mistake, not a path
MAX_SAMPLES = 10_000_000
#: longest integration step (mm) behind any sampling, so accuracy does not depend on the
#: output spacing. Measured: worst position error 4e-6 mm (Magnus; 1e-5 mm RK4) over 530 mm
#: of random 5-20 mm segments in the paper's kappa, tau ranges, against 1/64 mm steps.
INTEGRATION_STEP_MM = 1.0
#: unit vectors within this many ulps of unit length / perpendicularity are kept bit for bit
_CANONICAL_TOL = 8.0 * np.finfo(np.float64).eps
MESH_FORMATS = ("stl", "ply", "obj")
_TOP_KEYS = ("units", "diameter", "name", "start", "theta", "nodes", "samples")


def _readonly(a: NDArray[np.float64]) -> NDArray[np.float64]:
    a.flags.writeable = False
    return a


def _vector3(value: Any, field_name: str) -> NDArray[np.float64]:
    """A finite 3-vector of floats, or InputError naming ``field_name``."""
    if isinstance(value, np.ndarray) and value.shape == (3,) and value.dtype.kind in "iuf":
        arr = value.astype(np.float64)
    elif isinstance(value, list | tuple) and len(value) == 3:
        arr = np.array([_number(v, f"{field_name}[{i}]") for i, v in enumerate(value)])
    else:
        raise InputError("must be a list of 3 numbers", field=field_name, value=_plain(value))
    if not np.all(np.isfinite(arr)):
        raise InputError("must be finite", field=field_name, value=_plain(value))
    return arr


def _number(value: Any, field_name: str) -> float:
    """A finite float (bool and strings rejected), or InputError naming ``field_name``."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise InputError("must be a number", field=field_name, value=value)
    try:
        out = float(value)
    except OverflowError:
        raise InputError("must be finite", field=field_name, value=value) from None
    if not math.isfinite(out):
        raise InputError("must be finite", field=field_name, value=value)
    return out


def _unit(v: NDArray[np.float64]) -> NDArray[np.float64]:
    """``v`` normalised, unless it is unit length to rounding already (keeps it idempotent)."""
    if abs(float(v @ v) - 1.0) <= _CANONICAL_TOL:
        return v
    return v / np.linalg.norm(v)


@dataclass(frozen=True, eq=False)
class StartPose:
    """Start position and Frenet frame (Eq. 13): unit tangent T0, normal N0 perpendicular.

    The tangent is normalised and the normal is made exactly perpendicular to it (after a
    check that it is perpendicular within ``PERPENDICULAR_TOL`` once normalised); B0 = T0 x N0.
    """

    position: NDArray[np.float64]
    tangent: NDArray[np.float64]
    normal: NDArray[np.float64]

    def __post_init__(self) -> None:
        pos = _vector3(self.position, "start.position").copy()
        tan = _vector3(self.tangent, "start.tangent").copy()
        nor = _vector3(self.normal, "start.normal").copy()
        for vec, name, raw in ((tan, "start.tangent", self.tangent),
                               (nor, "start.normal", self.normal)):
            if np.linalg.norm(vec) < MIN_VECTOR_NORM:
                raise InputError("must not be zero length", field=name, value=_plain(raw))
        tan = _unit(tan)
        cos = float(tan @ (nor / np.linalg.norm(nor)))
        if abs(cos) > PERPENDICULAR_TOL:
            raise InputError(
                f"must be perpendicular to start.tangent (cos = {cos:.3g}, tolerance "
                f"{PERPENDICULAR_TOL:g})", field="start.normal", value=_plain(self.normal))
        if abs(float(tan @ nor)) > _CANONICAL_TOL:
            nor = nor - (tan @ nor) * tan
        nor = _unit(nor)
        object.__setattr__(self, "position", _readonly(pos))
        object.__setattr__(self, "tangent", _readonly(tan))
        object.__setattr__(self, "normal", _readonly(nor))

    @property
    def binormal(self) -> NDArray[np.float64]:
        """B0 = T0 x N0."""
        return np.cross(self.tangent, self.normal)

    @property
    def frame(self) -> NDArray[np.float64]:
        """(3, 3) frame, rows T0, N0, B0."""
        return np.stack([self.tangent, self.normal, self.binormal])

    @classmethod
    def from_frame(cls, position: ArrayLike, frame: ArrayLike) -> StartPose:
        """A start pose from a (3, 3) frame with rows T, N, B (B is recomputed)."""
        frame = np.asarray(frame, dtype=np.float64)
        return cls(np.asarray(position, dtype=np.float64), frame[0], frame[1])

    @classmethod
    def from_direction(cls, position: ArrayLike, tangent: ArrayLike) -> StartPose:
        """A start pose along ``tangent`` whose normal is the world axis least aligned with
        it, made perpendicular (any normal will do where θ, Eq. 23, is free)."""
        tan = _unit(_vector3(tangent, "start.tangent"))
        axis = np.zeros(3)
        axis[int(np.argmin(np.abs(tan)))] = 1.0
        return cls(np.asarray(position, dtype=np.float64), tan, axis - (axis @ tan) * tan)


def _plain(value: Any) -> Any:
    """A value as it would appear in the file (lists, not arrays) for error messages."""
    return value.tolist() if isinstance(value, np.ndarray) else value


@dataclass(frozen=True, eq=False)
class PathSamples:
    """Samples of a reconstructed path; arrays are read-only, batch axis first."""

    s: NDArray[np.float64]  # (n,) arc length, mm
    xyz: NDArray[np.float64]  # (n, 3) centre line, mm
    tangent: NDArray[np.float64]  # (n, 3)
    normal: NDArray[np.float64]  # (n, 3)
    binormal: NDArray[np.float64]  # (n, 3)
    kappa: NDArray[np.float64]  # (n,) 1/mm
    tau: NDArray[np.float64]  # (n,) 1/mm

    @property
    def frames(self) -> NDArray[np.float64]:
        """(n, 3, 3) frames, rows T, N, B."""
        return np.stack([self.tangent, self.normal, self.binormal], axis=1)

    def __len__(self) -> int:
        return int(self.s.size)


class Nodes(NamedTuple):
    """Hermite interpolation nodes (Section 3.2): arc length, curvature, torsion."""

    s: NDArray[np.float64]
    kappa: NDArray[np.float64]
    tau: NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class PipePath:
    """A pipe centre line: nodes (s, kappa, tau), start pose, theta (Eq. 23), diameter.

    Node arc lengths start at 0 and increase strictly; kappa < 0 bends the other way (the
    normal reversed: bend reversal, docs/manufacturing.md); values are in mm and
    1/mm. Invalid values raise :class:`fpro.errors.InputError` naming the field
    (e.g. ``nodes[3].s``). Arrays are read-only; :meth:`sample` results are cached.
    """

    nodes_s: NDArray[np.float64]
    nodes_kappa: NDArray[np.float64]
    nodes_tau: NDArray[np.float64]
    start: StartPose
    diameter: float
    name: str | None = None
    theta: float = 0.0
    _cache: dict[tuple[float, str], PathSamples] = field(
        default_factory=dict, init=False, repr=False
    )

    def __post_init__(self) -> None:
        columns = []
        for key, raw in (("s", self.nodes_s), ("kappa", self.nodes_kappa),
                         ("tau", self.nodes_tau)):
            arr = np.array(raw, dtype=np.float64)
            if arr.ndim != 1:
                raise InputError("must be a 1-D array", field=f"nodes.{key}", value=_plain(raw))
            columns.append(arr)
        s, kappa, tau = columns
        if not s.size == kappa.size == tau.size:
            raise InputError("s, kappa and tau need the same number of nodes", field="nodes",
                             value=(s.size, kappa.size, tau.size))
        if s.size < 2:
            raise InputError("need at least 2 nodes", field="nodes", value=int(s.size))
        for key, arr in (("s", s), ("kappa", kappa), ("tau", tau)):
            bad = np.flatnonzero(~np.isfinite(arr))
            if bad.size:
                raise InputError("must be finite", field=f"nodes[{bad[0]}].{key}",
                                 value=float(arr[bad[0]]))
        if s[0] != 0.0:
            raise InputError("the first node must be at s = 0", field="nodes[0].s",
                             value=float(s[0]))
        bad = np.flatnonzero(np.diff(s) <= 0.0)
        if bad.size:
            i = int(bad[0]) + 1
            raise InputError(f"must be greater than nodes[{i - 1}].s = {float(s[i - 1])!r} "
                             "(strictly increasing)", field=f"nodes[{i}].s", value=float(s[i]))
        if not isinstance(self.start, StartPose):
            raise InputError("must be a StartPose", field="start", value=self.start)
        diameter = _number(self.diameter, "diameter")
        if diameter <= 0.0:
            raise InputError("must be > 0", field="diameter", value=diameter)
        if self.name is not None and not isinstance(self.name, str):
            raise InputError("must be a string", field="name", value=self.name)
        theta = _number(self.theta, "theta")
        object.__setattr__(self, "nodes_s", _readonly(s))
        object.__setattr__(self, "nodes_kappa", _readonly(kappa))
        object.__setattr__(self, "nodes_tau", _readonly(tau))
        object.__setattr__(self, "diameter", diameter)
        object.__setattr__(self, "theta", theta)

    # -- geometry ------------------------------------------------------------------------

    @property
    def nodes(self) -> Nodes:
        """The nodes as (s, kappa, tau) arrays."""
        return Nodes(self.nodes_s, self.nodes_kappa, self.nodes_tau)

    @property
    def length(self) -> float:
        """Arc length of the path (the last node's s), mm."""
        return float(self.nodes_s[-1])

    @property
    def start_frame(self) -> NDArray[np.float64]:
        """Frenet frame at s = 0: the start frame rotated by theta about T0 (Eq. 23)."""
        from fpro.geometry.frenet import rotate_frame_about_tangent

        return rotate_frame_about_tangent(self.start.frame, self.theta)

    def sample(self, spacing: float = 1.0, method: str = "magnus") -> PathSamples:
        """Samples at equal steps of at most ``spacing`` mm per segment, every node included.

        Integrated with ``method`` ("magnus" or "rk4") in steps of at most
        ``INTEGRATION_STEP_MM``; cached per (spacing, method).
        """
        from fpro.geometry.frenet import METHODS, integrate_profile

        spacing = _check_spacing(spacing, self.length)
        if method not in METHODS:
            raise InputError(f"must be one of {', '.join(METHODS)}", field="method",
                             value=method)
        key = (spacing, method)
        if key not in self._cache:
            s, xyz, frames, kappa, tau = integrate_profile(
                self.nodes_s, self.nodes_kappa, self.nodes_tau, self.start.position,
                self.start_frame, spacing, method, max_step=INTEGRATION_STEP_MM)
            self._cache[key] = PathSamples(
                s=_readonly(s), xyz=_readonly(xyz),
                tangent=_readonly(frames[:, 0].copy()), normal=_readonly(frames[:, 1].copy()),
                binormal=_readonly(frames[:, 2].copy()), kappa=_readonly(kappa),
                tau=_readonly(tau))
        return self._cache[key]

    def sample_at(self, s: ArrayLike, method: str = "magnus") -> PathSamples:
        """Samples at arbitrary arc lengths ``s`` in [0, length] (any order).

        Each point is one integrator step (at most ``INTEGRATION_STEP_MM``) from the
        preceding sample of ``sample(INTEGRATION_STEP_MM)``, so both agree to that accuracy.
        """
        from fpro.geometry.frenet import advance_partial
        from fpro.geometry.hermite import hermite_eval

        query = np.asarray(s, dtype=np.float64).reshape(-1)
        if not np.all(np.isfinite(query)) or np.any((query < 0.0) | (query > self.length)):
            raise InputError(f"must lie in [0, {self.length!r}]", field="s",
                             value=_plain(query[:5]))
        base = self.sample(INTEGRATION_STEP_MM, method)
        i = np.clip(np.searchsorted(base.s, query, side="right") - 1, 0, base.s.size - 1)
        seg = np.clip(np.searchsorted(self.nodes_s, base.s[i], side="right") - 1, 0,
                      self.nodes_s.size - 2)
        s0 = self.nodes_s[seg]
        seg_len = self.nodes_s[seg + 1] - s0
        pos, frm = advance_partial(
            base.xyz[i], base.frames[i], self.nodes_kappa[seg], self.nodes_kappa[seg + 1],
            self.nodes_tau[seg], self.nodes_tau[seg + 1], seg_len,
            np.minimum(base.s[i] - s0, seg_len), np.minimum(query - s0, seg_len),
            method=method)
        return PathSamples(
            s=_readonly(query.copy()), xyz=_readonly(pos),
            tangent=_readonly(frm[:, 0].copy()), normal=_readonly(frm[:, 1].copy()),
            binormal=_readonly(frm[:, 2].copy()),
            kappa=_readonly(hermite_eval(self.nodes_s, self.nodes_kappa, query)),
            tau=_readonly(hermite_eval(self.nodes_s, self.nodes_tau, query)))

    def resample(self, spacing: float = 1.0, method: str = "magnus") -> PathSamples:
        """Samples at exactly uniform arc length 0, spacing, 2 spacing, ..., plus the end."""
        spacing = _check_spacing(spacing, self.length)
        s = np.arange(math.ceil(self.length / spacing * (1.0 - 1e-12))) * spacing
        return self.sample_at(np.append(s, self.length), method)

    @property
    def end_position(self) -> NDArray[np.float64]:
        """r(s_T) at the default sampling (1 mm Magnus steps)."""
        return self.sample().xyz[-1]

    @property
    def end_tangent(self) -> NDArray[np.float64]:
        """T(s_T) at the default sampling."""
        return self.sample().tangent[-1]

    @property
    def end_frame(self) -> NDArray[np.float64]:
        """(3, 3) frame at s_T, rows T, N, B, at the default sampling."""
        return self.sample().frames[-1]

    # -- exchange format -----------------------------------------------------------------

    def to_dict(self, spacing: float | None = 1.0, method: str = "magnus") -> dict[str, Any]:
        """The path-file document (docs/path-format.md); with ``samples`` when ``spacing``."""
        doc: dict[str, Any] = {"units": UNITS}
        if self.name is not None:
            doc["name"] = self.name
        doc["diameter"] = self.diameter
        doc["start"] = {
            "position": self.start.position.tolist(),
            "tangent": self.start.tangent.tolist(),
            "normal": self.start.normal.tolist(),
        }
        doc["theta"] = self.theta
        doc["nodes"] = [
            {"s": s, "kappa": k, "tau": t}
            for s, k, t in zip(self.nodes_s.tolist(), self.nodes_kappa.tolist(),
                               self.nodes_tau.tolist(), strict=True)
        ]
        if spacing is not None:
            smp = self.sample(spacing, method)
            doc["samples"] = {
                "spacing": float(spacing),
                "method": method,
                "s": smp.s.tolist(),
                "xyz": smp.xyz.tolist(),
                "tangent": smp.tangent.tolist(),
                "normal": smp.normal.tolist(),
                "binormal": smp.binormal.tolist(),
                "kappa": smp.kappa.tolist(),
                "tau": smp.tau.tolist(),
            }
        return doc

    @classmethod
    def from_dict(cls, doc: Any, file: str | Path | None = None) -> PipePath:
        """Parse and validate a path-file document; errors name ``file``, field and value."""
        try:
            return _parse(doc)
        except InputError as exc:
            raise exc.with_file(file) if file is not None else exc from None

    @classmethod
    def load(cls, file: str | Path) -> PipePath:
        """Read a path file (JSON); a missing or malformed file is an InputError."""
        try:
            text = Path(file).read_text(encoding="utf-8")
        except FileNotFoundError:
            raise InputError("file not found", file=file) from None
        except (OSError, UnicodeDecodeError) as exc:
            raise InputError(f"cannot read: {exc}", file=file) from None
        try:
            doc = json.loads(text)
        except json.JSONDecodeError as exc:
            raise InputError(f"malformed JSON: {exc.msg} at line {exc.lineno} column "
                             f"{exc.colno}", file=file) from None
        return cls.from_dict(doc, file=file)

    def save(self, file: str | Path, spacing: float | None = 1.0, method: str = "magnus") -> None:
        """Write the path file atomically (with samples when ``spacing`` is given)."""
        atomic_write_text(file, dumps(self.to_dict(spacing, method)))

    # -- exports -------------------------------------------------------------------------

    def to_mesh(self, spacing: float = 1.0, sections: int = 24) -> trimesh.Trimesh:
        """Closed tube of the pipe diameter around the centre line (watertight, capped)."""
        from fpro.geometry.mesh import MIN_SECTIONS, tube_mesh

        if isinstance(sections, bool) or not isinstance(sections, int) or sections < MIN_SECTIONS:
            raise InputError(f"must be an integer >= {MIN_SECTIONS}", field="sections",
                             value=sections)
        smp = self.sample(spacing)
        return tube_mesh(smp.xyz, smp.normal, smp.binormal, 0.5 * self.diameter, sections)

    def mesh_bytes(self, file_type: str, spacing: float = 1.0, sections: int = 24) -> bytes:
        """The tube mesh encoded as ``file_type`` (stl, ply or obj)."""
        if file_type not in MESH_FORMATS:
            raise InputError(f"mesh format must be one of {', '.join(MESH_FORMATS)}",
                             field="mesh", value=file_type)
        data = self.to_mesh(spacing, sections).export(file_type=file_type)
        return data.encode("utf-8") if isinstance(data, str) else bytes(data)

    def export_mesh(self, file: str | Path, spacing: float = 1.0, sections: int = 24) -> None:
        """Write the tube mesh, format by suffix (.stl, .ply, .obj), atomically."""
        atomic_write_bytes(file, self.mesh_bytes(mesh_format(file), spacing, sections))

    def csv_text(self, spacing: float = 1.0) -> str:
        """Centre line as CSV: s, x, y, z (mm), tangent, kappa, tau (1/mm)."""
        smp = self.sample(spacing)
        table = np.column_stack([smp.s, smp.xyz, smp.tangent, smp.kappa, smp.tau])
        lines = [",".join(CSV_COLUMNS)]
        lines += [",".join(repr(v) for v in row) for row in table.tolist()]
        return "\n".join(lines) + "\n"

    def export_csv(self, file: str | Path, spacing: float = 1.0) -> None:
        """Write the centre-line CSV atomically."""
        atomic_write_text(file, self.csv_text(spacing))


def dumps(doc: Any, indent: str = "  ", _level: int = 0) -> str:
    """JSON text of a path document: objects indented, each list of numbers on one line
    (so samples read as one row per point). Floats keep their exact repr (lossless)."""
    pad, inner = indent * _level, indent * (_level + 1)
    if isinstance(doc, Mapping):
        if not doc:
            return "{}"
        items = [f"{inner}{json.dumps(str(k))}: {dumps(v, indent, _level + 1)}"
                 for k, v in doc.items()]
        return "{\n" + ",\n".join(items) + "\n" + pad + "}" + ("\n" if _level == 0 else "")
    if isinstance(doc, list) and doc and all(isinstance(v, list) for v in doc):
        rows = [f"{inner}{dumps(v, indent, _level + 1)}" for v in doc]
        return "[\n" + ",\n".join(rows) + "\n" + pad + "]"
    if isinstance(doc, list) and any(isinstance(v, Mapping) for v in doc):
        rows = [f"{inner}{json.dumps(v, allow_nan=False)}" for v in doc]
        return "[\n" + ",\n".join(rows) + "\n" + pad + "]"
    return json.dumps(doc, allow_nan=False)


CSV_COLUMNS = ("s_mm", "x_mm", "y_mm", "z_mm", "tx", "ty", "tz", "kappa_per_mm", "tau_per_mm")


def mesh_format(file: str | Path) -> str:
    """Mesh format from the file suffix; InputError for an unsupported one."""
    suffix = Path(file).suffix.lower().lstrip(".")
    if suffix not in MESH_FORMATS:
        raise InputError(f"mesh file must end in {', '.join('.' + f for f in MESH_FORMATS)}",
                         field="mesh", value=str(file))
    return suffix


def _check_spacing(spacing: Any, length: float) -> float:
    value = _number(spacing, "spacing")
    if value <= 0.0:
        raise InputError("must be > 0", field="spacing", value=value)
    if length / value > MAX_SAMPLES:
        raise InputError(f"gives more than {MAX_SAMPLES} samples over {length:g} mm",
                         field="spacing", value=value)
    return value


def _require(doc: Mapping[str, Any], key: str, where: str) -> Any:
    if key not in doc:
        raise InputError("missing key", field=f"{where}{key}")
    return doc[key]


def _mapping(value: Any, field_name: str, allowed: Sequence[str]) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise InputError("must be an object", field=field_name, value=value)
    unknown = [k for k in value if k not in allowed]
    if unknown:
        prefix = f"{field_name}." if field_name else ""
        raise InputError(f"unknown key (expected one of {', '.join(allowed)})",
                         field=f"{prefix}{unknown[0]}")
    return value


def _parse(doc: Any) -> PipePath:
    """Validate the document structure, then build the path (which validates the values)."""
    if not isinstance(doc, Mapping):
        raise InputError("the path file must hold a JSON object", field="(top level)",
                         value=type(doc).__name__)
    _mapping(doc, "", _TOP_KEYS)
    units = _require(doc, "units", "")
    if units != UNITS:
        raise InputError(f'must be "{UNITS}"', field="units", value=units)
    diameter = _number(_require(doc, "diameter", ""), "diameter")
    name = doc.get("name")
    if name is not None and not isinstance(name, str):
        raise InputError("must be a string", field="name", value=name)
    theta = _number(doc.get("theta", 0.0), "theta")
    start = _mapping(_require(doc, "start", ""), "start", ("position", "tangent", "normal"))
    pose = StartPose(
        _vector3(_require(start, "position", "start."), "start.position"),
        _vector3(_require(start, "tangent", "start."), "start.tangent"),
        _vector3(_require(start, "normal", "start."), "start.normal"),
    )
    raw_nodes = _require(doc, "nodes", "")
    if not isinstance(raw_nodes, list):
        raise InputError("must be a list of {s, kappa, tau} objects", field="nodes",
                         value=type(raw_nodes).__name__)
    values: dict[str, list[float]] = {"s": [], "kappa": [], "tau": []}
    for i, node in enumerate(raw_nodes):
        node = _mapping(node, f"nodes[{i}]", ("s", "kappa", "tau"))
        for key, column in values.items():
            column.append(_number(_require(node, key, f"nodes[{i}]."), f"nodes[{i}].{key}"))
    samples = doc.get("samples")
    if samples is not None and not isinstance(samples, Mapping):
        raise InputError("must be an object (derived; ignored on load)", field="samples",
                         value=type(samples).__name__)
    return PipePath(np.array(values["s"]), np.array(values["kappa"]), np.array(values["tau"]),
                    pose, diameter, name, theta)

"""The scene file schema (pydantic), units mm.

A scene is a box of free space (``bounds``), obstacles inside it, ports on the parts, and
the pipes (routing tasks) that join two ports, plus the manufacturing limits of the pipes
(Eq. 11, Eq. 19-20). ``docs/scene-format.md`` documents every key with a complete example.
"""

from __future__ import annotations

import itertools
from typing import Annotated, Literal

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)
from pydantic_core import InitErrorDetails, PydanticCustomError

from fpro.manufacturing.params import AxisLimits, BendLimits, MachineParams, RadiusForm

Vec3 = tuple[float, float, float]
Positive = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]


class _Strict(BaseModel):
    """Unknown keys are errors; NaN and infinity are not numbers a scene can hold."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


def _unit(v: Vec3, what: str) -> Vec3:
    n = float(np.linalg.norm(v))
    if n < 1e-12:
        raise ValueError(f"{what} must be a non-zero vector")
    return (v[0] / n, v[1] / n, v[2] / n)


class Bounds(_Strict):
    """The routing box; everything outside it counts as obstacle."""

    min: Vec3
    max: Vec3

    @model_validator(mode="after")
    def _ordered(self) -> Bounds:
        if not all(a < b for a, b in zip(self.min, self.max, strict=True)):
            raise ValueError(f"bounds.min must be below bounds.max on every axis, got {self}")
        return self


class _Obstacle(_Strict):
    """Common pose of every obstacle: a position and either an axis or Euler angles.

    The obstacle's own frame has its symmetry axis along local z. ``axis`` turns local z onto
    the given direction; ``rotation_deg`` (x, y, z Euler angles in degrees, applied about the
    fixed axes in that order) is the general form. Give at most one of them.
    """

    name: str | None = None
    position: Vec3 = (0.0, 0.0, 0.0)
    axis: Vec3 | None = None
    rotation_deg: Vec3 | None = None
    clearance: NonNegative = 0.0

    @field_validator("axis")
    @classmethod
    def _axis_unit(cls, v: Vec3 | None) -> Vec3 | None:
        return None if v is None else _unit(v, "axis")

    @model_validator(mode="after")
    def _one_rotation(self) -> _Obstacle:
        if self.axis is not None and self.rotation_deg is not None:
            raise ValueError("give either axis or rotation_deg, not both")
        return self

    def rotation(self) -> np.ndarray:
        """Local-to-world rotation matrix (3, 3); columns are the local axes."""
        if self.rotation_deg is not None:
            return euler_xyz_deg(self.rotation_deg)
        if self.axis is not None:
            return rotation_z_to(np.asarray(self.axis))
        return np.eye(3)


class BoxObstacle(_Obstacle):
    """Axis-aligned (in its own frame) box centred on ``position``."""

    type: Literal["box"]
    size: tuple[Positive, Positive, Positive]


class SphereObstacle(_Obstacle):
    type: Literal["sphere"]
    radius: Positive


class CylinderObstacle(_Obstacle):
    """Solid cylinder centred on ``position``, ``length`` along the axis."""

    type: Literal["cylinder"]
    radius: Positive
    length: Positive


class ConeObstacle(_Obstacle):
    """Solid frustum centred on ``position``: ``radius_start`` at -length/2, ``radius_end`` at +."""

    type: Literal["cone"]
    radius_start: NonNegative
    radius_end: NonNegative
    length: Positive

    @model_validator(mode="after")
    def _not_degenerate(self) -> ConeObstacle:
        if self.radius_start == 0 and self.radius_end == 0:
            raise ValueError("a cone needs radius_start > 0 or radius_end > 0")
        return self


class TorusObstacle(_Obstacle):
    """Ring (flange) in the plane normal to the axis: ``major_radius`` to the tube centre."""

    type: Literal["torus"]
    major_radius: Positive
    minor_radius: Positive

    @model_validator(mode="after")
    def _ring(self) -> TorusObstacle:
        if self.minor_radius >= self.major_radius:
            raise ValueError("minor_radius must be below major_radius")
        return self


class CapsuleObstacle(_Obstacle):
    """Segment of ``length`` along the axis, centred on ``position``, swept by ``radius``."""

    type: Literal["capsule"]
    radius: Positive
    length: Positive


class RevolveObstacle(_Obstacle):
    """Solid of revolution about the axis: ``profile`` lists stations ``[z, r]`` (mm).

    ``z`` is measured along the axis from ``position`` and must increase; the radius is
    linear between stations. A stack of cylinders and cones in one piece: an engine casing.
    """

    type: Literal["revolve"]
    profile: list[tuple[float, NonNegative]] = Field(min_length=2)

    @field_validator("profile")
    @classmethod
    def _increasing(cls, v: list[tuple[float, float]]) -> list[tuple[float, float]]:
        z = [p[0] for p in v]
        if any(b <= a for a, b in itertools.pairwise(z)):
            raise ValueError("profile stations must have strictly increasing z")
        if max(p[1] for p in v) <= 0:
            raise ValueError("profile needs a station with r > 0")
        return v


#: Millimetres per unit of the lengths a mesh or CAD file may be drawn in.
LENGTH_UNITS_MM: dict[str, float] = {"mm": 1.0, "m": 1000.0, "inch": 25.4}
LengthUnit = Literal["mm", "m", "inch"]
#: Suffixes of the CAD (B-rep) files read through OpenCASCADE (``fpro.cad``).
CAD_SUFFIXES = (".step", ".stp", ".iges", ".igs")


class MeshObstacle(_Obstacle):
    """A CAD mesh (STL, OBJ or PLY), ``file`` relative to the scene file, drawn in ``units``.

    The mesh is converted to mm, scaled by ``scale`` about its own origin, then rotated and
    moved by the pose. A STEP or IGES ``file`` is read as a ``cad`` obstacle.
    """

    type: Literal["mesh"]
    file: str = Field(min_length=1)
    scale: Positive | tuple[Positive, Positive, Positive] = 1.0
    units: LengthUnit = "mm"

    @property
    def scale_mm(self) -> tuple[float, float, float]:
        """``scale`` times the unit's millimetres, per axis."""
        factor = LENGTH_UNITS_MM[self.units]
        return tuple(float(v) * factor for v in np.broadcast_to(self.scale, 3))  # type: ignore[return-value]


class CadObstacle(_Obstacle):
    """A STEP or IGES part or assembly, ``file`` relative to the scene file (docs/scene-format.md).

    Every solid becomes its own obstacle, named after its product (``name/part`` when the
    obstacle has a ``name``), tessellated within ``tolerance`` mm (chordal deviation) and
    ``angular_tolerance_deg``. Lengths are converted from the unit the file declares;
    ``units`` overrides a file whose declared unit is wrong (with a warning).
    """

    type: Literal["cad"]
    file: str = Field(min_length=1)
    scale: Positive | tuple[Positive, Positive, Positive] = 1.0
    units: LengthUnit | None = None
    tolerance: Positive = Field(0.1, description="chordal tessellation tolerance, mm")
    angular_tolerance_deg: Annotated[float, Field(gt=0, le=90)] = 20.0


Obstacle = Annotated[
    BoxObstacle
    | SphereObstacle
    | CylinderObstacle
    | ConeObstacle
    | TorusObstacle
    | CapsuleObstacle
    | RevolveObstacle
    | MeshObstacle
    | CadObstacle,
    Field(discriminator="type"),
]


class PortSpec(_Strict):
    """A pipe end on a part: ``direction`` points out of the part into free space."""

    name: str = Field(min_length=1)
    position: Vec3
    direction: Vec3
    diameter: Positive = 25.0

    @field_validator("direction")
    @classmethod
    def _direction_unit(cls, v: Vec3) -> Vec3:
        return _unit(v, "direction")


class PipeSpec(_Strict):
    """A routing task: a pipe from port ``start`` to port ``target``."""

    name: str = Field(min_length=1)
    start: str
    target: str
    diameter: Positive = 25.0
    clearance: NonNegative = 0.0
    #: surface gap this pipe keeps to every other pipe, mm; None: the scene's
    pipe_clearance: NonNegative | None = None

    @model_validator(mode="after")
    def _two_ports(self) -> PipeSpec:
        if self.start == self.target:
            raise ValueError("start and target must be different ports")
        return self


_LIMIT_FIELDS = BendLimits.model_fields
_MACHINE_FIELDS = MachineParams.model_fields


class ManufacturingSpec(_Strict):
    """Bending limits (Eq. 11, 19-20) and die-mapping parameters (Eq. 1-10) of the pipes.

    Ranges default to Eq. (20): kappa in [0, 1/R_min], tau in [-1/(2 R_min), 1/(2 R_min)].
    """

    # the defaults are BendLimits' and MachineParams' own (written once, there)
    R_min_mm: Positive = _LIMIT_FIELDS["R_min_mm"].default
    kappa_range: tuple[float, float] | None = None
    tau_range: tuple[float, float] | None = None
    bend_reversal: bool = _LIMIT_FIELDS["bend_reversal"].default
    torsion_ratio_max: Positive = _LIMIT_FIELDS["torsion_ratio_max"].default
    k: Positive = _MACHINE_FIELDS["k"].default
    A0_mm: Positive = _MACHINE_FIELDS["A0_mm"].default
    v_z_mm_s: Positive = _MACHINE_FIELDS["v_z_mm_s"].default
    radius_form: RadiusForm = _MACHINE_FIELDS["radius_form"].default
    axes: AxisLimits = AxisLimits()

    @model_validator(mode="after")
    def _valid_limits(self) -> ManufacturingSpec:
        self.limits  # noqa: B018 - raises ValueError on inconsistent ranges
        return self

    @property
    def limits(self) -> BendLimits:
        return BendLimits(
            R_min_mm=self.R_min_mm, kappa_range=self.kappa_range, tau_range=self.tau_range,
            bend_reversal=self.bend_reversal, torsion_ratio_max=self.torsion_ratio_max,
        )

    @property
    def machine(self) -> MachineParams:
        return MachineParams(
            k=self.k, A0_mm=self.A0_mm, v_z_mm_s=self.v_z_mm_s, radius_form=self.radius_form,
            axes=self.axes,
        )


class SceneSpec(_Strict):
    """A whole scene file."""

    name: str = "scene"
    description: str = ""
    bounds: Bounds
    resolution: Positive = Field(5.0, description="voxel size of the collision field, mm")
    max_memory_mb: Positive = Field(
        256.0, description="the field grid is coarsened (with a warning) to stay below this"
    )
    obstacles: list[Obstacle] = Field(default_factory=list)
    ports: list[PortSpec] = Field(default_factory=list)
    pipes: list[PipeSpec] = Field(default_factory=list)
    manufacturing: ManufacturingSpec = Field(default_factory=ManufacturingSpec)
    pipe_clearance: NonNegative = Field(
        5.0, description="smallest surface gap between two pipes, mm (docs/layout.md)"
    )

    @model_validator(mode="after")
    def _one_pipe_per_port(self) -> SceneSpec:
        """A port serves at most one pipe (docs/layout.md)."""
        owner: dict[str, str] = {}
        for i, pipe in enumerate(self.pipes):
            for end in ("start", "target"):
                port = getattr(pipe, end)
                if port in owner:
                    message = (f"port {port!r} serves two pipes, {owner[port]!r} and "
                               f"{pipe.name!r}: a port serves at most one pipe")
                    raise ValidationError.from_exception_data("SceneSpec", [InitErrorDetails(
                        type=PydanticCustomError("port_reused", message.replace("{", "{{")),
                        loc=("pipes", i, end), input=port)])  # fmt: skip
                owner[port] = pipe.name
        return self


def euler_xyz_deg(angles: Vec3) -> np.ndarray:
    """Rotation matrix of extrinsic x, then y, then z rotations (degrees)."""
    ax, ay, az = np.radians(angles)
    cx, sx, cy, sy, cz, sz = np.cos(ax), np.sin(ax), np.cos(ay), np.sin(ay), np.cos(az), np.sin(az)
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rz @ ry @ rx


def rotation_z_to(axis: np.ndarray) -> np.ndarray:
    """A rotation matrix whose third column is the unit vector ``axis``."""
    z = axis / np.linalg.norm(axis)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.column_stack([x, y, z])

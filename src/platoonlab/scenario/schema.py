"""The scenario file: one validated schema shared by every engine.

A scenario is a TOML file (see ``platoonlab scenario show paper``). Every number is
checked on load; an invalid file raises :class:`~platoonlab.errors.ScenarioError`
whose message names the field and what it accepts.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import Field, ValidationError, field_validator, model_validator

from platoonlab.control.base import CONTROLLER_TYPES
from platoonlab.control.plugins import PluginError
from platoonlab.model.robot import PRESETS
from platoonlab.scenario.uncertainty import UncertaintySet
from platoonlab.validation import (
    NAME_RE,
    NAME_RULE,
    FiniteFloat,
    FrictionCoeff,
    Name,
    NonNegFloat,
    PosFloat,
    StrictModel,
    format_validation_error,
    repeated,
    shorten,
)

Point = tuple[FiniteFloat, FiniteFloat]

#: Bounds of the time fields (s): what the kernel's step counters represent exactly.
DT_MIN, DT_MAX = 1e-6, 1.0
PERIOD_MAX = 10.0
DURATION_MAX = 1e6
#: Most physics steps in one control period.
SUBSTEPS_MAX = 100_000
#: Bounds of the path's size and sampling (m).
LENGTH_MAX = 1e5
SPACING_MIN = 1e-4


def _between(lo: float, hi: float, *, lo_open: bool = False) -> Any:
    return Field(gt=lo, le=hi, allow_inf_nan=False) if lo_open else Field(ge=lo, le=hi, allow_inf_nan=False)


class Timing(StrictModel):
    """Physics step, control period and duration (docs/model.md §10.1)."""

    dt: Annotated[float, _between(DT_MIN, DT_MAX)] = 0.001
    control_period: Annotated[float, _between(DT_MIN, PERIOD_MAX)] = 0.01
    duration: Annotated[float, _between(0.0, DURATION_MAX, lo_open=True)] = 75.0
    steady_after: NonNegFloat = 5.0
    integrator: Literal["rk4", "semi_implicit_euler"] = "rk4"

    @model_validator(mode="after")
    def _multiples(self) -> Timing:
        ratio = self.control_period / self.dt
        if ratio > SUBSTEPS_MAX + 0.5:
            raise ValueError(
                f"timing.control_period: at most {SUBSTEPS_MAX} physics steps of timing.dt ="
                f" {self.dt:g} s, got {ratio:.4g}"
            )
        if abs(ratio - round(ratio)) > 1e-6 * ratio or round(ratio) < 1:
            raise ValueError(
                f"timing.control_period: must be a whole multiple of timing.dt = {self.dt:g} s,"
                f" got {self.control_period:g} s ({ratio:.4g} steps)"
            )
        n = self.duration / self.control_period
        if abs(n - round(n)) > 1e-6 * n or round(n) < 1:
            raise ValueError(
                f"timing.duration: must be a whole multiple of timing.control_period ="
                f" {self.control_period:g} s, got {self.duration:g} s"
            )
        if self.steady_after >= self.duration:
            raise ValueError(
                f"timing.steady_after: must be below timing.duration = {self.duration:g} s,"
                f" got {self.steady_after:g} s"
            )
        return self

    @property
    def substeps(self) -> int:
        """Physics steps per control period."""
        return int(round(self.control_period / self.dt))

    @property
    def n_control(self) -> int:
        """Number of control periods; samples are taken at k = 0 … n_control."""
        return int(round(self.duration / self.control_period))


class PathConfig(StrictModel):
    """The path the platoon follows."""

    kind: Literal["lemniscate", "circle", "csv", "points"] = "lemniscate"
    alpha: Annotated[float, _between(0.0, LENGTH_MAX, lo_open=True)] = 10.0
    radius: Annotated[float, _between(0.0, LENGTH_MAX, lo_open=True)] = 5.0
    center: Point = (0.0, 0.0)
    file: str | None = None
    points: list[Point] | None = None
    closed: bool = True
    spacing: Annotated[float, _between(SPACING_MIN, LENGTH_MAX)] = 0.05

    @model_validator(mode="after")
    def _source(self) -> PathConfig:
        if self.kind == "csv" and not self.file:
            raise ValueError("path.file: required when path.kind = 'csv' (a CSV of x, y points)")
        if self.kind == "points" and self.points is None:
            raise ValueError("path.points: required when path.kind = 'points' ([[x, y], ...])")
        return self


class RobotConfig(StrictModel):
    """A robot: a preset with optional overrides and a payload."""

    preset: Literal["burger", "waffle", "paper"] = "paper"
    mass: PosFloat | None = None
    inertia: PosFloat | None = None
    wheel_radius: PosFloat | None = None
    half_track: PosFloat | None = None
    torque_limit: PosFloat | None = None
    payload: NonNegFloat = 0.0

    def resolved(self) -> dict[str, float]:
        """Preset values with the overrides applied and the payload added to the mass."""
        base = PRESETS[self.preset]
        vals = {
            k: getattr(self, k) if getattr(self, k) is not None else getattr(base, k)
            for k in ("mass", "inertia", "wheel_radius", "half_track", "torque_limit")
        }
        vals["mass"] += self.payload
        return vals


class RobotOverride(RobotConfig):
    """Per-robot changes to :attr:`PlatoonConfig.robot` (``index`` 0 is the leader)."""

    index: int = Field(ge=0)
    preset: Literal["burger", "waffle", "paper"] | None = None  # type: ignore[assignment]


class Region(StrictModel):
    """An axis-aligned rectangle ``x = [min, max]``, ``y = [min, max]`` (m)."""

    x: Point
    y: Point

    @model_validator(mode="after")
    def _size(self) -> Region:
        for axis in ("x", "y"):
            lo, hi = getattr(self, axis)
            if not hi > lo:
                raise ValueError(f"{axis} must be [min, max] with max > min, got [{lo:g}, {hi:g}]")
        return self


class PayloadEvent(StrictModel):
    """A load picked up (Δm > 0) or dropped (Δm < 0) by a robot (docs/model.md §5.2).

    Fires once per robot: at the first control instant t_k ≥ ``at``, or at the first
    control instant the robot's centre is inside ``region``. The plant's m and J change;
    the controller is not told.
    """

    robot: int | Literal["all"] = "all"
    at: NonNegFloat | None = None
    region: Region | None = None
    delta_mass: FiniteFloat
    delta_inertia: FiniteFloat = 0.0

    @field_validator("robot")
    @classmethod
    def _robot(cls, value: int | str) -> int | str:
        if isinstance(value, int) and value < 0:
            raise ValueError(f"must be a robot index ≥ 0 or 'all', got {value}")
        return value

    @model_validator(mode="after")
    def _trigger(self) -> PayloadEvent:
        if (self.at is None) == (self.region is None):
            raise ValueError("give exactly one of 'at' (a time, s) or 'region' (x, y ranges)")
        return self


class PlatoonConfig(StrictModel):
    """Robots, desired gap and speed, and the reference scheme (paper Algorithm 1)."""

    n_robots: int = Field(default=3, ge=1, le=10_000)
    gap: PosFloat = 1.0
    speed: PosFloat = 2.0
    start_s: NonNegFloat = 0.0
    #: Seconds over which the references accelerate from rest to ``speed``; 0 is the
    #: paper's step start (references already at speed while the robots are at rest).
    ramp_up: NonNegFloat = 0.0
    reference: Literal["predecessor_target", "predecessor_position"] = "predecessor_target"
    algorithm: Literal["interpolated", "index"] = "interpolated"
    #: What a follower knows (docs/model.md §8.5): its predecessor only (the paper), or
    #: also the leader's broadcast arc position and speed, blended in with ``leader_weight``.
    information: Literal["predecessor", "predecessor_leader"] = "predecessor"
    leader_weight: Annotated[float, Field(ge=0, le=1, allow_inf_nan=False)] = 0.5
    #: Spacing policy (docs/model.md §8.6): the gap ``gap`` (constant, the paper), or
    #: ``gap`` + ``headway`` · v with the follower's speed v (time headway).
    spacing: Literal["constant_spacing", "time_headway"] = "time_headway"
    headway: Annotated[float, Field(ge=0, le=10, allow_inf_nan=False)] = 0.25
    #: Reference speed of a follower (docs/model.md §8.6): v_d (none, the paper), the
    #: predecessor's communicated speed (speed), and also its curvature (speed_curvature).
    feed_forward: Literal["none", "speed", "speed_curvature"] = "speed"
    robot: RobotConfig = RobotConfig()
    overrides: list[RobotOverride] = []
    names: list[Name] | None = None
    payload_events: list[PayloadEvent] = []

    @model_validator(mode="after")
    def _check(self) -> PlatoonConfig:
        for o in self.overrides:
            if o.index >= self.n_robots:
                raise ValueError(
                    f"platoon.overrides.index: {o.index} is not a robot (0 … {self.n_robots - 1})"
                )
        if self.names is not None and len(self.names) != self.n_robots:
            raise ValueError(
                f"platoon.names: needs {self.n_robots} names (platoon.n_robots), got {len(self.names)}"
            )
        if self.names is not None and repeated(self.names):
            raise ValueError(f"platoon.names: must be unique, repeated: {shorten(repeated(self.names))}")
        for i, e in enumerate(self.payload_events):
            if isinstance(e.robot, int) and e.robot >= self.n_robots:
                raise ValueError(
                    f"platoon.payload_events.{i}.robot: {e.robot} is not a robot (0 … {self.n_robots - 1})"
                )
        return self

    def robot_names(self) -> list[str]:
        """Names of the robots, leader first (default robot1, robot2, …)."""
        return list(self.names) if self.names else [f"robot{i + 1}" for i in range(self.n_robots)]

    def robot_params(self, index: int) -> dict[str, float]:
        """Resolved physical parameters of robot ``index``."""
        cfg = self.robot
        for o in self.overrides:
            if o.index == index:
                upd = {k: v for k, v in o.model_dump(exclude={"index"}).items() if v is not None}
                upd.setdefault("preset", cfg.preset)
                merged = cfg.model_dump() | upd
                if "payload" not in o.model_fields_set:
                    merged["payload"] = cfg.payload
                cfg = RobotConfig(**merged)
        return cfg.resolved()


class KinematicConfig(StrictModel):
    """Gains of the backstepping kinematic law (paper §Parameter Selection)."""

    k1: PosFloat = 5.0
    k2: PosFloat = 3.0
    k3: PosFloat = 2.0


class Surface(StrictModel):
    """Coulomb μ and viscous c (N·s/m per wheel) of a surface."""

    mu: FrictionCoeff = 0.10
    c: NonNegFloat = 0.30


class Zone(Surface):
    """An axis-aligned rectangle of surface; the first zone containing a point wins."""

    name: Name
    x: Point
    y: Point

    @model_validator(mode="after")
    def _size(self) -> Zone:
        for axis in ("x", "y"):
            lo, hi = getattr(self, axis)
            if not hi > lo:
                raise ValueError(
                    f"zone {self.name!r}.{axis}: must be [min, max] with max > min, got [{lo:g}, {hi:g}]"
                )
        return self


class Bump(StrictModel):
    """A cylindrical speed bump (docs/model.md §4.2)."""

    center: Point
    axis: Point = (1.0, 1.0)
    radius: PosFloat = 1.0
    height: PosFloat = 0.015
    length: PosFloat = 5.5

    @model_validator(mode="after")
    def _shape(self) -> Bump:
        if math.hypot(*self.axis) < 1e-9:
            raise ValueError("bump.axis: must be a non-zero direction [ax, ay]")
        if self.height > self.radius:
            raise ValueError(
                f"bump.height: must not exceed bump.radius = {self.radius:g} m, got {self.height:g}"
            )
        return self


Angle = Annotated[float, Field(ge=0, lt=90, allow_inf_nan=False)]


def _unit(direction: tuple[float, float]) -> None:
    if math.hypot(*direction) < 1e-9:
        raise ValueError("direction must be a non-zero vector [dx, dy]")


class Slope(StrictModel):
    """A constant slope over an oriented rectangle (docs/model.md §4.3).

    Inside the rectangle of ``length`` (along ``direction``) × ``width`` centred at
    ``center`` the ground rises along ``direction`` at ``angle_deg``: ∇h = tan β · u.
    """

    center: Point = (0.0, 0.0)
    direction: Point = (1.0, 0.0)
    length: PosFloat = 1000.0
    width: PosFloat = 1000.0
    angle_deg: Angle

    @model_validator(mode="after")
    def _dir(self) -> Slope:
        _unit(self.direction)
        return self


class Ramp(StrictModel):
    """A ramp: an up slope, a flat top of ``top_length`` and a down slope (docs/model.md §4.3).

    Travelling along ``direction`` the ground rises by ``height`` at ``angle_deg``, stays
    flat, and falls back: the height is continuous. ``center`` is the top's centre.
    """

    center: Point
    direction: Point = (1.0, 0.0)
    angle_deg: Annotated[float, Field(gt=0, lt=90, allow_inf_nan=False)]
    height: PosFloat
    top_length: NonNegFloat = 0.0
    width: PosFloat = 4.0

    @model_validator(mode="after")
    def _dir(self) -> Ramp:
        _unit(self.direction)
        return self


class RoughRoad(StrictModel):
    """A seeded rough-road profile: a sum of plane sinusoids (docs/model.md §4.4).

    ``n_waves`` components with wavelengths log-uniform in ``wavelength``, random
    directions and phases; RMS height ``amplitude``.
    """

    amplitude: PosFloat
    wavelength: tuple[PosFloat, PosFloat] = (0.5, 5.0)
    n_waves: int = Field(default=16, ge=1, le=256)
    seed: int = Field(default=0, ge=0, lt=2**63)

    @model_validator(mode="after")
    def _range(self) -> RoughRoad:
        lo, hi = self.wavelength
        if hi < lo:
            raise ValueError(f"wavelength must be [min, max] with max ≥ min, got [{lo:g}, {hi:g}]")
        return self


class Stribeck(StrictModel):
    """Stribeck parameters (also LuGre's): μ_s = static_ratio · μ_c, Stribeck speed v_s."""

    static_ratio: Annotated[float, Field(ge=1, le=10, allow_inf_nan=False)] = 1.5
    speed: PosFloat = 0.1


class LuGre(StrictModel):
    """LuGre bristle stiffness σ0 (N/m) and damping σ1 (N·s/m) per wheel; σ2 = surface c."""

    sigma0: PosFloat = 1e4
    sigma1: NonNegFloat = 100.0


class TyreWear(StrictModel):
    """Tyre wear: μ and c of a robot scale by max(floor, 1 − rate · distance travelled)."""

    mu_rate: NonNegFloat = 0.0
    c_rate: NonNegFloat = 0.0
    floor: Annotated[float, Field(gt=0, le=1, allow_inf_nan=False)] = 0.5


class WetPatch(Region):
    """A wet patch: μ and c scale from 1 at ``t_start`` linearly to their value at ``t_end``."""

    name: Name = "wet"
    mu_scale: Annotated[float, Field(gt=0, le=10, allow_inf_nan=False)] = 0.5
    c_scale: Annotated[float, Field(gt=0, le=10, allow_inf_nan=False)] = 1.0
    t_start: NonNegFloat = 0.0
    t_end: NonNegFloat = 0.0

    @model_validator(mode="after")
    def _times(self) -> WetPatch:
        if self.t_end < self.t_start:
            raise ValueError(
                f"t_end must be ≥ t_start = {self.t_start:g} s, got {self.t_end:g}"
            )
        return self


class ArenaConfig(StrictModel):
    """Friction zones, bumps, slopes, rough road, friction model and constants of the ground."""

    default: Surface = Surface()
    zones: list[Zone] = []
    bumps: list[Bump] = []
    slopes: list[Slope] = []
    ramps: list[Ramp] = []
    rough: RoughRoad | None = None
    friction_model: Literal["coulomb_viscous", "stribeck", "lugre"] = "coulomb_viscous"
    stribeck: Stribeck = Stribeck()
    lugre: LuGre = LuGre()
    wear: TyreWear | None = None
    wet_patches: list[WetPatch] = []
    lateral_mu: FrictionCoeff = 0.1
    gravity: PosFloat = 9.81
    friction_smoothing: PosFloat = 0.01
    bump_window: PosFloat = 1.5

    @field_validator("zones", "wet_patches")
    @classmethod
    def _unique(cls, items: list[Zone] | list[WetPatch]) -> list[Zone] | list[WetPatch]:
        dup = repeated(z.name for z in items)
        if dup:
            raise ValueError(f"names must be unique, repeated: {shorten(dup)}")
        return items


class Disturbance(StrictModel):
    """Bounded disturbances d_v (N) and d_ω (N·m): constant + sinusoid + seeded noise."""

    force: FiniteFloat = 0.0
    torque: FiniteFloat = 0.0
    force_amplitude: NonNegFloat = 0.0
    torque_amplitude: NonNegFloat = 0.0
    frequency: NonNegFloat = 0.0
    force_noise: NonNegFloat = 0.0
    torque_noise: NonNegFloat = 0.0


class Sensing(StrictModel):
    """Seeded Gaussian noise (standard deviations) on what the controllers measure (docs/model.md §5.3).

    Position (m, each of x and y), heading (rad), speed (m/s), yaw rate (rad/s). Drawn
    per robot and control instant from a counter-based generator, so batching does
    not change it; metrics use the true pose.
    """

    position: NonNegFloat = 0.0
    heading: NonNegFloat = 0.0
    speed: NonNegFloat = 0.0
    yaw_rate: NonNegFloat = 0.0
    seed: int = Field(default=0, ge=0, lt=2**63)


class Communication(StrictModel):
    """The predecessor-to-follower channel of Algorithm 1 (docs/model.md §5.4).

    The predecessor's reference arc length / measured position reach the follower
    ``delay`` control periods late, are broadcast every ``period`` control periods, and
    each broadcast is lost with probability ``loss``; the follower holds the last value.
    """

    delay: int = Field(default=0, ge=0, le=10_000)
    period: int = Field(default=1, ge=1, le=10_000)
    loss: Annotated[float, Field(ge=0, le=1, allow_inf_nan=False)] = 0.0
    seed: int = Field(default=0, ge=0, lt=2**63)


class Limits(StrictModel):
    """Runaway limits: a run whose state passes one stops as diverged."""

    max_speed: PosFloat = 20.0
    max_yaw_rate: PosFloat = 100.0
    max_tracking_error: PosFloat = 10.0


class Scenario(StrictModel):
    """A complete scenario: what every engine needs to run it."""

    name: Name = "custom"
    description: Annotated[str, Field(max_length=2000)] = ""
    seed: int = Field(default=0, ge=0, lt=2**63)
    timing: Timing = Timing()
    path: PathConfig = PathConfig()
    platoon: PlatoonConfig = PlatoonConfig()
    kinematic: KinematicConfig = KinematicConfig()
    arena: ArenaConfig = ArenaConfig()
    disturbance: Disturbance = Disturbance()
    sensing: Sensing | None = None
    communication: Communication | None = None
    limits: Limits = Limits()
    #: The declared uncertainty set of the bound check; ``None``: the paper's set.
    uncertainty: UncertaintySet | None = None
    controllers: dict[str, Any] = Field(default_factory=dict)

    @field_validator("controllers", mode="before")
    @classmethod
    def _controllers(cls, value: Any) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise ValueError("controllers: must be a table of [controllers.NAME] entries")
        out: dict[str, Any] = {}
        for name, cfg in value.items():
            if not isinstance(name, str) or not NAME_RE.fullmatch(name):
                raise ValueError(f"controllers.{shorten(name)}: a controller name must be {NAME_RULE}")
            if not isinstance(cfg, dict):
                cfg = cfg.model_dump() if hasattr(cfg, "model_dump") else cfg
            if not isinstance(cfg, dict):
                raise ValueError(f"controllers.{name}: must be a table with a 'type' key")
            if "type" not in cfg:
                raise ValueError(
                    f"controllers.{name}.type: required, one of {sorted(CONTROLLER_TYPES)}"
                )
            kind = cfg["type"]
            if not isinstance(kind, str) or len(kind) > 200:
                raise ValueError(
                    f"controllers.{name}.type: unknown {shorten(kind)}, accepted: {sorted(CONTROLLER_TYPES)}"
                )
            try:
                ctype = CONTROLLER_TYPES[kind]  # a plugin is loaded on first use
            except PluginError as exc:
                raise ValueError(f"controllers.{name}.type: {exc}") from None
            try:
                out[name] = ctype.config.model_validate(cfg)
            except ValidationError as exc:
                raise ValueError(format_validation_error(exc, prefix=f"controllers.{name}")) from None
            if ctype.plugin:
                try:
                    ctype.build(name, out[name])
                except PluginError as exc:
                    raise ValueError(f"controllers.{name}: {exc}") from None
        return out

    @model_validator(mode="after")
    def _check(self) -> Scenario:
        if not self.controllers:
            raise ValueError("controllers: at least one [controllers.NAME] table is required")
        return self

"""The scenario file: one validated schema shared by every engine.

A scenario is a TOML file (see ``platoonlab scenario show paper``). Every number is
checked on load; an invalid file raises :class:`~platoonlab.errors.ScenarioError`
whose message names the field and what it accepts.
"""

from __future__ import annotations

import math
from typing import Any, Literal

from pydantic import Field, ValidationError, field_validator, model_validator

from platoonlab.control.base import CONTROLLER_TYPES
from platoonlab.model.robot import PRESETS
from platoonlab.validation import (
    FiniteFloat,
    FrictionCoeff,
    NonNegFloat,
    PosFloat,
    StrictModel,
    format_validation_error,
)

Point = tuple[FiniteFloat, FiniteFloat]


class Timing(StrictModel):
    """Physics step, control period and duration (DESIGN.md §4)."""

    dt: PosFloat = 0.001
    control_period: PosFloat = 0.01
    duration: PosFloat = 75.0
    steady_after: NonNegFloat = 5.0
    integrator: Literal["rk4", "semi_implicit_euler"] = "rk4"

    @model_validator(mode="after")
    def _multiples(self) -> Timing:
        ratio = self.control_period / self.dt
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
    alpha: PosFloat = 10.0
    radius: PosFloat = 5.0
    center: Point = (0.0, 0.0)
    file: str | None = None
    points: list[Point] | None = None
    closed: bool = True
    spacing: PosFloat = 0.05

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


class PlatoonConfig(StrictModel):
    """Robots, desired gap and speed, and the reference scheme (paper Algorithm 1)."""

    n_robots: int = Field(default=3, ge=1, le=10_000)
    gap: PosFloat = 1.0
    speed: PosFloat = 2.0
    start_s: NonNegFloat = 0.0
    reference: Literal["predecessor_target", "predecessor_position"] = "predecessor_target"
    algorithm: Literal["interpolated", "index"] = "interpolated"
    robot: RobotConfig = RobotConfig()
    overrides: list[RobotOverride] = []
    names: list[str] | None = None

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

    name: str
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
    """A cylindrical speed bump (DESIGN.md §4)."""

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


class ArenaConfig(StrictModel):
    """Friction zones, bumps and constants of the ground."""

    default: Surface = Surface()
    zones: list[Zone] = []
    bumps: list[Bump] = []
    lateral_mu: FrictionCoeff = 0.1
    gravity: PosFloat = 9.81
    friction_smoothing: PosFloat = 0.01
    bump_window: PosFloat = 1.5

    @field_validator("zones")
    @classmethod
    def _unique(cls, zones: list[Zone]) -> list[Zone]:
        names = [z.name for z in zones]
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise ValueError(f"zone names must be unique, repeated: {sorted(dup)}")
        return zones


class Disturbance(StrictModel):
    """Bounded disturbances d_v (N) and d_ω (N·m): constant + sinusoid + seeded noise."""

    force: FiniteFloat = 0.0
    torque: FiniteFloat = 0.0
    force_amplitude: NonNegFloat = 0.0
    torque_amplitude: NonNegFloat = 0.0
    frequency: NonNegFloat = 0.0
    force_noise: NonNegFloat = 0.0
    torque_noise: NonNegFloat = 0.0


class Limits(StrictModel):
    """Runaway limits: a run whose state passes one stops as diverged."""

    max_speed: PosFloat = 20.0
    max_yaw_rate: PosFloat = 100.0
    max_tracking_error: PosFloat = 10.0


class Scenario(StrictModel):
    """A complete scenario: what every engine needs to run it."""

    name: str = "custom"
    description: str = ""
    seed: int = Field(default=0, ge=0, lt=2**63)
    timing: Timing = Timing()
    path: PathConfig = PathConfig()
    platoon: PlatoonConfig = PlatoonConfig()
    kinematic: KinematicConfig = KinematicConfig()
    arena: ArenaConfig = ArenaConfig()
    disturbance: Disturbance = Disturbance()
    limits: Limits = Limits()
    controllers: dict[str, Any] = Field(default_factory=dict)

    @field_validator("controllers", mode="before")
    @classmethod
    def _controllers(cls, value: Any) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise ValueError("controllers: must be a table of [controllers.NAME] entries")
        out: dict[str, Any] = {}
        for name, cfg in value.items():
            if not isinstance(cfg, dict):
                cfg = cfg.model_dump() if hasattr(cfg, "model_dump") else cfg
            if not isinstance(cfg, dict) or "type" not in cfg:
                raise ValueError(
                    f"controllers.{name}.type: required, one of {sorted(CONTROLLER_TYPES)}"
                )
            kind = cfg["type"]
            if kind not in CONTROLLER_TYPES:
                raise ValueError(
                    f"controllers.{name}.type: unknown {kind!r}, accepted: {sorted(CONTROLLER_TYPES)}"
                )
            try:
                out[name] = CONTROLLER_TYPES[kind].config.model_validate(cfg)
            except ValidationError as exc:
                raise ValueError(format_validation_error(exc, prefix=f"controllers.{name}")) from None
        return out

    @model_validator(mode="after")
    def _check(self) -> Scenario:
        if not self.controllers:
            raise ValueError("controllers: at least one [controllers.NAME] table is required")
        return self

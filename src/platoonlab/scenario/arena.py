"""The ``[arena]`` table of a scenario: the ground the robots drive on.

Surfaces and friction zones, the friction model and its constants, wet patches and tyre
wear (docs/model.md §3), and the table itself, :class:`ArenaConfig`. Its terrain (bumps,
slopes, ramps, rough road; docs/model.md §4) is in :mod:`platoonlab.scenario.terrain`.
Also :class:`Region`, the rectangle that payload events share.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, field_validator, model_validator

from platoonlab.scenario.terrain import Bump, Ramp, RoughRoad, Slope
from platoonlab.validation import (
    FrictionCoeff,
    Name,
    NonNegFloat,
    Point,
    PosFloat,
    StrictModel,
    repeated,
    shorten,
)


class Region(StrictModel):
    """An axis-aligned rectangle ``x = [min, max]``, ``y = [min, max]`` (m).

    A point is inside when min ≤ coordinate < max on both axes (half-open, as the
    friction zones of docs/model.md §3.3).

    Attributes
    ----------
    x, y : [min, max]
        The rectangle's extent along x and along y (m); max > min.
    """

    x: Point
    y: Point

    @model_validator(mode="after")
    def _size(self) -> Region:
        for axis in ("x", "y"):
            lo, hi = getattr(self, axis)
            if not hi > lo:
                raise ValueError(f"{axis} must be [min, max] with max > min, got [{lo:g}, {hi:g}]")
        return self


class Surface(StrictModel):
    """Coulomb μ and viscous c (N·s/m per wheel) of a surface (docs/model.md §3.1).

    Attributes
    ----------
    mu : float
        Coulomb coefficient μ, in [0, 2]; the Coulomb force per wheel is μ N sgn_ε(v_j).
    c : float
        Viscous coefficient c per wheel (N·s/m), ≥ 0; with LuGre friction it is σ2.
    """

    mu: FrictionCoeff = 0.10
    c: NonNegFloat = 0.30


class Zone(Surface):
    """An axis-aligned rectangle of surface; the first zone containing a point wins.

    Rectangles are half-open, ``[x_min, x_max) × [y_min, y_max)``; outside every zone
    the arena's ``default`` surface applies (docs/model.md §3.3).

    Attributes
    ----------
    name : str
        Label of the zone in the per-zone metrics and tables (unique within
        ``arena.zones``).
    x, y : [min, max]
        Extent of the rectangle along x and y (m); max > min.
    mu, c : float
        Coulomb coefficient (in [0, 2]) and viscous coefficient (N·s/m per wheel) of the
        zone, as in :class:`Surface`.
    """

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


class Stribeck(StrictModel):
    """Stribeck parameters (also LuGre's): μ_s = static_ratio · μ_c, Stribeck speed v_s.

    Used by ``friction_model = "stribeck"`` (docs/model.md §3.4) and ``"lugre"`` (§3.5);
    ignored by ``coulomb_viscous``.

    Attributes
    ----------
    static_ratio : float
        Static over Coulomb level μ_s / μ_c, in [1, 10]; 1 gives Coulomb + viscous exactly.
    speed : float
        Stribeck speed v_s (m/s), > 0: the rim speed over which the static level decays.
    """

    static_ratio: Annotated[float, Field(ge=1, le=10, allow_inf_nan=False)] = 1.5
    speed: PosFloat = 0.1


class LuGre(StrictModel):
    """LuGre bristle stiffness σ0 (N/m) and damping σ1 (N·s/m) per wheel; σ2 = surface c.

    Used by ``friction_model = "lugre"`` only (docs/model.md §3.5).

    Attributes
    ----------
    sigma0 : float
        Bristle stiffness σ0 per wheel (N/m), > 0.
    sigma1 : float
        Bristle micro-damping σ1 per wheel (N·s/m), ≥ 0.
    """

    sigma0: PosFloat = 1e4
    sigma1: NonNegFloat = 100.0


class TyreWear(StrictModel):
    """Tyre wear: μ and c of a robot scale by max(floor, 1 − rate · distance travelled).

    The distance d (m) is each robot's own, summed over control periods; the factors
    change at control instants (docs/model.md §3.7).

    Attributes
    ----------
    mu_rate : float
        Rate of the μ factor ``max(floor, 1 − mu_rate · d)`` (1/m), ≥ 0.
    c_rate : float
        Rate of the c factor ``max(floor, 1 − c_rate · d)`` (1/m), ≥ 0.
    floor : float
        Smallest factor either may reach, in (0, 1].
    """

    mu_rate: NonNegFloat = 0.0
    c_rate: NonNegFloat = 0.0
    floor: Annotated[float, Field(gt=0, le=1, allow_inf_nan=False)] = 0.5


class WetPatch(Region):
    """A wet patch: μ and c scale from 1 at ``t_start`` linearly to their value at ``t_end``.

    The scales then stay; patches multiply where they overlap, on top of the zone's
    values (docs/model.md §3.6). With ``t_end = t_start`` the scales step to their values
    just after ``t_start``.

    Attributes
    ----------
    x, y : [min, max]
        Extent of the patch along x and y (m); max > min.
    name : str
        Label of the patch (unique within ``arena.wet_patches``).
    mu_scale, c_scale : float
        Final factors on μ and on c, in (0, 10].
    t_start : float
        Time the scales start to move away from 1 (s).
    t_end : float
        Time they reach ``mu_scale``, ``c_scale`` (s), ≥ ``t_start``.
    """

    name: Name = "wet"
    mu_scale: Annotated[float, Field(gt=0, le=10, allow_inf_nan=False)] = 0.5
    c_scale: Annotated[float, Field(gt=0, le=10, allow_inf_nan=False)] = 1.0
    t_start: NonNegFloat = 0.0
    t_end: NonNegFloat = 0.0

    @model_validator(mode="after")
    def _times(self) -> WetPatch:
        if self.t_end < self.t_start:
            raise ValueError(f"t_end must be ≥ t_start = {self.t_start:g} s, got {self.t_end:g}")
        return self


class ArenaConfig(StrictModel):
    """Friction zones, bumps, slopes, rough road, friction model and constants of the ground.

    Attributes
    ----------
    default : Surface
        Surface (μ, c) outside every zone.
    zones : list of Zone
        Friction zones, first match wins (docs/model.md §3.3); names unique.
    bumps : list of Bump
        Speed bumps (docs/model.md §4.2).
    slopes : list of Slope
        Constant slopes; overlapping slopes add their gradients (docs/model.md §4.3).
    ramps : list of Ramp
        Ramps (docs/model.md §4.3).
    rough : RoughRoad or None
        A rough-road profile added to the height field; None: none.
    friction_model : {"coulomb_viscous", "stribeck", "lugre"}
        Friction law of every wheel (docs/model.md §3.1, §3.4, §3.5).
    stribeck : Stribeck
        Static ratio and Stribeck speed of the ``stribeck`` and ``lugre`` models.
    lugre : LuGre
        Bristle constants of the ``lugre`` model.
    wear : TyreWear or None
        Tyre wear (docs/model.md §3.7); None: no wear.
    wet_patches : list of WetPatch
        Wet patches (docs/model.md §3.6); names unique.
    lateral_mu : float
        Lateral friction coefficient of the wheels, in [0, 2], for the MuJoCo engine
        only, where contact friction is isotropic: it holds only where it equals the
        surface's μ, and the MuJoCo commands report the zones where it does not
        (docs/model.md §10.5). The embedded engine has no sideslip.
    gravity : float
        Gravitational acceleration g (m/s²), > 0.
    friction_smoothing : float
        Smoothing speed ε of the Coulomb sign, sgn_ε(u) = tanh(u/ε) (m/s), > 0
        (docs/model.md §3.1).
    bump_window : float
        Distance from a bump's axis segment within which a robot counts as near the
        bump in the metrics (m), > 0 (docs/model.md §9.5).
    """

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

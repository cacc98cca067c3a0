"""The terrain of the ``[arena]`` table: speed bumps, slopes, ramps and a rough road.

Each adds to the height field h(x, y) whose gradient enters the planar dynamics
through the normal force and gravity along the heading at each wheel (docs/model.md
§4.1); :class:`~platoonlab.scenario.arena.ArenaConfig` holds their lists.
"""

from __future__ import annotations

import math
from typing import Annotated

from pydantic import Field, model_validator

from platoonlab.validation import NonNegFloat, Point, PosFloat, StrictModel


class Bump(StrictModel):
    """A cylindrical speed bump (docs/model.md §4.2).

    With d the distance of a point from the axis line and ``along`` its coordinate
    along the axis, the height is ``h = √(r² − d²) − (r − h_b)`` where
    ``|along| ≤ length/2`` and h > 0, else 0.

    Attributes
    ----------
    center : [x, y]
        Centre c of the bump on the road (m).
    axis : [ax, ay]
        Direction of the cylinder's axis (any non-zero length; normalised when compiled).
    radius : float
        Radius r of the cylinder (m), > 0.
    height : float
        Height h_b the cylinder protrudes above the road (m), > 0 and ≤ ``radius``.
    length : float
        Total length of the bump along its axis (m), centred on ``center``.
    """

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

    Attributes
    ----------
    center : [x, y]
        Centre of the rectangle (m).
    direction : [dx, dy]
        Uphill direction u (any non-zero length; normalised when compiled).
    length : float
        Extent of the rectangle along ``direction`` (m); the default 1000 m covers any
        arena.
    width : float
        Extent of the rectangle across ``direction`` (m).
    angle_deg : float
        Slope angle β (degrees), in [0, 90).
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
    Each slope has the run ``height / tan(angle_deg)``.

    Attributes
    ----------
    center : [x, y]
        Centre of the flat top (m).
    direction : [dx, dy]
        Direction of travel over the ramp (any non-zero length; normalised when compiled).
    angle_deg : float
        Angle β of the up and the down slope (degrees), in (0, 90).
    height : float
        Rise of the top above the road (m), > 0.
    top_length : float
        Length of the flat top along ``direction`` (m); 0 makes a ridge.
    width : float
        Width of the ramp across ``direction`` (m).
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
    directions and phases; RMS height ``amplitude``:
    ``h = Σ_i a_i sin(k_i · p + φ_i)`` with ``a_i = amplitude · √(2 / n_waves)``.

    Attributes
    ----------
    amplitude : float
        RMS height A of the profile (m), > 0.
    wavelength : [min, max]
        Range of the components' wavelengths 2π/|k_i| (m), max ≥ min.
    n_waves : int
        Number M of sinusoids, 1 … 256.
    seed : int
        Seed of the components' wavelengths, directions and phases (alone: the
        scenario's ``seed`` does not enter), 0 ≤ seed < 2⁶³.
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

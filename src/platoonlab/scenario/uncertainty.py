"""The declared uncertainty set of a scenario: the ``[uncertainty]`` table.

The paper's bounds (docs/bounds.md §2) are a claim about a class of plants and runs.
This table declares the class: ranges of the plant's parameters and assumed bounds on
the tracking errors. The a-priori constants K* and β are derived from it and from the
path before any run (:mod:`platoonlab.analysis.apriori`); ``check-bounds`` then tests
whether a run stayed inside it. The defaults describe the ``paper`` scenario: its
friction quadrants (μ 0.10 / 0.13, c 0.30 / 0.39), the ``paper`` preset without
payload, its speed bumps (whose steepest flank is 9.94°) and no disturbance.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import Field, field_validator

from platoonlab.validation import NonNegFloat, PosFloat, StrictModel

Range = tuple[NonNegFloat, NonNegFloat]
PosRange = tuple[PosFloat, PosFloat]


def _ordered(value: tuple[float, float]) -> tuple[float, float]:
    lo, hi = value
    if hi < lo:
        raise ValueError(f"must be [min, max] with min ≤ max, got [{lo:g}, {hi:g}]")
    return value


class UncertaintySet(StrictModel):
    """Ranges of the plant's parameters and assumed error bounds (docs/bounds.md §1).

    Attributes
    ----------
    mu, c : [min, max]
        Coulomb coefficient and viscous coefficient (N·s/m per wheel) of any surface a
        wheel may touch.
    mass, inertia, half_track : [min, max]
        Body mass without payload (kg), yaw inertia (kg·m²) and half track (m).
    payload : [min, max]
        Load carried (kg), static or picked up during the run.
    slope_deg : float
        Steepest terrain slope under a wheel (degrees).
    force_disturbance, torque_disturbance : float
        Bounds d̄_v (N) and d̄_ω (N·m) of the disturbances.
    e1, e2, e3 : float
        Assumed bounds of the posture errors |e1|, |e2| (m) and |e3| (rad).
    e_v : float
        Assumed bound of the speed error |e_v| (m/s); it bounds how fast a follower's
        reference moves when the reference is taken from the predecessor's position.
    """

    mu: Range = (0.10, 0.13)
    c: Range = (0.30, 0.39)
    mass: PosRange = (1.64, 1.64)
    inertia: PosRange = (0.024, 0.024)
    half_track: PosRange = (0.1435, 0.1435)
    payload: Range = (0.0, 0.0)
    slope_deg: Annotated[float, Field(ge=0, lt=90, allow_inf_nan=False)] = 10.0
    force_disturbance: NonNegFloat = 0.0
    torque_disturbance: NonNegFloat = 0.0
    e1: PosFloat = 1.0
    e2: PosFloat = 0.3
    e3: Annotated[float, Field(gt=0, le=3.141592653589793, allow_inf_nan=False)] = 0.35
    e_v: PosFloat = 4.0

    @field_validator("mu", "c", "mass", "inertia", "half_track", "payload")
    @classmethod
    def _range(cls, value: tuple[float, float]) -> tuple[float, float]:
        return _ordered(value)

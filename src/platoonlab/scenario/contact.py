"""The ``[contact]`` table: wheel–ground contact parameters of the contact engines (MuJoCo, DART).

Read by the MuJoCo and DART plants only (docs/model.md §10.7); the embedded engine has no
contact model and ignores the table with a one-line note. A profile names a set of values,
every explicit field overrides it:

- ``profile = "default"``: the engines' own contact models, bit-identical to a scenario
  without the table;
- ``profile = "turtlebot3"``: Gazebo's TurtleBot3 wheel contact, the ``<gazebo
  reference="wheel_left_link">`` (and right) block of ROBOTIS' ``turtlebot3_description``
  (``urdf/turtlebot3_burger.gazebo.xacro``, ``turtlebot3_waffle.gazebo.xacro``; repository
  ROBOTIS-GIT/turtlebot3): mu1 = mu2 = 0.1, kp = 5e5, kd = 10, minDepth = 0.001, maxVel = 0.1.

What an engine cannot honour (:func:`refused`): a field set explicitly is refused in one
line naming the field and the engine; the same field coming from the profile is left out
(documented in docs/model.md §10.7), so that a profile runs on every contact engine.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Literal

from pydantic import Field

from platoonlab.errors import ScenarioError
from platoonlab.validation import StrictModel

#: Named sets of contact values (docs/model.md §10.7); every field not named is None.
PROFILES: dict[str, dict[str, float]] = {
    "default": {},
    "turtlebot3": {
        "wheel_mu": 0.1,
        "stiffness": 5e5,
        "damping": 10.0,
        "min_depth": 0.001,
        "max_velocity": 0.1,
    },
}
#: The fields a profile or the table sets, in table order.
FIELDS = ("wheel_mu", "stiffness", "damping", "min_depth", "max_velocity", "cone")
#: Fields each contact engine cannot honour (docs/model.md §10.7) and why, in a few words.
UNSUPPORTED: dict[str, dict[str, str]] = {
    "mujoco": {
        "min_depth": "MuJoCo has no dead band of penetration (margin acts before touch, solimp shapes"
        " the impedance)",
        "max_velocity": "MuJoCo does not cap the contact's correcting velocity",
    },
    "dart": {
        field: "dartpy 6.20 does not expose DART's contact constraint (error reduction, force mixing,"
        " allowance, max error-reduction velocity)"
        for field in ("stiffness", "damping", "min_depth", "max_velocity")
    },
}

#: Profile values an engine leaves out although it could take them explicitly, and why:
#: Gazebo's kp 5e5, kd 10 are stable under ODE's implicit step (ERP 0.98, CFM 1/510 at
#: 1 ms), but MuJoCo's direct solref "-kp -kd" is per unit mass, a contact damped at
#: ζ ≈ 0.007 that keeps bouncing (measured: the soft start diverges, docs/model.md §10.7).
PROFILE_DROPPED: dict[str, dict[str, str]] = {
    "mujoco": {
        field: "the profile's kp/kd, per unit mass in MuJoCo's direct solref, bounce (ζ ≈ 0.007)"
        for field in ("stiffness", "damping")
    },
}

_Mu = Annotated[float, Field(gt=0, le=2, allow_inf_nan=False)]
_Pos = Annotated[float, Field(gt=0, le=1e12, allow_inf_nan=False)]
_NonNeg = Annotated[float, Field(ge=0, le=1e12, allow_inf_nan=False)]


class ContactConfig(StrictModel):
    """Wheel–ground contact of the contact engines (docs/model.md §10.7).

    Attributes
    ----------
    profile : {"default", "turtlebot3"}
        The values the fields below start from: the engines' own (``default``) or Gazebo's
        TurtleBot3 wheel contact (``turtlebot3``, :data:`PROFILES`).
    wheel_mu : float or None
        Friction coefficient of the wheels' surface, in (0, 2]; a contact grips at the
        smaller of it and the ground's μ, as Gazebo combines them (a 0.1 wheel on a 0.13
        zone grips at 0.1). None: the wheels do not limit friction (the ground's μ).
    stiffness : float or None
        Contact stiffness kp (N/m, Gazebo's ``kp``), > 0. None: the engine's default.
    damping : float or None
        Contact damping kd (N·s/m, Gazebo's ``kd``), ≥ 0. None: the engine's default.
    min_depth : float or None
        Penetration (m) below which the contact is not pushed out (Gazebo's ``minDepth``),
        ≥ 0. None: the engine's default.
    max_velocity : float or None
        Largest velocity (m/s) at which a penetration is corrected (Gazebo's ``maxVel``),
        > 0. None: the engine's default.
    cone : {"pyramid", "round"} or None
        DART's friction cone (docs/model.md §10.6): the boxed LCP's pyramid or the round
        Coulomb cone of its FBF solver; MuJoCo's cone is always round (elliptic). None:
        ``pyramid``.
    """

    profile: Literal["default", "turtlebot3"] = "default"
    wheel_mu: _Mu | None = None
    stiffness: _Pos | None = None
    damping: _NonNeg | None = None
    min_depth: _NonNeg | None = None
    max_velocity: _Pos | None = None
    cone: Literal["pyramid", "round"] | None = None


@dataclass(frozen=True)
class ContactParams:
    """A ``[contact]`` table resolved: the profile's values under the explicit fields.

    Attributes
    ----------
    wheel_mu, stiffness, damping, min_depth, max_velocity : float or None
        As :class:`ContactConfig`; None: the engine's default.
    cone : str
        ``"pyramid"`` or ``"round"``.
    explicit : frozenset of str
        The fields the table sets itself (not from the profile).
    """

    wheel_mu: float | None = None
    stiffness: float | None = None
    damping: float | None = None
    min_depth: float | None = None
    max_velocity: float | None = None
    cone: str = "pyramid"
    explicit: frozenset[str] = frozenset()


def resolve_contact(table: ContactConfig | None) -> ContactParams:
    """The contact values a table gives: its profile's, overridden by its explicit fields.

    Parameters
    ----------
    table : ContactConfig or None
        The scenario's ``contact``; None: every value the engine's default.
    """
    if table is None:
        return ContactParams()
    values: dict[str, object] = dict(PROFILES[table.profile])
    explicit = {f for f in FIELDS if getattr(table, f) is not None}
    values.update({f: getattr(table, f) for f in explicit})
    if values.get("cone") is None:
        values["cone"] = "pyramid"
    return ContactParams(**values, explicit=frozenset(explicit))  # type: ignore[arg-type]


def refused(params: ContactParams, engine: str) -> list[str]:
    """The explicit fields ``engine`` cannot honour, as lines naming the field and why.

    Parameters
    ----------
    params : ContactParams
        The resolved table (:func:`resolve_contact`).
    engine : {"mujoco", "dart"}
        The contact engine.
    """
    why = UNSUPPORTED.get(engine, {})
    return [f"contact.{f}: {why[f]}" for f in FIELDS if f in params.explicit and f in why]


def honoured(params: ContactParams, engine: str) -> ContactParams:
    """``params`` without the values ``engine`` cannot honour or leaves out of a profile.

    Explicit values an engine cannot honour are refused before (:func:`refused`); the
    profile's values in :data:`PROFILE_DROPPED` are left out, explicit ones kept.

    Parameters
    ----------
    params : ContactParams
        The resolved table (:func:`resolve_contact`).
    engine : {"mujoco", "dart"}
        The contact engine.
    """
    drop = {f: None for f in UNSUPPORTED.get(engine, {})}
    drop.update({f: None for f in PROFILE_DROPPED.get(engine, {}) if f not in params.explicit})
    kept = {f: getattr(params, f) for f in FIELDS if f not in drop}
    return ContactParams(**kept, **drop, explicit=params.explicit)  # type: ignore[arg-type]


def engine_contact(table: ContactConfig | None, engine: str) -> ContactParams:
    """The contact values ``engine`` runs with; an explicit field it cannot honour is refused.

    Parameters
    ----------
    table : ContactConfig or None
        The scenario's ``contact``.
    engine : {"mujoco", "dart"}
        The contact engine.

    Raises
    ------
    ScenarioError
        One line naming the engine and the first explicit field it cannot honour.
    """
    params = resolve_contact(table)
    lines = refused(params, engine)
    if lines:
        raise ScenarioError(f"engine {engine}: {lines[0]}; leave it unset (or use a profile) on this engine")
    return honoured(params, engine)


def embedded_note(table: ContactConfig | None) -> str | None:
    """The one line saying the embedded engine ignores a ``[contact]`` table; None without one.

    Parameters
    ----------
    table : ContactConfig or None
        The scenario's ``contact``.
    """
    if table is None:
        return None
    return (
        f"contact: the [contact] table (profile {table.profile!r}) is read by MuJoCo and DART only;"
        " the embedded engine has no contact model and ignores it (docs/model.md §10.7)"
    )

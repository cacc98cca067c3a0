"""The ``[platoon]`` table of a scenario: the robots and how followers get their references.

The robots (a preset, overrides per robot, payload and payload events; docs/model.md
§2.5, §5.2) and the platoon scheme: desired gap and speed, reference mode, Algorithm 1's
walk, information, spacing policy and feed-forward (docs/model.md §8.2–§8.6).
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Field, SerializerFunctionWrapHandler, field_validator, model_serializer, model_validator

from platoonlab.model.robot import PRESETS
from platoonlab.scenario.arena import Region
from platoonlab.validation import FiniteFloat, Name, NonNegFloat, PosFloat, StrictModel, repeated, shorten


class RobotConfig(StrictModel):
    """A robot: a preset with optional overrides and a payload.

    Attributes
    ----------
    preset : {"burger", "waffle", "paper"}
        TurtleBot3 preset the values start from (docs/model.md §2.5).
    mass : float or None
        Body mass m without payload (kg); None: the preset's.
    inertia : float or None
        Yaw inertia J about the axle centre (kg·m²); None: the preset's.
    wheel_radius : float or None
        Wheel radius R (m); None: the preset's.
    half_track : float or None
        Half track L, axle centre to a wheel's contact point (m); None: the preset's.
    torque_limit : float or None
        Each wheel torque is clipped to ±``torque_limit`` (N·m, docs/model.md §2.4);
        None: the preset's.
    payload : float
        Load carried from the start (kg), added to the mass (not to the inertia).
    """

    preset: Literal["burger", "waffle", "paper"] = "paper"
    mass: PosFloat | None = None
    inertia: PosFloat | None = None
    wheel_radius: PosFloat | None = None
    half_track: PosFloat | None = None
    torque_limit: PosFloat | None = None
    payload: NonNegFloat = 0.0

    def resolved(self) -> dict[str, float]:
        """Preset values with the overrides applied and the payload added to the mass.

        Returns
        -------
        dict of str to float
            ``mass`` (kg, payload included), ``inertia`` (kg·m²), ``wheel_radius`` (m),
            ``half_track`` (m) and ``torque_limit`` (N·m).
        """
        base = PRESETS[self.preset]
        vals = {
            k: getattr(self, k) if getattr(self, k) is not None else getattr(base, k)
            for k in ("mass", "inertia", "wheel_radius", "half_track", "torque_limit")
        }
        vals["mass"] += self.payload
        return vals


class RobotOverride(RobotConfig):
    """Per-robot changes to :attr:`PlatoonConfig.robot` (``index`` 0 is the leader).

    A field left out keeps the value of ``platoon.robot`` (its own overrides included);
    several overrides of one robot apply in order.

    Attributes
    ----------
    index : int
        The robot changed, 0 (the leader) … n_robots − 1.
    preset : {"burger", "waffle", "paper"} or None
        Another preset for this robot; None: the platoon robot's preset.
    mass, inertia, wheel_radius, half_track, torque_limit : float or None
        Values for this robot, units as in :class:`RobotConfig`; None: unchanged.
    payload : float
        Load of this robot (kg); when left out, the platoon robot's payload.
    """

    index: int = Field(ge=0)
    preset: Literal["burger", "waffle", "paper"] | None = None  # type: ignore[assignment]

    @model_serializer(mode="wrap")
    def _dump(self, handler: SerializerFunctionWrapHandler) -> dict[str, Any]:
        """Leave out a payload that was left out: dumped and validated again (scenario.toml,
        sweeps), the override must keep the platoon robot's payload, not set 0."""
        data = handler(self)
        if "payload" not in self.model_fields_set:
            data.pop("payload", None)
        return data


class PayloadEvent(StrictModel):
    """A load picked up (Δm > 0) or dropped (Δm < 0) by a robot (docs/model.md §5.2).

    Fires once per robot: at the first control instant t_k ≥ ``at``, or at the first
    control instant the robot's centre is inside ``region``. The plant's m and J change;
    the controller is not told.

    Attributes
    ----------
    robot : int or "all"
        Index of the robot (0 is the leader), or ``"all"``: each robot, on its own trigger.
    at : float or None
        Time of the event (s); give exactly one of ``at`` and ``region``.
    region : Region or None
        Rectangle whose entry triggers the event (m).
    delta_mass : float
        Change Δm of the mass (kg); the mass must stay > 0.
    delta_inertia : float
        Change ΔJ of the yaw inertia (kg·m²); the inertia must stay > 0.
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
    """Robots, desired gap and speed, and the reference scheme (paper Algorithm 1).

    Attributes
    ----------
    n_robots : int
        Number of robots R, leader included, 1 … 10 000.
    gap : float
        Desired gap d along the path (m); with time headway the standstill gap d0. The
        robots also start ``gap`` apart along the path.
    speed : float
        Leader's reference speed v_d (m/s, docs/model.md §8.2).
    start_s : float
        Arc length of the leader's start on the path (m); follower i starts at
        ``start_s − i · gap``, at rest along the tangent.
    ramp_up : float
        Seconds over which the references accelerate from rest to ``speed``; 0 is the
        paper's step start (references already at speed while the robots are at rest).
    reference : {"predecessor_target", "predecessor_position"}
        Base of a follower's walk: the predecessor's reference arc length, or the
        projection of its measured position, the paper's scheme (docs/model.md §8.4).
    algorithm : {"interpolated", "index"}
        Algorithm 1's walk: exactly the gap back along the path, or the literal integer
        walk over waypoints (docs/model.md §8.3).
    information : {"predecessor", "predecessor_leader"}
        What a follower knows (docs/model.md §8.5): its predecessor only (the paper), or
        also the leader's broadcast arc position and speed, blended in with ``leader_weight``.
    leader_weight : float
        Weight, in [0, 1], of the leader's broadcast blended into the walk's base and
        into the speed the feed-forward uses; with ``information = "predecessor_leader"``
        only.
    spacing : {"constant_spacing", "time_headway"}
        Spacing policy (docs/model.md §8.6): the gap ``gap`` (constant, the paper), or
        ``gap`` + ``headway`` · v with the follower's measured speed v (time headway).
    headway : float
        Time headway h (s), in [0, 10]; used with ``spacing = "time_headway"`` only.
    feed_forward : {"none", "speed", "speed_curvature"}
        Reference speed of a follower (docs/model.md §8.6): v_d (none, the paper), the
        predecessor's communicated speed (speed), and also its curvature (speed_curvature).
    robot : RobotConfig
        The robot every member starts from.
    overrides : list of RobotOverride
        Changes for individual robots.
    names : list of str or None
        One unique name per robot, leader first; None: robot1, robot2, ….
    payload_events : list of PayloadEvent
        Loads picked up or dropped during the run (docs/model.md §5.2).
    """

    n_robots: int = Field(default=3, ge=1, le=10_000)
    gap: PosFloat = 1.0
    speed: PosFloat = 2.0
    start_s: NonNegFloat = 0.0
    ramp_up: NonNegFloat = 0.0
    reference: Literal["predecessor_target", "predecessor_position"] = "predecessor_target"
    algorithm: Literal["interpolated", "index"] = "interpolated"
    information: Literal["predecessor", "predecessor_leader"] = "predecessor"
    leader_weight: Annotated[float, Field(ge=0, le=1, allow_inf_nan=False)] = 0.5
    spacing: Literal["constant_spacing", "time_headway"] = "time_headway"
    headway: Annotated[float, Field(ge=0, le=10, allow_inf_nan=False)] = 0.25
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
        """Resolved physical parameters of robot ``index``.

        Parameters
        ----------
        index : int
            The robot, 0 (the leader) … ``n_robots − 1``.

        Returns
        -------
        dict of str to float
            As :meth:`RobotConfig.resolved`: ``platoon.robot`` with the robot's
            overrides applied in order.
        """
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

"""The scenario file: one validated schema shared by every engine.

A scenario is a TOML file (see ``platoonlab scenario show paper``). Every number is
checked on load; an invalid file raises :class:`~platoonlab.errors.ScenarioError`
whose message names the field and what it accepts.

This module holds the top level, :class:`Scenario`, and its small tables (timing,
path, kinematic gains, disturbance, sensing, communication, limits). The two large
tables have their own modules: ``[platoon]`` in :mod:`platoonlab.scenario.platoon`,
``[arena]`` in :mod:`platoonlab.scenario.arena`; ``[uncertainty]`` is in
:mod:`platoonlab.scenario.uncertainty`, ``[ensemble]`` in :mod:`platoonlab.scenario.ensemble`.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Field, ValidationInfo, field_validator, model_validator

from platoonlab.control.base import BUILTIN_TYPES, CONTROLLER_TYPES
from platoonlab.control.plugins import validate_controller
from platoonlab.control.recorded import OFFLINE, offline
from platoonlab.scenario.arena import ArenaConfig
from platoonlab.scenario.contact import ContactConfig
from platoonlab.scenario.ensemble import EnsembleConfig
from platoonlab.scenario.platoon import PlatoonConfig
from platoonlab.scenario.sensing import Actuation, Sensing
from platoonlab.scenario.uncertainty import UncertaintySet
from platoonlab.validation import (
    NAME_RE,
    NAME_RULE,
    FiniteFloat,
    Name,
    NonNegFloat,
    Point,
    PosFloat,
    StrictModel,
    shorten,
)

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
    """Physics step, control period and duration (docs/model.md §10.1).

    ``control_period`` must be a whole multiple of ``dt`` (at most :data:`SUBSTEPS_MAX`
    steps) and ``duration`` a whole multiple of ``control_period``.

    Attributes
    ----------
    dt : float
        Physics step of the plant's fixed-step integrator (s), in [10⁻⁶, 1].
    control_period : float
        Control period T_c (s), in [10⁻⁶, 10]: the controllers run at t_k = k·T_c and
        their wheel torques are held in between.
    duration : float
        Length of the run (s), in (0, 10⁶].
    steady_after : float
        Start t_s of the metrics' steady window (s), below ``duration``
        (docs/model.md §9.2).
    integrator : {"rk4", "semi_implicit_euler"}
        Integrator of the embedded engine's plant (docs/model.md §10.1, §10.2); the
        MuJoCo engine uses its own.
    """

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
    """The path the platoon follows (docs/model.md §8.1).

    Attributes
    ----------
    kind : {"lemniscate", "circle", "csv", "points"}
        The paper's figure-eight, a circle, or a spline through waypoints read from
        ``file`` or given in ``points``.
    alpha : float
        Size α of the lemniscate (m), which spans |x| ≤ α√2; ``kind = "lemniscate"``.
    radius : float
        Radius of the circle (m); ``kind = "circle"``.
    center : [x, y]
        Centre of the circle (m); ``kind = "circle"``.
    file : str or None
        CSV of waypoints (two columns x, y in m; a header line is allowed), relative
        to the scenario file's folder; required with ``kind = "csv"``.
    points : list of [x, y] or None
        Waypoints (m); required with ``kind = "points"``.
    closed : bool
        Whether the waypoint path is a loop (``csv`` and ``points``; the lemniscate
        and the circle are always closed).
    spacing : float
        Largest arc-length spacing of the resampled path (m), in [10⁻⁴, 10⁵].
    """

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


class KinematicConfig(StrictModel):
    """Gains of the backstepping kinematic law (paper §Parameter Selection).

    ``v_c = v_d cos e3 + k1 e1``, ``ω_c = ω_d + k2 v_d e2 + k3 v_d sin e3``
    (docs/model.md §6.2); the paper's gains are 5, 3, 2.

    Attributes
    ----------
    k1 : float
        Gain on the along-track error e1 (1/s), > 0.
    k2 : float
        Gain on the cross-track error e2 (rad/m²), > 0.
    k3 : float
        Gain on the heading error e3 (rad/m), > 0.
    """

    k1: PosFloat = 5.0
    k2: PosFloat = 3.0
    k3: PosFloat = 2.0


class Disturbance(StrictModel):
    """Bounded disturbances d_v (N) and d_ω (N·m): constant + sinusoid + seeded noise.

    ``d(t) = d_0 + a sin(2π f t) + n_k``, the same parameters for every robot; the noise
    n_k is uniform in [−noise, noise), drawn per robot and control period from the
    scenario's ``seed`` and held over the period (docs/model.md §5.1).

    Attributes
    ----------
    force, torque : float
        Constant parts d_0 of d_v (N) and of d_ω (N·m).
    force_amplitude, torque_amplitude : float
        Amplitudes a of the sinusoids of d_v (N) and of d_ω (N·m), ≥ 0.
    frequency : float
        Frequency f of both sinusoids (Hz), ≥ 0.
    force_noise, torque_noise : float
        Half-widths of the uniform noise on d_v (N) and on d_ω (N·m), ≥ 0.
    """

    force: FiniteFloat = 0.0
    torque: FiniteFloat = 0.0
    force_amplitude: NonNegFloat = 0.0
    torque_amplitude: NonNegFloat = 0.0
    frequency: NonNegFloat = 0.0
    force_noise: NonNegFloat = 0.0
    torque_noise: NonNegFloat = 0.0


class Communication(StrictModel):
    """The predecessor-to-follower channel of Algorithm 1 (docs/model.md §5.4).

    The predecessor's reference arc length / measured position reach the follower
    ``delay`` control periods late, are broadcast every ``period`` control periods, and
    each broadcast is lost with probability ``loss``; the follower holds the last value.
    Delay 0, period 1 and loss 0 is the ideal channel, bit for bit.

    Attributes
    ----------
    delay : int
        Latency of a message (control periods), 0 … 10 000.
    period : int
        A message is sent every ``period`` control periods, 1 … 10 000.
    loss : float
        Probability that a message is lost, in [0, 1].
    seed : int
        Seed of the losses, combined with the scenario's ``seed``; 0 ≤ seed < 2⁶³.
    """

    delay: int = Field(default=0, ge=0, le=10_000)
    period: int = Field(default=1, ge=1, le=10_000)
    loss: Annotated[float, Field(ge=0, le=1, allow_inf_nan=False)] = 0.0
    seed: int = Field(default=0, ge=0, lt=2**63)


class Limits(StrictModel):
    """Runaway limits: a run whose state passes one stops as diverged (docs/model.md §9.10).

    Attributes
    ----------
    max_speed : float
        Largest |v| of a robot (m/s), > 0.
    max_yaw_rate : float
        Largest |ω| of a robot (rad/s), > 0.
    max_tracking_error : float
        Largest distance of a robot to its reference point (m), > 0.
    """

    max_speed: PosFloat = 20.0
    max_yaw_rate: PosFloat = 100.0
    max_tracking_error: PosFloat = 10.0


class Scenario(StrictModel):
    """A complete scenario: what every engine needs to run it.

    Attributes
    ----------
    name : str
        Name of the scenario (1 to 40 letters, digits, ``-`` or ``_``), used in report
        titles, metrics and default output folder names.
    description : str
        Free text about the scenario (kept in the scenario.toml an output folder
        holds), at most 2000 characters.
    seed : int
        Seed of the disturbance noise, and of the sensing noise and message losses with
        their own seeds; 0 ≤ seed < 2⁶³. Noise is counter-based (docs/model.md §10.4).
    timing : Timing
        Physics step, control period, duration and integrator.
    path : PathConfig
        The path.
    platoon : PlatoonConfig
        The robots and the platoon scheme (:mod:`platoonlab.scenario.platoon`).
    kinematic : KinematicConfig
        Gains of the kinematic law, shared by every dynamic controller.
    arena : ArenaConfig
        The ground: friction, terrain (:mod:`platoonlab.scenario.arena`).
    disturbance : Disturbance
        External force and torque disturbances.
    sensing : Sensing or None
        Measurement noise, rate and odometry (:mod:`platoonlab.scenario.sensing`); None:
        the controllers measure the true state at every control instant.
    actuation : Actuation or None
        The actuator delay (docs/model.md §5.6); None: the torques act at once.
    communication : Communication or None
        The predecessor channel; None: the ideal channel.
    contact : ContactConfig or None
        Wheel–ground contact of the MuJoCo and DART plants (:mod:`platoonlab.scenario.contact`,
        docs/model.md §10.7); None: the engines' defaults. The embedded engine ignores it.
    limits : Limits
        Runaway limits of a run.
    uncertainty : UncertaintySet or None
        The declared uncertainty set of the bound check; ``None``: the paper's set.
    ensemble : EnsembleConfig or None
        Replicas of the scenario and what differs between them
        (:mod:`platoonlab.scenario.ensemble`); None: one run, and the sensitivity probe
        with its defaults.
    controllers : dict of str to controller config
        Controller name → its ``[controllers.NAME]`` table, validated by the registered
        type named in its ``type`` key (built-in or plugin); at least one.
    """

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
    actuation: Actuation | None = None
    communication: Communication | None = None
    contact: ContactConfig | None = None
    limits: Limits = Limits()
    uncertainty: UncertaintySet | None = None
    ensemble: EnsembleConfig | None = None
    controllers: dict[str, Any] = Field(default_factory=dict)

    @field_validator("controllers", mode="before")
    @classmethod
    def _controllers(cls, value: Any, info: ValidationInfo) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise ValueError("controllers: must be a table of [controllers.NAME] entries")
        # Reading a run folder (platoonlab.control.recorded): a law that cannot be loaded here
        # is kept as its table and record.
        records = (info.context or {}).get(OFFLINE)
        out: dict[str, Any] = {}
        for name, cfg in value.items():
            if not isinstance(name, str) or not NAME_RE.fullmatch(name):
                raise ValueError(f"controllers.{shorten(name)}: a controller name must be {NAME_RULE}")
            if not isinstance(cfg, dict):
                cfg = cfg.model_dump() if hasattr(cfg, "model_dump") else cfg
            if not isinstance(cfg, dict):
                raise ValueError(f"controllers.{name}: must be a table with a 'type' key")
            if "type" not in cfg:
                raise ValueError(f"controllers.{name}.type: required, one of {sorted(CONTROLLER_TYPES)}")
            kind = cfg["type"]
            if not isinstance(kind, str) or len(kind) > 200:
                raise ValueError(
                    f"controllers.{name}.type: unknown {shorten(kind)}, accepted: {sorted(CONTROLLER_TYPES)}"
                )
            try:
                out[name] = validate_controller(name, kind, cfg)
            except ValueError as exc:
                if records is None or kind in BUILTIN_TYPES:
                    raise
                why = str(exc).removeprefix(f"controllers.{name}").lstrip(".:").removeprefix("type:").strip()
                out[name] = offline(kind, cfg, why, records.get(name))
        return out

    @model_validator(mode="after")
    def _check(self) -> Scenario:
        if not self.controllers:
            raise ValueError("controllers: at least one [controllers.NAME] table is required")
        top = 1.0 / self.timing.control_period
        rate = self.sensing.rate if self.sensing is not None else None
        if rate is not None and rate > top * (1 + 1e-9):
            raise ValueError(
                f"sensing.rate: at most the control rate 1/timing.control_period = {top:g} Hz,"
                f" got {rate:g} Hz"
            )
        ac, tm = self.actuation, self.timing
        if ac is not None and ac.jitter_steps(tm.dt) >= tm.substeps:
            top, tc = (tm.substeps - 1) * tm.dt, tm.control_period
            raise ValueError(
                f"actuation.jitter: a latency in [0, timing.control_period = {tc:g} s),"
                f" at most {top:g} s in whole steps of timing.dt, got {ac.jitter:g} s"
            )
        return self

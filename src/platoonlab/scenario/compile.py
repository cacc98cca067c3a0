"""Turn a validated :class:`Scenario` into the packed arrays the engines consume."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from pathlib import Path as FilePath

import numpy as np

from platoonlab.control.base import DynamicController, build_controller
from platoonlab.errors import ScenarioError
from platoonlab.model.robot import RobotParams
from platoonlab.model.terrain import BUMP_NP, ROUGH_NP, SLOPE_NP, ZONE_NP, rough_components
from platoonlab.platoon import path as paths
from platoonlab.scenario import layout as xt
from platoonlab.scenario.platoon import PlatoonConfig
from platoonlab.scenario.schema import PathConfig, Scenario

# Reference and Algorithm 1 modes, as the kernel sees them.
REF_TARGET, REF_POSITION = 0, 1
ALG_INTERPOLATED, ALG_INDEX = 0, 1
#: Feed-forward modes (plat_p's ``feed_forward``): v_d, the predecessor's speed, and its curvature.
FF_NONE, FF_SPEED, FF_SPEED_CURVATURE = 0, 1, 2
FEED_FORWARD = {"none": FF_NONE, "speed": FF_SPEED, "speed_curvature": FF_SPEED_CURVATURE}

#: Layouts of the packed per-world vectors below (name -> index); the engine's batch
#: (:mod:`platoonlab.engine.packing`) unpacks them by these names.
DIST_FIELDS = (
    "force",
    "torque",
    "force_amplitude",
    "torque_amplitude",
    "frequency",
    "force_noise",
    "torque_noise",
)
DIST = {n: i for i, n in enumerate(DIST_FIELDS)}
DIST_NP = len(DIST_FIELDS)
(DIST_FORCE, DIST_TORQUE, DIST_FORCE_AMP, DIST_TORQUE_AMP, DIST_FREQ, DIST_FORCE_NOISE, DIST_TORQUE_NOISE) = (
    range(DIST_NP)
)
KIN_FIELDS = ("k1", "k2", "k3", "speed")
KIN = {n: i for i, n in enumerate(KIN_FIELDS)}
PLAT_FIELDS = ("gap", "start_s", "ramp_up", "headway", "leader_weight", "feed_forward")
PLAT = {n: i for i, n in enumerate(PLAT_FIELDS)}
ENV_FIELDS = ("gravity", "friction_eps", "max_speed", "max_yaw_rate", "max_tracking_error", "bump_window")
ENV = {n: i for i, n in enumerate(ENV_FIELDS)}


@dataclass(frozen=True)
class CompiledScenario:
    """Arrays of one scenario (one world) in the engines' layout.

    Attributes
    ----------
    scenario : Scenario
        The source scenario.
    path : paths.Path
        The resampled path.
    robots : list of RobotParams
        Resolved parameters of each robot, leader first.
    names : list of str
        Name of each robot, leader first (``platoon.names`` or robot1, robot2, …).
    robot_p : ndarray, shape (R, 5)
        Packed robot parameters (see :mod:`platoonlab.model.robot`).
    state0 : ndarray, shape (R, 5)
        Initial state (x, y, θ, v, ω): on the path, along its tangent, at rest.
    s0 : ndarray, shape (R,)
        Initial arc length of each robot.
    zones : ndarray, shape (Z, 6)
        ``(xmin, xmax, ymin, ymax, μ, c)`` per zone.
    zone_names : list of str
        Name of each zone, in the order of ``zones``.
    surface0 : ndarray, shape (2,)
        Default surface (μ, c).
    bumps : ndarray, shape (B, 7)
        ``(cx, cy, ax, ay, radius, height, half_length)`` per bump.
    dist_p : ndarray, shape (R, 7)
        Disturbance parameters per robot.
    kin_p : ndarray, shape (4,)
        ``(k1, k2, k3, v_d)``.
    plat_p : ndarray, shape (6,)
        ``(gap, start_s, ramp_up, headway, leader_weight, feed_forward)``: the headway is
        0 with constant spacing, the leader weight 0 with predecessor-only information
        (docs/model.md §8.5, §8.6).
    env_p : ndarray, shape (6,)
        ``(g, ε_friction, max_speed, max_yaw_rate, max_tracking_error, bump_window)``.
    ref_mode : int
        :data:`REF_TARGET` or :data:`REF_POSITION`, from ``platoon.reference``
        (docs/model.md §8.4).
    alg_mode : int
        :data:`ALG_INTERPOLATED` or :data:`ALG_INDEX`, from ``platoon.algorithm``
        (docs/model.md §8.3).
    slopes, rough, wet, payload : ndarray
        Terrain slopes (S, SLOPE_NP), rough-road components (M, ROUGH_NP), wet patches
        (P, WET_NP) and payload events (E, PAYLOAD_NP) (docs/model.md §4.3, §4.4, §3.6,
        §5.2); see :mod:`platoonlab.scenario.layout`.
    xp, xi : ndarray, shapes (NXP,), (NXI,)
        Friction model, wear, sensing and communication parameters.
    """

    scenario: Scenario
    path: paths.Path
    robots: list[RobotParams]
    names: list[str]
    robot_p: np.ndarray
    state0: np.ndarray
    s0: np.ndarray
    zones: np.ndarray
    zone_names: list[str]
    surface0: np.ndarray
    bumps: np.ndarray
    dist_p: np.ndarray
    kin_p: np.ndarray
    plat_p: np.ndarray
    env_p: np.ndarray
    ref_mode: int
    alg_mode: int
    slopes: np.ndarray = field(default_factory=lambda: np.zeros((0, SLOPE_NP)))
    rough: np.ndarray = field(default_factory=lambda: np.zeros((0, ROUGH_NP)))
    wet: np.ndarray = field(default_factory=lambda: np.zeros((0, xt.WET_NP)))
    payload: np.ndarray = field(default_factory=lambda: np.zeros((0, xt.PAYLOAD_NP)))
    xp: np.ndarray = field(default_factory=lambda: xt.XP_DEFAULT.copy())
    xi: np.ndarray = field(default_factory=lambda: xt.XI_DEFAULT.copy())

    @property
    def n_robots(self) -> int:
        """Number of robots."""
        return len(self.robots)

    def controller(self, name: str) -> DynamicController:
        """The named controller of the scenario, built for the engines.

        Parameters
        ----------
        name : str
            A key of the scenario's ``controllers`` table.

        Raises
        ------
        ScenarioError
            When the scenario has no controller of that name.
        """
        ctrls = self.scenario.controllers
        if name not in ctrls:
            raise ScenarioError(
                f"controller {name!r} is not in this scenario; scenario controllers: {', '.join(ctrls)}"
            )
        return build_controller(name, ctrls[name])


def build_path(scenario: Scenario, base_dir: FilePath | None = None) -> paths.Path:
    """The scenario's path, resampled at ``path.spacing``.

    Paths are memoised by their configuration (and a CSV file's modification time):
    resampling costs ~20 ms, and a batch's worlds must share one path anyway.

    Parameters
    ----------
    scenario : Scenario
        The validated scenario; only its ``path`` table is used.
    base_dir : pathlib.Path or None
        Folder a relative ``path.file`` is resolved against (the scenario file's);
        None: the current folder.
    """
    pc = scenario.path
    file: FilePath | None = None
    stamp = 0.0
    if pc.kind == "csv":
        file = FilePath(pc.file or "")
        if not file.is_absolute() and base_dir is not None:
            file = base_dir / file
        stamp = file.stat().st_mtime if file.is_file() else -1.0
    return _build_path_cached(pc.model_dump_json(), str(file) if file else "", stamp)


@functools.lru_cache(maxsize=32)
def _build_path_cached(config_json: str, file: str, stamp: float) -> paths.Path:
    pc = PathConfig.model_validate_json(config_json)
    if pc.kind == "lemniscate":
        return paths.lemniscate(pc.alpha, pc.spacing)
    if pc.kind == "circle":
        return paths.circle(pc.radius, pc.spacing, pc.center)
    if pc.kind == "points":
        return paths.from_waypoints(
            np.array(pc.points), closed=pc.closed, spacing=pc.spacing, field="path.points"
        )
    return paths.from_csv(FilePath(file), closed=pc.closed, spacing=pc.spacing)


def platoon_vector(pl: PlatoonConfig) -> np.ndarray:
    """The packed platoon parameters (:data:`PLAT_FIELDS`) of a ``[platoon]`` table.

    Parameters
    ----------
    pl : PlatoonConfig
        The validated table.
    """
    headway = pl.headway if pl.spacing == "time_headway" else 0.0
    weight = pl.leader_weight if pl.information == "predecessor_leader" else 0.0
    return np.array(
        [pl.gap, pl.start_s, pl.ramp_up, headway, weight, FEED_FORWARD[pl.feed_forward]], dtype=float
    )


def cruise_gap(pl: PlatoonConfig) -> float:
    """The desired gap at the platoon's speed: d, or d0 + h·v_d with time headway (m).

    Parameters
    ----------
    pl : PlatoonConfig
        The validated table.
    """
    return pl.gap + (pl.headway * pl.speed if pl.spacing == "time_headway" else 0.0)


def compile_scenario(scenario: Scenario, base_dir: FilePath | None = None) -> CompiledScenario:
    """Pack a scenario into engine arrays (one world).

    Parameters
    ----------
    scenario : Scenario
        The validated scenario.
    base_dir : pathlib.Path or None
        Folder a relative ``path.file`` is resolved against (see :func:`build_path`).

    Raises
    ------
    ScenarioError
        When the path cannot be built (e.g. an unreadable CSV), when the platoon does
        not fit on it (on an open path ``start_s`` must leave room for every robot; on
        a closed one R robots at the cruise gap must fit in its length), or when the
        payload events would leave a robot's mass or inertia ≤ 0.
    """
    path = build_path(scenario, base_dir)
    pl = scenario.platoon
    n = pl.n_robots
    robots = [RobotParams(**pl.robot_params(i)) for i in range(n)]
    s0 = pl.start_s - pl.gap * np.arange(n)
    if not path.closed:
        if s0[-1] < 0 or s0[0] > path.length:
            raise ScenarioError(
                f"platoon.start_s: on an open path of length {path.length:.2f} m the platoon of"
                f" {n} robots {pl.gap:g} m apart needs start_s in [{pl.gap * (n - 1):g},"
                f" {path.length:.2f}], got {pl.start_s:g}"
            )
    elif cruise_gap(pl) * n > path.length:
        raise ScenarioError(
            f"platoon.gap: {n} robots {cruise_gap(pl):g} m apart at platoon.speed do not fit on a"
            f" closed path of length {path.length:.2f} m"
        )
    x0, y0, th0 = path.point_at(s0)
    state0 = np.column_stack([x0, y0, th0, np.zeros(n), np.zeros(n)])

    ar = scenario.arena
    zones = np.array([[z.x[0], z.x[1], z.y[0], z.y[1], z.mu, z.c] for z in ar.zones], dtype=float).reshape(
        -1, ZONE_NP
    )
    bumps = []
    for b in ar.bumps:
        norm = math.hypot(*b.axis)
        bumps.append(
            [b.center[0], b.center[1], b.axis[0] / norm, b.axis[1] / norm, b.radius, b.height, b.length / 2]
        )
    d = scenario.disturbance
    ext = _extensions(scenario, robots)
    dist = [getattr(d, name) for name in DIST_FIELDS]
    lim = scenario.limits
    return CompiledScenario(
        scenario=scenario,
        path=path,
        robots=robots,
        names=pl.robot_names(),
        robot_p=np.array([r.packed() for r in robots]),
        state0=state0,
        s0=np.mod(s0, path.length) if path.closed else s0,
        zones=zones,
        zone_names=[z.name for z in ar.zones],
        surface0=np.array([ar.default.mu, ar.default.c]),
        bumps=np.array(bumps, dtype=float).reshape(-1, BUMP_NP),
        dist_p=np.tile(np.array(dist, dtype=float), (n, 1)),
        kin_p=np.array([scenario.kinematic.k1, scenario.kinematic.k2, scenario.kinematic.k3, pl.speed]),
        plat_p=platoon_vector(pl),
        env_p=np.array(
            [
                ar.gravity,
                ar.friction_smoothing,
                lim.max_speed,
                lim.max_yaw_rate,
                lim.max_tracking_error,
                ar.bump_window,
            ]
        ),
        ref_mode=REF_POSITION if pl.reference == "predecessor_position" else REF_TARGET,
        alg_mode=ALG_INDEX if pl.algorithm == "index" else ALG_INTERPOLATED,
        **ext,
    )


def _slope_rows(scenario: Scenario) -> np.ndarray:
    """Slopes and ramps as oriented rectangles of constant gradient (SLOPE_NP rows)."""
    rows = []
    for sl in scenario.arena.slopes:
        u = np.array(sl.direction) / math.hypot(*sl.direction)
        g = math.tan(math.radians(sl.angle_deg)) * u
        rows.append([*sl.center, *u, sl.length / 2, sl.width / 2, *g])
    for rp in scenario.arena.ramps:
        u = np.array(rp.direction) / math.hypot(*rp.direction)
        tb = math.tan(math.radians(rp.angle_deg))
        run = rp.height / tb
        off = (rp.top_length + run) / 2
        c = np.array(rp.center)
        rows.append([*(c - off * u), *u, run / 2, rp.width / 2, *(tb * u)])  # up
        rows.append([*(c + off * u), *(-u), run / 2, rp.width / 2, *(-tb * u)])  # down
    return np.array(rows, dtype=float).reshape(-1, SLOPE_NP)


def _payload_rows(scenario: Scenario, robots: list[RobotParams]) -> np.ndarray:
    """Payload events (PAYLOAD_NP rows); checks that no robot's mass or inertia drops ≤ 0."""
    pl = scenario.platoon
    rows = []
    dm = np.zeros(len(robots))
    dj = np.zeros(len(robots))
    for i, e in enumerate(pl.payload_events):
        who = -1 if e.robot == "all" else int(e.robot)
        hit = slice(None) if who == -1 else slice(who, who + 1)
        dm[hit] += min(e.delta_mass, 0.0)
        dj[hit] += min(e.delta_inertia, 0.0)
        for r, rob in enumerate(robots):
            if rob.mass + dm[r] <= 0 or rob.inertia + dj[r] <= 0:
                what = "delta_mass" if rob.mass + dm[r] <= 0 else "delta_inertia"
                raise ScenarioError(
                    f"platoon.payload_events.{i}.{what}: would leave robot {r} with a mass or"
                    f" inertia ≤ 0 (mass {rob.mass:g} kg, inertia {rob.inertia:g} kg·m²)"
                )
        if e.region is not None:
            mode, t, box = 1.0, 0.0, [*e.region.x, *e.region.y]
        else:
            mode, t, box = 0.0, float(e.at), [0.0, 0.0, 0.0, 0.0]
        rows.append([who, mode, t, *box, e.delta_mass, e.delta_inertia])
    return np.array(rows, dtype=float).reshape(-1, xt.PAYLOAD_NP)


def _extensions(scenario: Scenario, robots: list[RobotParams]) -> dict[str, np.ndarray]:
    """The arrays of a scenario's optional features (defaults when they are absent).

    Terrain slopes, rough road, wet patches and payload events, and the friction-model,
    wear, sensing and channel parameters (``xp``, ``xi``).
    """
    ar = scenario.arena
    xp = xt.XP_DEFAULT.copy()
    xi = xt.XI_DEFAULT.copy()
    xi[xt.XI_FMODEL] = xt.FRICTION_MODELS[ar.friction_model]
    xp[xt.XP_SRATIO] = ar.stribeck.static_ratio
    xp[xt.XP_VS] = ar.stribeck.speed
    xp[xt.XP_SIGMA0] = ar.lugre.sigma0
    xp[xt.XP_SIGMA1] = ar.lugre.sigma1
    if ar.wear is not None:
        xi[xt.XI_WEAR] = 1
        xp[xt.XP_WEAR_MU] = ar.wear.mu_rate
        xp[xt.XP_WEAR_C] = ar.wear.c_rate
        xp[xt.XP_WEAR_FLOOR] = ar.wear.floor
    sn = scenario.sensing
    if sn is not None:
        xi[xt.XI_SENSE] = 1
        xi[xt.XI_SENSE_SEED] = sn.seed
        xp[[xt.XP_SN_POS, xt.XP_SN_TH, xt.XP_SN_V, xt.XP_SN_W]] = [
            sn.position,
            sn.heading,
            sn.speed,
            sn.yaw_rate,
        ]
    cm = scenario.communication
    if cm is not None:
        xi[[xt.XI_COMM, xt.XI_DELAY, xt.XI_PERIOD, xt.XI_COMM_SEED]] = [1, cm.delay, cm.period, cm.seed]
        xp[xt.XP_LOSS] = cm.loss
    rough = np.zeros((0, ROUGH_NP))
    if ar.rough is not None:
        rc = ar.rough
        rough = rough_components(rc.amplitude, rc.wavelength, rc.n_waves, rc.seed)
    wet = np.array(
        [[p.x[0], p.x[1], p.y[0], p.y[1], p.mu_scale, p.c_scale, p.t_start, p.t_end] for p in ar.wet_patches],
        dtype=float,
    ).reshape(-1, xt.WET_NP)
    return {
        "slopes": _slope_rows(scenario),
        "rough": rough,
        "wet": wet,
        "payload": _payload_rows(scenario, robots),
        "xp": xp,
        "xi": xi,
    }

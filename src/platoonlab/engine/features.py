"""Optional features of a world: plant extensions, sensing noise, the predecessor channel.

Layouts of the packed arrays (one row per world unless said), the bundles the kernel
receives (:class:`Sensing`, :class:`Channel`, :class:`Payload`, :class:`ExtendedPlant`;
``None`` when no world of a batch uses the feature, so that its code is not even
compiled) and the small compiled helpers the engines call once per control period:

- ``xp`` (W, NXP) floats and ``xi`` (W, NXI) ints: friction model, tyre wear, sensing
  noise and communication parameters (``XP_*`` and ``XI_*``, whose layouts the scenario
  compiler fills and :mod:`platoonlab.scenario.layout` defines; re-exported here);
- ``slopes`` (W, S, SLOPE_NP) and ``rough`` (W, M, ROUGH_NP): terrain
  (:mod:`platoonlab.model.terrain`);
- ``wet`` (W, P, WET_NP): wet patches ``(xmin, xmax, ymin, ymax, mu_scale, c_scale,
  t_start, t_end)``, the scale ramping linearly from 1 at t_start to its value at t_end;
- ``payload`` (W, E, PAYLOAD_NP): payload events ``(robot, mode, t, xmin, xmax, ymin,
  ymax, delta_mass, delta_inertia)``, robot −1 for all, mode 0 at a time, 1 on entering
  a rectangle; each fires once per robot.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from platoonlab.engine.jit import njit
from platoonlab.scenario.layout import (  # noqa: F401  (the layouts the engine reads, re-exported)
    COULOMB_VISCOUS,
    FRICTION_MODELS,
    LUGRE,
    NXI,
    NXP,
    PAY_DJ,
    PAY_DM,
    PAY_MODE,
    PAY_ROBOT,
    PAY_T,
    PAY_X0,
    PAY_X1,
    PAY_Y0,
    PAY_Y1,
    PAYLOAD_FIELDS,
    PAYLOAD_NP,
    PAYLOAD_PAD,
    STRIBECK,
    WET_NP,
    WET_PAD,
    XI_COMM,
    XI_COMM_SEED,
    XI_DEFAULT,
    XI_DELAY,
    XI_FMODEL,
    XI_PERIOD,
    XI_SENSE,
    XI_SENSE_SEED,
    XI_WEAR,
    XP_DEFAULT,
    XP_LOSS,
    XP_SIGMA0,
    XP_SIGMA1,
    XP_SN_POS,
    XP_SN_TH,
    XP_SN_V,
    XP_SN_W,
    XP_SRATIO,
    XP_VS,
    XP_WEAR_C,
    XP_WEAR_FLOOR,
    XP_WEAR_MU,
)

if TYPE_CHECKING:
    from platoonlab.engine.batch import PlantState, Robots
    from platoonlab.scenario.compile import CompiledScenario

#: A message of the predecessor channel: (reference arc length, measured projection,
#: reference index, measured speed, curvature at the reference) (``docs/model.md`` §5.4).
MSG_SREF, MSG_SMEAS, MSG_INDEX, MSG_SPEED, MSG_CURV = 0, 1, 2, 3, 4
NMSG = 5

# Per-robot friction state handed to the plant (rx[r]): (mu scale, c scale, z_right, z_left).
RX_MU, RX_C, RX_ZR, RX_ZL = 0, 1, 2, 3
NRX = 4


@njit(cache=True)
def wet_factors(wet: np.ndarray, t: float, out: np.ndarray) -> None:
    """Rectangles and current (μ, c) scales of the wet patches at time t (into ``out``).

    The scale goes linearly from 1 at t_start to its full value at t_end, then stays
    (``docs/model.md`` §3.6): with u = clip((t − t_start)/(t_end − t_start), 0, 1),

        scale(t) = 1 + (scale − 1) u.

    Parameters
    ----------
    wet : ndarray
        The world's wet patches, ``(P, WET_NP)`` rows ``(xmin, xmax, ymin, ymax,
        mu_scale, c_scale, t_start, t_end)`` (m, –, –, s).
    t : float
        The time (s).
    out : ndarray
        ``(P, WET_NP)``; receives each patch's rectangle and its current μ and c scales
        (columns 6, 7 are left as they are).
    """
    for p in range(wet.shape[0]):
        t0 = wet[p, 6]
        t1 = wet[p, 7]
        if t <= t0:
            u = 0.0
        elif t >= t1:
            u = 1.0
        else:
            u = (t - t0) / (t1 - t0)
        for q in range(4):
            out[p, q] = wet[p, q]
        out[p, 4] = 1.0 + (wet[p, 4] - 1.0) * u
        out[p, 5] = 1.0 + (wet[p, 5] - 1.0) * u


@njit(cache=True)
def gauss(u1: float, u2: float) -> float:
    """Standard normal from two uniforms in [−1, 1) (Box–Muller).

    With a = 1 − (u1 + 1)/2 ∈ (0, 1] and φ = π (u2 + 1): n = √(−2 ln a) cos φ.

    Parameters
    ----------
    u1, u2 : float
        Independent uniforms in [−1, 1) (:func:`hash_uniform`).
    """
    a = 1.0 - 0.5 * (u1 + 1.0)  # (0, 1]
    return math.sqrt(-2.0 * math.log(a)) * math.cos(math.pi * (u2 + 1.0))


@njit(cache=True)
def hash_uniform(seed: np.uint64, a: np.uint64, b: np.uint64) -> float:
    """Counter-based uniform in [-1, 1): SplitMix64 of (seed, a, b).

    Counter-based so a world's noise does not depend on batching, threads or the engine
    (``docs/model.md`` §10.4): the same (seed, a, b) always gives the same number.

    Parameters
    ----------
    seed : uint64
        The noise stream (the scenario seed, mixed with a feature's own seed).
    a, b : uint64
        The two counters, e.g. a per robot and quantity, b the control instant.
    """
    z = seed ^ (a * np.uint64(0x9E3779B97F4A7C15)) ^ (b * np.uint64(0xBF58476D1CE4E5B9))
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    z = z ^ (z >> np.uint64(31))
    return (z >> np.uint64(11)) * (1.0 / 9007199254740992.0) * 2.0 - 1.0


def _stream(seed: int, sub: int, mult: int) -> np.uint64:
    """A world's noise stream: the scenario seed mixed with a feature's own seed."""
    return np.uint64((seed ^ ((sub * mult) % 2**64)) % 2**64)


class Sensing(NamedTuple):
    """Gaussian measurement noise per world, each (Wp,): standard deviations and stream."""

    on: np.ndarray  # bool
    position: np.ndarray  # m
    heading: np.ndarray  # rad
    speed: np.ndarray  # m/s
    yaw_rate: np.ndarray  # rad/s
    seed: np.ndarray  # uint64


class Channel(NamedTuple):
    """The predecessor channel per world: delay and broadcast period in control periods."""

    on: np.ndarray  # (Wp,) bool
    delay: np.ndarray  # (Wp,) int64
    period: np.ndarray  # (Wp,) int64
    loss: np.ndarray  # (Wp,) probability
    seed: np.ndarray  # (Wp,) uint64
    history: np.ndarray  # (Wp, R, max delay + 1, NMSG): what robot r sent at each instant
    held: np.ndarray  # (Wp, R, 2 NMSG): what each follower holds of its predecessor, its leader


class Payload(NamedTuple):
    """Payload events per world (Wp, E, PAYLOAD_NP) and which fired (Wp, E, R)."""

    events: np.ndarray
    fired: np.ndarray


class ExtendedPlant(NamedTuple):
    """Plant extensions per world (friction models, wear, wet patches, slopes, rough road).

    Worlds with any of them are integrated one by one with the point-wise plant of
    :mod:`platoonlab.engine.plant_point` (the per-world packed zone and bump tables below).
    """

    xi: np.ndarray  # (Wp, NXI)
    xp: np.ndarray  # (Wp, NXP)
    slopes: np.ndarray  # (Wp, S, SLOPE_NP)
    rough: np.ndarray  # (Wp, M, ROUGH_NP)
    wet: np.ndarray  # (Wp, P, WET_NP)
    wet_now: np.ndarray  # (Wp, P, WET_NP), scales at the current instant
    rx: np.ndarray  # (Wp, R, NRX) friction state per robot
    travelled: np.ndarray  # (R, Wp) distance for tyre wear, m
    zones: np.ndarray  # (Wp, Z, ZONE_NP)
    bumps: np.ndarray  # (Wp, B, BUMP_NP)
    surface: np.ndarray  # (Wp, 2) default (μ, c)


class Features(NamedTuple):
    """The optional bundles of a batch; ``None`` when no world uses them."""

    sensing: Sensing | None
    channel: Channel | None
    payload: Payload | None
    plant: ExtendedPlant | None


def extended_plant(world: CompiledScenario) -> bool:
    """Whether a world needs the extended plant (any plant extension on).

    Parameters
    ----------
    world : CompiledScenario
        The world: a friction model other than Coulomb + viscous, tyre wear, wet patches,
        slopes or a rough road each count.
    """
    return bool(
        world.xi[XI_FMODEL] != COULOMB_VISCOUS
        or world.xi[XI_WEAR] != 0
        or world.wet.shape[0]
        or world.slopes.shape[0]
        or world.rough.shape[0]
    )


def _pad_world(arrs: list[np.ndarray], wp: int, fill: np.ndarray | None = None) -> np.ndarray:
    """Per-world tables (rows may differ in count) stacked as (Wp, n, width)."""
    width = arrs[0].shape[-1] if arrs[0].ndim > 1 else 0
    if width:
        n = max(a.shape[0] for a in arrs)
        arrs = [np.vstack([a, np.tile(fill, (n - a.shape[0], 1))]) if a.shape[0] < n else a for a in arrs]
    out = np.stack(arrs)
    if wp > out.shape[0]:
        out = np.concatenate([out, np.repeat(out[:1], wp - out.shape[0], axis=0)])
    return np.ascontiguousarray(out)


def pack_features(worlds: Sequence[CompiledScenario], wp: int, n_robots: int) -> Features:
    """The optional bundles of a batch of worlds (padded to ``wp`` worlds).

    Parameters
    ----------
    worlds : sequence of CompiledScenario
        The batch's worlds, in order.
    wp : int
        The padded world count (a multiple of the block width); padding worlds copy
        world 0.
    n_robots : int
        Robots per world.

    Returns
    -------
    Features
        Each bundle, or ``None`` when no world of the batch uses it.
    """
    from platoonlab.model.terrain import BUMP_NP, BUMP_PAD, ROUGH_NP, SLOPE_NP, ZONE_NP, ZONE_PAD

    xi = _pad_world([w.xi for w in worlds], wp)
    xp = _pad_world([w.xp for w in worlds], wp)
    seeds = [int(w.scenario.seed) for w in worlds]
    seeds += [seeds[0]] * (wp - len(seeds))
    sensing = channel = payload = plant = None
    if np.any(xi[:, XI_SENSE] != 0):
        sensing = Sensing(
            xi[:, XI_SENSE] != 0,
            xp[:, XP_SN_POS].copy(),
            xp[:, XP_SN_TH].copy(),
            xp[:, XP_SN_V].copy(),
            xp[:, XP_SN_W].copy(),
            np.array(
                [
                    _stream(s, int(x), 0xD1B54A32D192ED03)
                    for s, x in zip(seeds, xi[:, XI_SENSE_SEED], strict=True)
                ]
            ),
        )
    if np.any(xi[:, XI_COMM] != 0):
        on = xi[:, XI_COMM] != 0
        delay = np.where(on, xi[:, XI_DELAY], 0)
        channel = Channel(
            on,
            delay,
            np.where(on, xi[:, XI_PERIOD], 1),
            xp[:, XP_LOSS].copy(),
            np.array(
                [
                    _stream(s, int(x), 0x8CB92BA72F3D8DD7)
                    for s, x in zip(seeds, xi[:, XI_COMM_SEED], strict=True)
                ]
            ),
            np.zeros((wp, n_robots, int(delay.max()) + 1, NMSG)),
            np.zeros((wp, n_robots, 2 * NMSG)),
        )
    if any(w.payload.shape[0] for w in worlds):
        ev = _pad_world([w.payload.reshape(-1, PAYLOAD_NP) for w in worlds], wp, PAYLOAD_PAD)
        payload = Payload(ev, np.zeros((wp, ev.shape[1], n_robots), dtype=np.bool_))
    if any(extended_plant(w) for w in worlds):
        rx = np.zeros((wp, n_robots, NRX))
        rx[:, :, RX_MU] = 1.0
        rx[:, :, RX_C] = 1.0
        wet = _pad_world([w.wet.reshape(-1, WET_NP) for w in worlds], wp, WET_PAD)
        plant = ExtendedPlant(
            xi,
            xp,
            _pad_world(
                [w.slopes.reshape(-1, SLOPE_NP) for w in worlds], wp, np.array([0, 0, 1, 0, -1, -1, 0, 0.0])
            ),
            _pad_world([w.rough.reshape(-1, ROUGH_NP) for w in worlds], wp, np.zeros(ROUGH_NP)),
            wet,
            wet.copy(),
            rx,
            np.zeros((n_robots, wp)),
            _pad_world([w.zones.reshape(-1, ZONE_NP) for w in worlds], wp, ZONE_PAD),
            _pad_world([w.bumps.reshape(-1, BUMP_NP) for w in worlds], wp, BUMP_PAD),
            _pad_world([w.surface0 for w in worlds], wp),
        )
    return Features(sensing, channel, payload, plant)


@njit(cache=True, _nrt=False)
def apply_payload(ev: Payload, w: int, r: int, t: float, st: PlantState, rob: Robots) -> None:
    """Fire robot r's due payload events of world w at instant t: m += Δm, J += ΔJ.

    An event is due at the first control instant t ≥ its time (mode 0) or at the first
    one with the robot's centre inside its rectangle (mode 1), and fires once per robot
    (``docs/model.md`` §5.2).

    Parameters
    ----------
    ev : Payload
        The worlds' events ``(Wp, E, PAYLOAD_NP)``; ``ev.fired[w, e, r]`` is set.
    w, r : int
        The world and the robot.
    t : float
        The control instant (s).
    st : PlantState
        The plant state (the robot's position, m); read.
    rob : Robots
        The robots' parameters; ``mass`` (kg) and ``inertia`` (kg·m²) of robot r change.
    """
    events = ev.events[w]
    for e in range(events.shape[0]):
        who = int(events[e, PAY_ROBOT])
        if ev.fired[w, e, r] or not (who == -1 or who == r):
            continue
        if events[e, PAY_MODE] == 0.0:
            due = t >= events[e, PAY_T] - 1e-9
        else:
            x = st.x[r, w]
            y = st.y[r, w]
            due = events[e, PAY_X0] <= x < events[e, PAY_X1] and events[e, PAY_Y0] <= y < events[e, PAY_Y1]
        if due:
            ev.fired[w, e, r] = True
            rob.mass[r, w] += events[e, PAY_DM]
            rob.inertia[r, w] += events[e, PAY_DJ]

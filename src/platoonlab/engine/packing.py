"""Packing compiled scenarios into the embedded engine's batch (:mod:`platoonlab.engine.batch`).

:func:`pack` builds a batch's bundles from compiled scenarios (one world each): it is the
only code that knows the packed scenario arrays' column order
(:mod:`platoonlab.scenario.compile`). Per-world arrays are stacked along a last world
axis padded to :data:`platoonlab.engine.vecmath.LANES` with copies of world 0; worlds
with fewer zones or bumps than the most get inert rows. :func:`path_table` gives the
shared path in the engines' table form (uniform arc-length spacing, ``docs/model.md``
§8.1) with the chord bounds the projection uses (:func:`chord_reach`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from platoonlab.control.base import MAX_STATE, DynamicController
from platoonlab.engine import features as ft
from platoonlab.engine.batch import (
    EULER,
    NIN,
    NOBS,
    NOUT,
    RK4,
    Arena,
    Batch,
    Controllers,
    Disturbance,
    Memory,
    PathTable,
    PlantState,
    Platoon,
    Records,
    Robots,
    Timing,
)
from platoonlab.engine.builtin_laws import law_id
from platoonlab.engine.layout import NCH, NSTATUS, n_acc
from platoonlab.engine.loop import pack_loop
from platoonlab.engine.vecmath import padded
from platoonlab.model import robot as rb
from platoonlab.model import terrain as tr
from platoonlab.scenario.compile import DIST, ENV, KIN, PLAT, CompiledScenario


def _world_rows(values: list[np.ndarray], wp: int) -> np.ndarray:
    """Stack per-world arrays along a last world axis, padding with copies of world 0."""
    arr = np.stack(values, axis=-1)
    pad = wp - arr.shape[-1]
    if pad:
        arr = np.concatenate([arr, np.repeat(arr[..., :1], pad, axis=-1)], axis=-1)
    return np.ascontiguousarray(arr)


def _padded_rows(rows: list[np.ndarray], width: int, fill: np.ndarray) -> list[np.ndarray]:
    """Per-world row tables padded to the same count with inert ``fill`` rows."""
    tables = [r.reshape(-1, width) for r in rows]
    n = max([t.shape[0] for t in tables] + [0])
    # Only the short tables are padded (a sweep's worlds mostly share one shape).
    return [t if t.shape[0] == n else np.vstack([t, np.tile(fill, (n - t.shape[0], 1))]) for t in tables]


def path_table(world: CompiledScenario) -> PathTable:
    """The path of a world in the engines' table form.

    Parameters
    ----------
    world : CompiledScenario
        The world; its resampled path (uniform arc-length spacing, ``docs/model.md`` §8.1).
    """
    p = world.path
    turn = float(2 * np.pi * np.round((p.heading[-1] - p.heading[0]) / (2 * np.pi)))
    window = int(1.0 / p.ds) + 2
    return PathTable(
        p.x,
        p.y,
        p.heading,
        p.curvature,
        float(p.ds),
        float(p.length),
        bool(p.closed),
        turn,
        window,
        chord_reach(p.x, p.y, bool(p.closed), window),
    )


def chord_reach(x: np.ndarray, y: np.ndarray, closed: bool, window: int) -> np.ndarray:
    """Lower bounds of the straight distance between waypoints by their steps apart.

    ``reach[m] = min over m ≤ k ≤ 2·window of min_i |p_{i+k} − p_i|`` (indices wrapped on a
    closed path), ``reach[0] = 0``: non-decreasing, it is what lets the projection skip
    waypoints that cannot be nearest (:func:`platoonlab.platoon.query.nearest_waypoint`).

    Parameters
    ----------
    x, y : ndarray
        Waypoints (m), shape (N,).
    closed : bool
        Whether the path is a loop.
    window : int
        The projection's search half-width (points).
    """
    n = x.shape[0]
    steps = 2 * window
    chord = np.full(steps + 1, np.inf)
    chord[0] = 0.0
    for k in range(1, min(steps, n - 1) + 1):
        if closed:
            chord[k] = np.hypot(np.roll(x, -k) - x, np.roll(y, -k) - y).min()
        else:
            chord[k] = np.hypot(x[k:] - x[:-k], y[k:] - y[:-k]).min()
    # Steps the path does not have (k ≥ N) cannot occur: the suffix minimum ignores them.
    return np.minimum.accumulate(chord[::-1])[::-1].copy()


def pack_arena(worlds: Sequence[CompiledScenario], wp: int) -> Arena:
    """The worlds' zones and bumps as (Z, Wp) / (B, Wp) fields.

    Worlds with fewer zones or bumps than the most are padded with inert rows (an empty
    zone, a bump of negative half length), padding worlds copy world 0.

    Parameters
    ----------
    worlds : sequence of CompiledScenario
        The batch's worlds, in order.
    wp : int
        The padded world count.
    """
    zones = _padded_rows([w.zones for w in worlds], tr.ZONE_NP, tr.ZONE_PAD)
    bumps = _padded_rows([w.bumps for w in worlds], tr.BUMP_NP, tr.BUMP_PAD)
    z = _world_rows(zones, wp)  # (Z, 6, Wp)
    b = _world_rows(bumps, wp)  # (B, 7, Wp)
    env = _world_rows([w.env_p for w in worlds], wp)
    surf = _world_rows([w.surface0 for w in worlds], wp)
    c = np.ascontiguousarray
    return Arena(
        c(z[:, tr.ZONE_X0]),
        c(z[:, tr.ZONE_X1]),
        c(z[:, tr.ZONE_Y0]),
        c(z[:, tr.ZONE_Y1]),
        c(z[:, tr.ZONE_MU]),
        c(z[:, tr.ZONE_C]),
        c(surf[tr.SURF_MU]),
        c(surf[tr.SURF_C]),
        c(b[:, tr.BUMP_CX]),
        c(b[:, tr.BUMP_CY]),
        c(b[:, tr.BUMP_AX]),
        c(b[:, tr.BUMP_AY]),
        c(b[:, tr.BUMP_RADIUS]),
        c(b[:, tr.BUMP_HEIGHT]),
        c(b[:, tr.BUMP_HALF]),
        c(env[ENV["gravity"]]),
        c(env[ENV["friction_eps"]]),
        c(env[ENV["bump_window"]]),
    )


def pack(
    worlds: Sequence[CompiledScenario], controllers: Sequence[DynamicController], *, log: bool
) -> tuple[Batch, ft.Features]:
    """Pack compatible worlds (shared path, robot count, timing, modes) into a batch.

    Parameters
    ----------
    worlds : sequence of CompiledScenario
        The worlds, world i run with ``controllers[i]``.
    controllers : sequence of DynamicController
        One per world (built-in laws in any mix, or one user law for the whole batch).
    log : bool
        Whether to keep time series (W × R × samples × NCH floats).
    """
    w0 = worlds[0]
    tm = w0.scenario.timing
    W, R = len(worlds), w0.n_robots
    wp = padded(W)
    n_ctrl = tm.n_control
    timing = Timing(
        tm.dt,
        tm.substeps,
        tm.control_period,
        n_ctrl,
        int(np.ceil(tm.steady_after / tm.control_period - 1e-9)),
        RK4 if tm.integrator == "rk4" else EULER,
        True,
    )
    st = _world_rows([w.state0.T for w in worlds], wp)  # (5, R, Wp)
    state = PlantState(*(np.ascontiguousarray(st[i]) for i in range(5)))
    rp = _world_rows([w.robot_p.T for w in worlds], wp)
    robots = Robots(
        *(
            np.ascontiguousarray(rp[i])
            for i in (rb.MASS, rb.INERTIA, rb.WHEEL_RADIUS, rb.HALF_TRACK, rb.TORQUE_LIMIT)
        )
    )
    dp = _world_rows([w.dist_p.T for w in worlds], wp)
    dist = Disturbance(*(np.ascontiguousarray(dp[DIST[n]]) for n in Disturbance._fields))
    kin = _world_rows([w.kin_p for w in worlds], wp)
    plat = _world_rows([w.plat_p for w in worlds], wp)
    env = _world_rows([w.env_p for w in worlds], wp)
    seeds = _world_rows([np.array(w.scenario.seed, dtype=np.int64) for w in worlds], wp)
    platoon = Platoon(
        kin[KIN["k1"]],
        kin[KIN["k2"]],
        kin[KIN["k3"]],
        kin[KIN["speed"]],
        plat[PLAT["gap"]],
        plat[PLAT["start_s"]],
        plat[PLAT["ramp_up"]],
        plat[PLAT["headway"]],
        plat[PLAT["leader_weight"]],
        np.ascontiguousarray(plat[PLAT["feed_forward"]].astype(np.int64)),
        env[ENV["max_speed"]],
        env[ENV["max_yaw_rate"]],
        env[ENV["max_tracking_error"]],
        seeds.astype(np.uint64),
        int(w0.ref_mode),
        int(w0.alg_mode),
    )
    n_par = max(c.params.size for c in controllers)
    params = np.zeros((wp, R, max(n_par, 1)))
    z = np.zeros((wp, R, MAX_STATE))
    laws = np.zeros(wp, dtype=np.int64)
    for i in range(wp):
        c = controllers[min(i, W - 1)]
        params[i, :, : c.params.size] = c.params
        z[i, :, : c.state0.size] = c.state0
        laws[i] = law_id(c.law)
    path = path_table(w0)
    hint = np.zeros((R, wp), dtype=np.int64)
    s0 = _world_rows([w.s0 for w in worlds], wp)
    for r in range(R):
        for i in range(wp):
            h = int(round(s0[r, i] / path.ds))
            hint[r, i] = h % path.x.shape[0] if path.closed else h
    f = np.zeros((R, wp))
    mem = Memory(
        f.copy(),
        f.copy(),
        f.copy(),
        hint,
        np.zeros((R, wp), dtype=np.int64),
        f.copy(),
        f.copy(),
        f.copy(),
        f.copy(),
    )
    Z, B = max(w.zones.shape[0] for w in worlds), max(w.bumps.shape[0] for w in worlds)
    rec = Records(
        np.zeros((wp, R, NIN)),
        np.zeros((wp, R, NOUT)),
        np.zeros((wp, R, NOBS)),
        np.zeros((W, R, n_ctrl + 1 if log else 0, NCH)),
        np.zeros((W, R, n_acc(Z, B))),
        np.zeros((W, NSTATUS), dtype=np.int64),
    )
    arena = pack_arena(worlds, wp)
    batch = Batch(
        W,
        path,
        timing,
        state,
        robots,
        arena,
        dist,
        platoon,
        Controllers(params, z, max(c.state0.size for c in controllers), laws),
        mem,
        rec,
        pack_loop(worlds, wp, R),
    )
    return batch, ft.pack_features(worlds, wp, R)

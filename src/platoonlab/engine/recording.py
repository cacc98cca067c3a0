"""Step 4 of the control step: the time-series row and the running metric sums.

After the dynamic law has run and its output has been turned into held wheel torques
(:mod:`platoonlab.engine.control_step`), :func:`record` writes robot r's sample k: the
row of the time series (when the batch keeps one; columns of
:data:`platoonlab.engine.layout.CHANNELS`) and its running metric sums (columns of
:data:`platoonlab.engine.layout.ACC_BASE`, then one block per zone, the default
surface and each bump's window): the sums the metrics of ``docs/model.md`` §9 are
computed from, always with the true state. :func:`zone_at` is the zone lookup at the
robot's centre the metrics are split by (§3.3, §9.5).
"""

from __future__ import annotations

import math

import numpy as np

from platoonlab.engine.batch import (
    OB_GAP,
    OB_GAPE,
    OB_SP,
    OB_SR,
    OB_THR,
    OB_XR,
    OB_YR,
    Arena,
    Memory,
    PlantState,
    Records,
    Robots,
    Timing,
)
from platoonlab.engine.jit import copy_for, entry, inner
from platoonlab.engine.layout import ACC as _ACC
from platoonlab.engine.layout import (
    CH,
    DIAG0,
    NACC_BASE,
    REGION_EX2,
    REGION_EY2,
    REGION_GAP2,
    REGION_N,
    REGION_NP,
)
from platoonlab.model.robot import body_wrench

# Columns of the accumulator row (A_*) and of the log row (C_*) that record() writes.
A_N, A_EX2, A_EY2 = _ACC["n"], _ACC["ex2"], _ACC["ey2"]
A_NS, A_EX2S, A_EY2S = _ACC["n_steady"], _ACC["ex2_steady"], _ACC["ey2_steady"]
A_MAXPOS, A_EFFORT, A_TV = _ACC["max_pos"], _ACC["effort2"], _ACC["tv_torque"]
A_PREV_R, A_PREV_L = _ACC["prev_tau_r"], _ACC["prev_tau_l"]
A_GAP2, A_GAPE2, A_GAP2S, A_GAPE2S = (
    _ACC[n] for n in ("gap2", "gap_euclid2", "gap2_steady", "gap_euclid2_steady")
)
A_MAXGAP, A_MAXGAPE = _ACC["max_gap"], _ACC["max_gap_euclid"]
C_X, C_Y, C_TH, C_V, C_W = CH["x"], CH["y"], CH["theta"], CH["v"], CH["omega"]
C_XR, C_YR, C_THR, C_VC, C_WC = CH["x_ref"], CH["y_ref"], CH["theta_ref"], CH["v_c"], CH["omega_c"]
C_EV, C_EW, C_F, C_TAU = CH["e_v"], CH["e_omega"], CH["F"], CH["tau"]
C_TQR, C_TQL, C_SP, C_SR, C_ZONE = CH["tau_r"], CH["tau_l"], CH["s_path"], CH["s_ref"], CH["zone"]
# Slots of the law's input and output vectors (batch.LAW_INPUTS, batch.LAW_OUTPUTS).
IN_EV, IN_EW, IN_VC, IN_WC = 0, 1, 4, 5
OUT_F, OUT_TAU, OUT_DIAG0 = 0, 1, 2
N_DIAG = 4


@entry
def zone_at(x: float, y: float, w: int, arena: Arena) -> int:
    """Index of the first zone of world w containing (x, y), or −1 (the default surface).

    Zones are half-open rectangles [x0, x1) × [y0, y1), the first containing one wins
    (``docs/model.md`` §3.3); the metrics look them up at the robot's centre (§9.5).

    Parameters
    ----------
    x, y : float
        The point (m).
    w : int
        The world.
    arena : Arena
        The batch's arena; reads ``zone_x0`` … ``zone_y1``, each ``(Z, Wp)``.

    Returns
    -------
    int
        The zone's index, or −1 outside every zone.
    """
    for z in range(arena.zone_mu.shape[0]):
        if arena.zone_x0[z, w] <= x < arena.zone_x1[z, w] and arena.zone_y0[z, w] <= y < arena.zone_y1[z, w]:
            return z
    return -1


# The step's own copy (no Python wrapper to compile, no call): zone_at keeps its wrapper for
# the MuJoCo engine, which calls it from Python.
_zone_at = copy_for(zone_at, "in_record", compiler=inner(inline="always"))


@inner
def _region(acc: np.ndarray, base: int, ex: float, ey: float, gap2: float) -> None:
    """Add one sample to a region's block of ``acc`` at ``base``: (n, Σex², Σey², Σgap²)."""
    acc[base + REGION_N] += 1.0
    acc[base + REGION_EX2] += ex * ex
    acc[base + REGION_EY2] += ey * ey
    acc[base + REGION_GAP2] += gap2


def _record_py(
    w: int, r: int, k: int, st: PlantState, rob: Robots, mem: Memory, rec: Records, arena: Arena, tm: Timing
) -> None:
    """Step 4: the time series row (when kept) and the running metric sums of robot r.

    With the true position p, the reference p_r and the held wheel torques, it adds to
    ``rec.acc[w, r]`` (``docs/model.md`` §9): the sample count and Σ(x_r − x)², Σ(y_r − y)²
    (whole run and, from ``k_steady``, the steady window, §9.2–§9.3), max |p_r − p|, the
    effort Σ(τ_r² + τ_l²)/2 (§9.6), the total variation Σ(|Δτ_r| + |Δτ_l|) (§9.7); for a
    follower the squared gap errors along the path and straight-line and their maxima
    (§9.4); and the region sums of the zone under the robot's centre (or the default
    surface) and of each bump whose window holds it (§9.5). The log row
    (:data:`~platoonlab.engine.layout.CHANNELS`) holds F and τ recomputed from the
    clipped torques (§2.4); its controller-state slots are written by the engine before
    the law runs (the state the law used at t_k).

    Parameters
    ----------
    w, r, k : int
        The world, the robot and the control sample.
    st : PlantState
        The true plant state at t_k; read.
    rob : Robots
        The robots' parameters; reads ``wheel_radius`` and ``half_track`` (for F, τ).
    mem : Memory
        Reads the held wheel torques ``tq_r``, ``tq_l`` (N·m) that
        :func:`~platoonlab.engine.control_step.actuate` set.
    rec : Records
        Reads ``rec.obs[w, r]``, ``rec.inp[w, r]`` and ``rec.out[w, r]`` (the law's
        diagnostics); writes ``rec.log[w, r, k]`` when the log is kept and
        ``rec.acc[w, r]``.
    arena : Arena
        The batch's arena: zones, bumps and ``bump_window`` (m).
    tm : Timing
        The batch's timing; reads ``k_steady``, the first sample of the steady window.
    """
    x = st.x[r, w]
    y = st.y[r, w]
    ob = rec.obs[w, r]
    ex = ob[OB_XR] - x
    ey = ob[OB_YR] - y
    epos = math.sqrt(ex * ex + ey * ey)
    tq_r = mem.tq_r[r, w]
    tq_l = mem.tq_l[r, w]
    zone = _zone_at(x, y, w, arena)
    if rec.log.shape[2] > 0:
        row = rec.log[w, r, k]
        rw = rob.wheel_radius[r, w]
        L = rob.half_track[r, w]
        row[C_X] = x
        row[C_Y] = y
        row[C_TH] = st.theta[r, w]
        row[C_V] = st.v[r, w]
        row[C_W] = st.omega[r, w]
        row[C_XR] = ob[OB_XR]
        row[C_YR] = ob[OB_YR]
        row[C_THR] = ob[OB_THR]
        inp = rec.inp[w, r]
        row[C_VC] = inp[IN_VC]
        row[C_WC] = inp[IN_WC]
        row[C_EV] = inp[IN_EV]
        row[C_EW] = inp[IN_EW]
        row[C_F], row[C_TAU] = body_wrench(tq_r, tq_l, rw, L)
        row[C_TQR] = tq_r
        row[C_TQL] = tq_l
        row[C_SP] = ob[OB_SP]
        row[C_SR] = ob[OB_SR]
        row[C_ZONE] = zone
        for q in range(N_DIAG):
            row[DIAG0 + q] = rec.out[w, r, OUT_DIAG0 + q]
    a = rec.acc[w, r]
    a[A_N] += 1.0
    a[A_EX2] += ex * ex
    a[A_EY2] += ey * ey
    if k >= tm.k_steady:
        a[A_NS] += 1.0
        a[A_EX2S] += ex * ex
        a[A_EY2S] += ey * ey
    a[A_MAXPOS] = max(a[A_MAXPOS], epos)
    a[A_EFFORT] += 0.5 * (tq_r * tq_r + tq_l * tq_l)
    if k > 0:
        a[A_TV] += abs(tq_r - a[A_PREV_R]) + abs(tq_l - a[A_PREV_L])
    a[A_PREV_R] = tq_r
    a[A_PREV_L] = tq_l
    gap2 = 0.0
    if r > 0:
        g_err = ob[OB_GAP]
        e_err = ob[OB_GAPE]
        gap2 = g_err * g_err
        a[A_GAP2] += gap2
        a[A_GAPE2] += e_err * e_err
        a[A_MAXGAP] = max(a[A_MAXGAP], abs(g_err))
        if k >= tm.k_steady:
            a[A_GAP2S] += gap2
            a[A_GAPE2S] += e_err * e_err
        a[A_MAXGAPE] = max(a[A_MAXGAPE], abs(e_err))
    Z = arena.zone_mu.shape[0]
    region = zone if zone >= 0 else Z
    _region(a, NACC_BASE + REGION_NP * region, ex, ey, gap2)
    for b in range(arena.bump_cx.shape[0]):
        # Near a bump: within the arena's bump window of its axis segment.
        half = arena.bump_half_length[b, w]
        if half < 0.0:
            continue
        dx = x - arena.bump_cx[b, w]
        dy = y - arena.bump_cy[b, w]
        ax = arena.bump_ax[b, w]
        ay = arena.bump_ay[b, w]
        along = min(max(dx * ax + dy * ay, -half), half)
        qx = dx - along * ax
        qy = dy - along * ay
        if qx * qx + qy * qy <= arena.bump_window[w] ** 2:
            _region(a, NACC_BASE + REGION_NP * (Z + 1) + REGION_NP * b, ex, ey, gap2)


record = inner(_record_py, forceinline=True)

"""The control step, written once and called by every engine.

At each control instant t_k = k·T_c and for each robot, leader first
(``docs/model.md`` §4–§8):

1. :func:`observe` — check the state for divergence, project the robot on the path,
   measure (seeded sensing noise), build its reference by Algorithm 1 from what its
   predecessor communicated, and run the kinematic backstepping law; the dynamic law's
   inputs go to ``rec.inp[w, r]`` and the rest of what the robot knows to ``rec.obs[w, r]``;
2. the dynamic law ``law(p, z, inp, T_c, out)`` (the engines' kernels call it between
   the two halves, so that a Python policy can be put there instead);
3. :func:`actuate` — (F, τ) to saturated wheel torques, held over the period;
4. :func:`record` — the time series row (when kept) and the running metric sums.

An engine supplies only the plant: it writes the measured-by-physics state into
``batch.state`` before the step and advances it with the held torques after it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from platoonlab.control import kinematic
from platoonlab.engine.batch import (
    NIN,
    OB_E1,
    OB_E2,
    OB_E3,
    OB_GAP,
    OB_GAPE,
    OB_KR,
    OB_SP,
    OB_SR,
    OB_THM,
    OB_THR,
    OB_VM,
    OB_VR,
    OB_WM,
    OB_WR,
    OB_XM,
    OB_XR,
    OB_YM,
    OB_YR,
    REF_TARGET,
    Arena,
    Memory,
    PathTable,
    PlantState,
    Platoon,
    Records,
    Robots,
    Timing,
)
from platoonlab.engine.features import (
    Channel,
    Sensing,
)
from platoonlab.engine.layout import ACC as _ACC
from platoonlab.engine.layout import (
    CH,
    DIAG0,
    NACC_BASE,
    NONFINITE,
    OK,
    REGION_EX2,
    REGION_EY2,
    REGION_GAP2,
    REGION_N,
    REGION_NP,
    SPEED,
    STATUS_CAUSE,
    STATUS_ROBOT,
    STATUS_SAMPLE,
    TRACKING,
    YAW_RATE,
)
from platoonlab.engine.messages import heard, measure, send
from platoonlab.model import robot as _robot
from platoonlab.platoon import query, reference
from platoonlab.scenario.compile import FF_NONE, FF_SPEED_CURVATURE


def _inline(f):  # noqa: ANN001, ANN202
    """A compiled helper without reference counting of the arrays it is passed."""
    return njit(cache=True, _nrt=False)(f.py_func)


# The step's helpers, compiled without reference counting: the bundles passed around are
# records of many arrays, and counting each of them at every call costs more than the work.
kinematic_control = _inline(kinematic.kinematic_control)
posture_error = _inline(kinematic.posture_error)
velocity_inputs = _inline(kinematic.velocity_inputs)
wheel_torques = _inline(_robot.wheel_torques)
path_point = _inline(query.path_point)
project = _inline(query.project)
wrap_gap = _inline(query.wrap_gap)
clamp_arc = _inline(reference.clamp_arc)
follower_reference = _inline(reference.follower_reference)
leader_progress = _inline(reference.leader_progress)

A_N, A_EX2, A_EY2 = _ACC["n"], _ACC["ex2"], _ACC["ey2"]
A_NS, A_EX2S, A_EY2S = _ACC["n_steady"], _ACC["ex2_steady"], _ACC["ey2_steady"]
A_MAXPOS, A_EFFORT, A_TV = _ACC["max_pos"], _ACC["effort2"], _ACC["tv_torque"]
A_PREV_R, A_PREV_L = _ACC["prev_tau_r"], _ACC["prev_tau_l"]
A_GAP2, A_GAPE2, A_GAP2S, A_GAPE2S = (_ACC[n] for n in ("gap2", "gap_euclid2", "gap2_steady",
                                                        "gap_euclid2_steady"))  # fmt: skip
A_MAXGAP, A_MAXGAPE = _ACC["max_gap"], _ACC["max_gap_euclid"]
C_X, C_Y, C_TH, C_V, C_W = CH["x"], CH["y"], CH["theta"], CH["v"], CH["omega"]
C_XR, C_YR, C_THR, C_VC, C_WC = CH["x_ref"], CH["y_ref"], CH["theta_ref"], CH["v_c"], CH["omega_c"]
C_EV, C_EW, C_F, C_TAU = CH["e_v"], CH["e_omega"], CH["F"], CH["tau"]
C_TQR, C_TQL, C_SP, C_SR, C_ZONE = CH["tau_r"], CH["tau_l"], CH["s_path"], CH["s_ref"], CH["zone"]
# Slots of the law's input and output vectors.
IN_EV, IN_EW, IN_VC, IN_WC = 0, 1, 4, 5
OUT_F, OUT_TAU, OUT_DIAG0 = 0, 1, 2
N_DIAG = 4


@njit(cache=True, _nrt=False)
def _divergence(st: PlantState, r: int, w: int, pl: Platoon) -> int:
    """The divergence cause of robot r's state at this instant, or OK."""
    x = st.x[r, w]
    y = st.y[r, w]
    th = st.theta[r, w]
    v = st.v[r, w]
    om = st.omega[r, w]
    if not (np.isfinite(x) and np.isfinite(y) and np.isfinite(th) and np.isfinite(v)
            and np.isfinite(om)):  # fmt: skip
        return NONFINITE
    if abs(v) > pl.max_speed[w]:
        return SPEED
    if abs(om) > pl.max_yaw_rate[w]:
        return YAW_RATE
    return OK


def _observe_py(w: int, r: int, k: int, st: PlantState, path: PathTable, pl: Platoon,
                mem: Memory, rec: Records, tm: Timing, sensing: Sensing | None,
                channel: Channel | None) -> int:  # fmt: skip
    """Steps 1 of the control step for robot r of world w at instant k (see the module).

    Returns OK, or the divergence cause (non-finite state, runaway speed or yaw rate,
    tracking error beyond the limit); then nothing of this robot is recorded.
    """
    cause = _divergence(st, r, w, pl)
    if cause != OK:
        return cause
    x = st.x[r, w]
    y = st.y[r, w]
    th = st.theta[r, w]
    v = st.v[r, w]
    om = st.omega[r, w]
    n = path.x.shape[0]
    sp, mem.hint[r, w] = project(x, y, mem.hint[r, w], path)
    mem.s_proj[r, w] = sp
    xm, ym, thm, vm, omm = x, y, th, v, om
    spm = sp
    if sensing is not None:
        if sensing.on[w]:
            xm, ym, thm, vm, omm = measure(st, r, w, k, sensing)
            spm, _ = project(xm, ym, mem.hint[r, w], path)
    mem.s_meas[r, w] = spm
    s_lead, vd_t = leader_progress(k * tm.period, pl.speed[w], pl.ramp_up[w])
    snap = False
    pk = 0.0
    if r == 0:
        sr = pl.start_s[w] + s_lead
        mem.ref_idx[0, w] = int(math.floor((sr % path.length if path.closed else sr) / path.ds))
        sr = clamp_arc(sr, path.length, path.closed, n, path.ds)
    else:
        lw = pl.leader_weight[w]
        ps, pp, pi, pv, pk, ls, lp, lv = heard(w, r, k, mem, rec, channel, lw > 0.0)
        target = pl.ref_mode == REF_TARGET
        base = ps if target else pp
        i_pred = pi if target else int(math.floor(base / path.ds))
        # Spacing policy (docs/model.md §8.6): d, or d0 + h·v with the follower's speed.
        gap = pl.gap[w] + pl.headway[w] * vm
        if lw > 0.0:
            # Information (§8.5): where the leader's broadcast puts the predecessor,
            # r − 1 gaps behind it, blended into the walk's base.
            lb = (ls if target else lp) - (r - 1) * gap
            base += lw * wrap_gap(lb - base, path.length, path.closed)
            i_pred = int(math.floor((base % path.length if path.closed else base) / path.ds))
            pv += lw * (lv - pv)
        sr, idx, snap = follower_reference(base, i_pred, gap, path.ds, n, path.length,
                                           path.closed, pl.alg_mode == 1)  # fmt: skip
        if snap:
            mem.ref_idx[r, w] = idx
        if pl.feed_forward[w] != FF_NONE:
            vd_t = pv
    mem.s_ref[r, w] = sr
    xr, yr, thr, kap = path_point(sr, path, snap)
    e1, e2, e3 = posture_error(xm, ym, thm, xr, yr, thr)
    ex = xr - x
    ey = yr - y
    if math.sqrt(ex * ex + ey * ey) > pl.max_tracking_error[w]:
        return TRACKING
    # On an open path a reference that reached the end stops there.
    vd_r = vd_t if path.closed or sr < (n - 1) * path.ds - 1e-12 else 0.0
    kap_r = pk if r > 0 and pl.feed_forward[w] == FF_SPEED_CURVATURE else kap
    if channel is not None:
        if channel.on[w]:
            send(channel, w, r, k, sr, spm, mem.ref_idx[r, w], vm, kap)
    vc, wc = kinematic_control(e1, e2, e3, vd_r, vd_r * kap_r, pl.k1[w], pl.k2[w], pl.k3[w])
    velocity_inputs(rec.inp[w, r], vm, omm, vc, wc, mem.vc_prev[r, w], mem.wc_prev[r, w],
                    tm.period, k == 0)  # fmt: skip
    mem.vc_prev[r, w] = vc
    mem.wc_prev[r, w] = wc
    ob = rec.obs[w, r]
    ob[OB_E1] = e1
    ob[OB_E2] = e2
    ob[OB_E3] = e3
    ob[OB_XM] = xm
    ob[OB_YM] = ym
    ob[OB_THM] = thm
    ob[OB_VM] = vm
    ob[OB_WM] = omm
    ob[OB_XR] = xr
    ob[OB_YR] = yr
    ob[OB_THR] = thr
    ob[OB_VR] = vd_r
    ob[OB_WR] = vd_r * kap_r
    ob[OB_SP] = sp
    ob[OB_SR] = sr
    ob[OB_KR] = kap
    if r > 0:
        # The desired gap of the spacing policy at the true speed (the metrics' state).
        want = pl.gap[w] + pl.headway[w] * v
        ob[OB_GAP] = want - wrap_gap(mem.s_proj[r - 1, w] - sp, path.length, path.closed)
        ob[OB_GAPE] = want - math.sqrt((st.x[r - 1, w] - x) ** 2 + (st.y[r - 1, w] - y) ** 2)
    return OK


@njit(cache=True, _nrt=False)
def actuate(w: int, r: int, force: float, torque: float, rob: Robots, mem: Memory) -> None:
    """Step 3: (F, τ) to saturated wheel torques (``docs/model.md`` §2), held by ``mem``."""
    tq_r, tq_l = wheel_torques(force, torque, rob.wheel_radius[r, w], rob.half_track[r, w],
                               rob.torque_limit[r, w])  # fmt: skip
    mem.tq_r[r, w] = tq_r
    mem.tq_l[r, w] = tq_l


@njit(cache=True, _nrt=False)
def zone_at(x: float, y: float, w: int, arena: Arena) -> int:
    """Index of the first zone of world w containing (x, y), or −1 (the default surface)."""
    for z in range(arena.zone_mu.shape[0]):
        if (arena.zone_x0[z, w] <= x < arena.zone_x1[z, w]
                and arena.zone_y0[z, w] <= y < arena.zone_y1[z, w]):  # fmt: skip
            return z
    return -1


@njit(cache=True, _nrt=False)
def _region(acc: np.ndarray, base: int, ex: float, ey: float, gap2: float) -> None:
    acc[base + REGION_N] += 1.0
    acc[base + REGION_EX2] += ex * ex
    acc[base + REGION_EY2] += ey * ey
    acc[base + REGION_GAP2] += gap2


def _record_py(w: int, r: int, k: int, st: PlantState, rob: Robots, mem: Memory, rec: Records,
               arena: Arena, tm: Timing) -> None:  # fmt: skip
    """Step 4: the time series row (when kept) and the running metric sums of robot r.

    The row's controller-state slots are written by the engine before the law runs (the
    state the law used at t_k).
    """
    x = st.x[r, w]
    y = st.y[r, w]
    ob = rec.obs[w, r]
    ex = ob[OB_XR] - x
    ey = ob[OB_YR] - y
    epos = math.sqrt(ex * ex + ey * ey)
    tq_r = mem.tq_r[r, w]
    tq_l = mem.tq_l[r, w]
    zone = zone_at(x, y, w, arena)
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
        row[C_F] = (tq_r + tq_l) / rw
        row[C_TAU] = (tq_r - tq_l) * L / rw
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


observe = njit(cache=True, _nrt=False)(_observe_py)
record = njit(cache=True, _nrt=False)(_record_py)


@njit(cache=True, _nrt=False)
def fail(rec: Records, w: int, r: int, k: int, cause: int) -> None:
    """Mark world w diverged at sample k, robot r (its later samples stay unrecorded)."""
    rec.status[w, STATUS_CAUSE] = cause
    rec.status[w, STATUS_ROBOT] = r
    rec.status[w, STATUS_SAMPLE] = k


#: The law's input width (the documented law signature).
LAW_INPUT_WIDTH = NIN

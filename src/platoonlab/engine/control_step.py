"""The control step, written once and called by every engine.

At each control instant t_k = k·T_c and for each robot, leader first
(``docs/model.md`` §10.1, with §5.3–§5.4, §6 and §8):

1. :func:`observe` — check the state for divergence, project the robot on the path,
   measure (seeded sensing noise), build its reference by Algorithm 1 from what its
   predecessor communicated, and run the kinematic backstepping law; the dynamic law's
   inputs go to ``rec.inp[w, r]`` and the rest of what the robot knows to ``rec.obs[w, r]``;
2. the dynamic law ``law(p, z, inp, T_c, out)`` (the engines' kernels call it between
   the two halves, so that a Python policy can be put there instead);
3. :func:`actuate` — (F, τ) to saturated wheel torques, held over the period;
4. :func:`~platoonlab.engine.recording.record` — the time series row (when kept) and the
   running metric sums (:mod:`platoonlab.engine.recording`).

A robot whose state has diverged (§9.10), or whose law returned a force, torque or
diagnostic that is not finite (:func:`output_fault`), stops its world: :func:`fail`
marks it.

An engine supplies only the plant: it writes the measured-by-physics state into
``batch.state`` before the step and advances it with the held torques after it.
"""

from __future__ import annotations

import math

import numpy as np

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
from platoonlab.engine.jit import copy_for, inner
from platoonlab.engine.layout import (
    CONTROL_DIAG,
    CONTROL_INF,
    CONTROL_NAN,
    NONFINITE,
    OK,
    SPEED,
    STATUS_CAUSE,
    STATUS_ROBOT,
    STATUS_SAMPLE,
    TRACKING,
    YAW_RATE,
)
from platoonlab.engine.loop import Loop, dead_reckon, hold, keep
from platoonlab.engine.messages import heard, noisy, send
from platoonlab.model import robot as _robot
from platoonlab.platoon import query, reference
from platoonlab.scenario.compile import FF_NONE, FF_SPEED_CURVATURE, REF_TARGET


def _inline(f, **names):  # noqa: ANN001, ANN003, ANN202
    """The step's copy of a compiled helper (inlined, no wrappers); ``names``: its callees' copies."""
    return copy_for(f, "in_step", **names)


# The step's helpers, compiled without reference counting: the bundles passed around are
# records of many arrays, and counting each of them at every call costs more than the work.
kinematic_control = _inline(kinematic.kinematic_control)
posture_error = _inline(kinematic.posture_error)
velocity_inputs = _inline(kinematic.velocity_inputs)
wheel_torques = _inline(_robot.wheel_torques)
path_point = _inline(query.path_point)
project = _inline(
    query.project,
    nearest_waypoint=_inline(
        query.nearest_waypoint, reach_steps=_inline(query.reach_steps), scan_window=_inline(query.scan_window)
    ),
)
wrap_gap = _inline(query.wrap_gap)
clamp_arc = _inline(reference.clamp_arc)
follower_reference = _inline(reference.follower_reference, clamp_arc=clamp_arc)
leader_progress = _inline(reference.leader_progress)


@inner
def _divergence(st: PlantState, r: int, w: int, pl: Platoon) -> int:
    """The divergence cause of robot r's state at this instant, or OK."""
    x = st.x[r, w]
    y = st.y[r, w]
    th = st.theta[r, w]
    v = st.v[r, w]
    om = st.omega[r, w]
    if not (np.isfinite(x) and np.isfinite(y) and np.isfinite(th) and np.isfinite(v) and np.isfinite(om)):
        return NONFINITE
    if abs(v) > pl.max_speed[w]:
        return SPEED
    if abs(om) > pl.max_yaw_rate[w]:
        return YAW_RATE
    return OK


def _observe_py(
    w: int,
    r: int,
    k: int,
    st: PlantState,
    path: PathTable,
    pl: Platoon,
    mem: Memory,
    rec: Records,
    tm: Timing,
    sensing: Sensing | None,
    channel: Channel | None,
    loop: Loop | None,
) -> int:
    """Step 1 of the control step for robot r of world w at instant k (see the module).

    In order: the divergence check (``docs/model.md`` §9.10); the projection of the true
    position on the path (§8.1) into ``mem.s_proj``; the measured state and its
    projection (``mem.s_meas``): the true state, or the odometry's (§5.5), plus the
    sensing noise (§5.3), refreshed every M-th instant and held in between (§5.5); the
    reference, for the leader s_r = s_0 + s_lead(t_k) (§8.2), for a follower Algorithm 1
    (§8.3, §8.4) from what it hears of its predecessor (§5.4), with the gap d + h·v of
    the spacing policy (§8.6) and the leader's broadcast blended in (§8.5), into
    ``mem.s_ref`` (and ``mem.ref_idx``); the tracking-error check; the robot's own
    message into the channel; the kinematic law (§6.2) and the dynamic law's inputs
    (§6.3); the observation row, with the gap errors of §9.4 at the true state.

    Parameters
    ----------
    w, r, k : int
        The world, the robot (0 the leader; a follower after its predecessor) and the
        control instant (t_k = k·T_c).
    st : PlantState
        The true plant state, each field ``(R, Wp)``; read.
    path : PathTable
        The shared path as uniform arc-length tables (§8.1).
    pl : Platoon
        Per world: the kinematic gains k1, k2, k3, the reference speed and its ramp, the
        gap, headway, leader weight and feed-forward mode, the divergence limits; the
        batch's reference and Algorithm 1 modes.
    mem : Memory
        What the step keeps between instants; robot r's ``s_proj``, ``hint``, ``s_meas``,
        ``s_ref``, ``ref_idx``, ``vc_prev`` and ``wc_prev`` are updated (a follower reads
        its predecessor's, written earlier in the same instant).
    rec : Records
        ``rec.inp[w, r]`` (the law's inputs, :data:`~platoonlab.engine.batch.LAW_INPUTS`)
        and ``rec.obs[w, r]`` (:data:`~platoonlab.engine.batch.OBSERVATION`) are written;
        without a channel a follower reads its predecessor's ``rec.obs``.
    tm : Timing
        The batch's timing; reads the control period T_c (s).
    sensing : Sensing or None
        Measurement noise per world (§5.3); ``None`` when no world of the batch has any
        (its code is then not compiled).
    channel : Channel or None
        The predecessor channel per world (§5.4); ``None`` when no world has one.
    loop : Loop or None
        The loop's timing per world, sensing rate and odometry (§5.5); ``None`` when no
        world of the batch uses it.

    Returns
    -------
    int
        ``OK``, or the divergence cause (``NONFINITE``, ``SPEED``, ``YAW_RATE`` or
        ``TRACKING`` of :mod:`platoonlab.engine.layout`); then nothing of this robot is
        recorded and the engine calls :func:`fail`.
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
    moved = False
    if loop is not None:
        if loop.odometry[w]:
            # Integrated every period, whether or not this instant refreshes (§5.5).
            xm, ym, thm, vm, omm = dead_reckon(loop, w, r, k, v, om, tm.period)
            moved = True
    fresh, xm, ym, thm, vm, omm, spm = hold(loop, w, r, k, xm, ym, thm, vm, omm, spm)
    if fresh:
        if sensing is not None:
            if sensing.on[w]:
                xm, ym, thm, vm, omm = noisy(xm, ym, thm, vm, omm, r, w, k, sensing)
                moved = True
        if moved:
            spm, _ = project(xm, ym, mem.hint[r, w], path)
        keep(loop, w, r, xm, ym, thm, vm, omm, spm)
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
        sr, idx, snap = follower_reference(
            base, i_pred, gap, path.ds, n, path.length, path.closed, pl.alg_mode == 1
        )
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
    velocity_inputs(rec.inp[w, r], vm, omm, vc, wc, mem.vc_prev[r, w], mem.wc_prev[r, w], tm.period, k == 0)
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


@inner
def actuate(w: int, r: int, force: float, torque: float, rob: Robots, mem: Memory) -> None:
    """Step 3: (F, τ) to saturated wheel torques, held over the period by ``mem``.

    The inverse of the wheel map, each torque clipped to ±τ_max (``docs/model.md`` §2.4):

        τ_r = (R/2)(F + τ/L),   τ_l = (R/2)(F − τ/L).

    Parameters
    ----------
    w, r : int
        The world and the robot.
    force, torque : float
        The law's body force F (N) and yaw torque τ (N·m).
    rob : Robots
        The robots' parameters; reads ``wheel_radius`` R, ``half_track`` L (m) and
        ``torque_limit`` τ_max (N·m).
    mem : Memory
        ``mem.tq_r[r, w]``, ``mem.tq_l[r, w]`` receive the clipped torques (N·m).
    """
    tq_r, tq_l = wheel_torques(
        force, torque, rob.wheel_radius[r, w], rob.half_track[r, w], rob.torque_limit[r, w]
    )
    mem.tq_r[r, w] = tq_r
    mem.tq_l[r, w] = tq_l


observe = inner(_observe_py, forceinline=True)


@inner
def output_fault(out: np.ndarray) -> int:
    """Whether the dynamic law's output at this instant can be used: OK, or why not.

    A NaN or an infinite force or torque would be clipped to ±τ_max and the robot would
    run away later under a cause that is not the law's (docs/model.md §9.10); non-finite
    diagnostics would be logged. Either stops the world at this instant.

    Parameters
    ----------
    out : ndarray, shape (6,)
        The law's output ``(F, τ, s_v, s_ω, ρ_v, ρ_ω)``
        (:data:`~platoonlab.engine.batch.LAW_OUTPUTS`).

    Returns
    -------
    int
        ``OK``, ``CONTROL_NAN`` (F or τ is NaN), ``CONTROL_INF`` (F or τ is infinite) or
        ``CONTROL_DIAG`` (a diagnostic is not finite), of :mod:`platoonlab.engine.layout`.
    """
    f = out[0]
    tq = out[1]
    if not (np.isfinite(f) and np.isfinite(tq)):
        return CONTROL_NAN if f != f or tq != tq else CONTROL_INF
    if not (np.isfinite(out[2]) and np.isfinite(out[3]) and np.isfinite(out[4]) and np.isfinite(out[5])):
        return CONTROL_DIAG
    return OK


@inner
def fail(rec: Records, w: int, r: int, k: int, cause: int) -> None:
    """Mark world w diverged at sample k, robot r (its later samples stay unrecorded).

    Parameters
    ----------
    rec : Records
        The batch's records; row ``rec.status[w]`` receives (cause, robot, sample).
    w, r, k : int
        The world, the robot that diverged and the control sample.
    cause : int
        The divergence cause :func:`observe` or :func:`output_fault` returned
        (:mod:`platoonlab.engine.layout`).
    """
    rec.status[w, STATUS_CAUSE] = cause
    rec.status[w, STATUS_ROBOT] = r
    rec.status[w, STATUS_SAMPLE] = k


#: The law's input width (the documented law signature).
LAW_INPUT_WIDTH = NIN

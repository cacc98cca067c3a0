"""What the block plant is given for a control period, and what it gives back.

Before the block plant (:mod:`platoonlab.engine.plant`) integrates robot r over a period,
:func:`load_robot` copies the robot's state, the body force and torque of its held wheel
torques and its constants from the batch into the scratch vector
(:mod:`platoonlab.engine.scratch`), and :func:`disturbances` writes the period's
disturbances d_v, d_ω (``docs/model.md`` §5.1), whose sinusoids
:func:`periodic_disturbances` re-evaluates at each physics step; afterwards
:func:`store_robot` writes the advanced state back. Each loop runs over the block's
worlds; :func:`platoonlab.engine.plant.variant` re-creates these helpers for each block
width.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from platoonlab.engine.batch import Arena, Disturbance, PlantState, Robots
from platoonlab.engine.features import hash_uniform
from platoonlab.engine.vecmath import LANES

# The scratch offsets these helpers read as globals; plant.variant() rebinds them per width.
from platoonlab.engine.scratch import (  # isort: skip
    DV1, DV4, DVM, DW1, DW4, DWM, EPS, FORCE, HALF, HALF_MG, INERTIA, MASS, NOISE_V, NOISE_W, TH0,
    TORQUE, V0, W0, X0, Y0,
)  # fmt: skip


@njit(cache=True, error_model="numpy", _nrt=False)
def load_robot(scr: np.ndarray, r: int, lo: int, st: PlantState, rob: Robots,
               tq_r: np.ndarray, tq_l: np.ndarray, arena: Arena) -> None:  # fmt: skip
    """Copy robot r's state, held actuation and constants of the block's worlds into ``scr``.

    For each world w = lo + i of the block: the state (x, y, θ, v, ω) into rows ``X0`` …
    ``W0``; the body force and torque of the held wheel torques (``docs/model.md`` §2.4)

        F = (τ_r + τ_l)/R,   τ = (τ_r − τ_l)·L/R

    into ``FORCE``, ``TORQUE``; m, J, L, m g/2 and ε into ``MASS``, ``INERTIA``, ``HALF``,
    ``HALF_MG``, ``EPS``, constant over the period.

    Parameters
    ----------
    scr : ndarray
        The block's scratch vector, ``(NSCRATCH,)`` floats (rows of
        :mod:`platoonlab.engine.scratch`); written.
    r : int
        The robot (0 the leader).
    lo : int
        The block's first world (the block is worlds ``lo`` … ``lo + LANES − 1``).
    st : PlantState
        The batch's plant state, ``x``, ``y`` (m), ``theta`` (rad), ``v`` (m/s), ``omega``
        (rad/s), each ``(R, Wp)``; read.
    rob : Robots
        The robots' parameters, each ``(R, Wp)``; reads ``mass`` (kg), ``inertia``
        (kg·m²), ``wheel_radius`` R and ``half_track`` L (m).
    tq_r, tq_l : ndarray
        The held right and left wheel torques, ``(R, Wp)``, N·m, already clipped
        (``Memory.tq_r``, ``Memory.tq_l``).
    arena : Arena
        The batch's arena; reads ``gravity`` g (m/s²) and ``friction_eps`` ε (m/s), each
        ``(Wp,)``.
    """
    for i in range(LANES):
        w = lo + i
        scr[X0 + i] = st.x[r, w]
        scr[Y0 + i] = st.y[r, w]
        scr[TH0 + i] = st.theta[r, w]
        scr[V0 + i] = st.v[r, w]
        scr[W0 + i] = st.omega[r, w]
        rw = rob.wheel_radius[r, w]
        L = rob.half_track[r, w]
        scr[FORCE + i] = (tq_r[r, w] + tq_l[r, w]) / rw
        scr[TORQUE + i] = (tq_r[r, w] - tq_l[r, w]) * L / rw
        scr[MASS + i] = rob.mass[r, w]
        scr[INERTIA + i] = rob.inertia[r, w]
        scr[HALF + i] = L
        scr[HALF_MG + i] = 0.5 * rob.mass[r, w] * arena.gravity[w]
        scr[EPS + i] = arena.friction_eps[w]


@njit(cache=True, error_model="numpy", _nrt=False)
def store_robot(scr: np.ndarray, r: int, lo: int, st: PlantState) -> None:
    """Write the advanced state of robot r (rows ``X0`` … ``W0``) back into the batch.

    Parameters
    ----------
    scr : ndarray
        The block's scratch vector (see :func:`load_robot`); read.
    r : int
        The robot.
    lo : int
        The block's first world.
    st : PlantState
        The batch's plant state; ``x``, ``y``, ``theta``, ``v``, ``omega`` of robot r in
        the block's worlds are written.
    """
    for i in range(LANES):
        w = lo + i
        st.x[r, w] = scr[X0 + i]
        st.y[r, w] = scr[Y0 + i]
        st.theta[r, w] = scr[TH0 + i]
        st.v[r, w] = scr[V0 + i]
        st.omega[r, w] = scr[W0 + i]


@njit(cache=True, error_model="numpy", _nrt=False)
def disturbances(scr: np.ndarray, r: int, lo: int, k: int, dist: Disturbance,
                 seed: np.ndarray) -> bool:  # fmt: skip
    """Constant part and held noise of d_v, d_ω of period k; whether any is periodic.

    The disturbances of ``docs/model.md`` §5.1 are d(t) = d_0 + a sin(2π f t) + n_k. This
    writes, per world, the held noise n_k (``NOISE_V``, ``NOISE_W``) and d_0 + a·0 + n_k
    (``DV1``, ``DW1``); the noise is a counter-based draw, the same in any batch,

        n_v = force_noise · u(seed, 2r + 1, k),   n_ω = torque_noise · u(seed, 2r + 2, k),

    with u uniform in [−1, 1) (:func:`~platoonlab.engine.features.hash_uniform`). When no
    world of the block has a sinusoid, the stage rows ``DVM`` … ``DW4`` get the same values
    (the disturbance is then constant over the period); otherwise
    :func:`periodic_disturbances` sets them at each step.

    Parameters
    ----------
    scr : ndarray
        The block's scratch vector (see :func:`load_robot`); written.
    r : int
        The robot.
    lo : int
        The block's first world.
    k : int
        The control period, the noise's counter (period k starts at t = k·T_c).
    dist : Disturbance
        The disturbance parameters, each ``(R, Wp)``: ``force`` d_v,0 (N), ``torque``
        d_ω,0 (N·m), ``force_amplitude`` (N), ``torque_amplitude`` (N·m), ``frequency``
        (Hz), ``force_noise`` (N) and ``torque_noise`` (N·m); read.
    seed : ndarray
        The worlds' scenario seeds, ``(Wp,)`` uint64 (``Platoon.seed``).

    Returns
    -------
    bool
        Whether any world of the block has a non-zero sinusoid amplitude.
    """
    periodic = False
    for i in range(LANES):
        w = lo + i
        nv = 0.0
        nw = 0.0
        if dist.force_noise[r, w] > 0.0 or dist.torque_noise[r, w] > 0.0:
            nv = dist.force_noise[r, w] * hash_uniform(seed[w], np.uint64(2 * r + 1), np.uint64(k))
            nw = dist.torque_noise[r, w] * hash_uniform(seed[w], np.uint64(2 * r + 2), np.uint64(k))
        # The same expression as a zero-amplitude sinusoid: d + A·0 + n.
        scr[DV1 + i] = dist.force[r, w] + dist.force_amplitude[r, w] * 0.0 + nv
        scr[DW1 + i] = dist.torque[r, w] + dist.torque_amplitude[r, w] * 0.0 + nw
        scr[NOISE_V + i] = nv
        scr[NOISE_W + i] = nw
        if dist.force_amplitude[r, w] != 0.0 or dist.torque_amplitude[r, w] != 0.0:
            periodic = True
    if not periodic:
        for i in range(LANES):
            scr[DVM + i] = scr[DV1 + i]
            scr[DWM + i] = scr[DW1 + i]
            scr[DV4 + i] = scr[DV1 + i]
            scr[DW4 + i] = scr[DW1 + i]
    return periodic


@njit(cache=True, error_model="numpy", _nrt=False)
def periodic_disturbances(scr: np.ndarray, r: int, lo: int, tj: float, h: float,
                          dist: Disturbance) -> None:  # fmt: skip
    """d_v, d_ω at t_j, t_j + h/2 and t_j + h for a step of length h (sinusoid + noise).

    d(t) = d_0 + a sin(2π f t) + n_k (``docs/model.md`` §5.1), with the noise n_k held in
    ``NOISE_V``, ``NOISE_W``, into ``DV1``/``DW1`` (t_j), ``DVM``/``DWM`` (t_j + h/2) and
    ``DV4``/``DW4`` (t_j + h): the times of the RK4 stages. A world whose two amplitudes
    are zero gets its constant part (its sine is not evaluated).

    Parameters
    ----------
    scr : ndarray
        The block's scratch vector (see :func:`load_robot`), its noise rows set by
        :func:`disturbances`.
    r : int
        The robot.
    lo : int
        The block's first world.
    tj : float
        Time at the start of the physics step, s.
    h : float
        The physics step, s.
    dist : Disturbance
        The disturbance parameters (see :func:`disturbances`); read.
    """
    for i in range(LANES):
        w = lo + i
        periodic = dist.force_amplitude[r, w] != 0.0 or dist.torque_amplitude[r, w] != 0.0
        f = dist.frequency[r, w]
        sa = math.sin(2.0 * math.pi * f * tj) if periodic else 0.0
        sm = math.sin(2.0 * math.pi * f * (tj + 0.5 * h)) if periodic else 0.0
        se = math.sin(2.0 * math.pi * f * (tj + h)) if periodic else 0.0
        fa = dist.force_amplitude[r, w]
        ta = dist.torque_amplitude[r, w]
        scr[DV1 + i] = dist.force[r, w] + fa * sa + scr[NOISE_V + i]
        scr[DW1 + i] = dist.torque[r, w] + ta * sa + scr[NOISE_W + i]
        scr[DVM + i] = dist.force[r, w] + fa * sm + scr[NOISE_V + i]
        scr[DWM + i] = dist.torque[r, w] + ta * sm + scr[NOISE_W + i]
        scr[DV4 + i] = dist.force[r, w] + fa * se + scr[NOISE_V + i]
        scr[DW4 + i] = dist.torque[r, w] + ta * se + scr[NOISE_W + i]

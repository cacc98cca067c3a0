"""Issue 6's plant and information extensions, as the kernel sees them.

Layouts of the packed arrays (one row per world unless said) and the small compiled
helpers the kernel calls once per control period. Every feature is off by default and
then costs the kernel a zero-length loop or one flag test per control period:

- ``xp`` (W, NXP) floats and ``xi`` (W, NXI) ints: friction model, tyre wear, sensing
  noise and communication parameters (``XP_*`` and ``XI_*`` below);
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

import numpy as np
from numba import njit

# Friction models (xi[XI_FMODEL]).
COULOMB_VISCOUS, STRIBECK, LUGRE = 0, 1, 2
FRICTION_MODELS = {"coulomb_viscous": COULOMB_VISCOUS, "stribeck": STRIBECK, "lugre": LUGRE}

# Float parameters per world.
XP_SRATIO, XP_VS, XP_SIGMA0, XP_SIGMA1 = 0, 1, 2, 3
XP_WEAR_MU, XP_WEAR_C, XP_WEAR_FLOOR = 4, 5, 6
XP_SN_POS, XP_SN_TH, XP_SN_V, XP_SN_W = 7, 8, 9, 10
XP_LOSS = 11
NXP = 12
XP_DEFAULT = np.array([1.0, 0.1, 1e4, 100.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0])

# Integer parameters per world.
XI_FMODEL, XI_WEAR, XI_SENSE, XI_SENSE_SEED, XI_COMM, XI_DELAY, XI_PERIOD, XI_COMM_SEED = range(8)
NXI = 8
XI_DEFAULT = np.array([COULOMB_VISCOUS, 0, 0, 0, 0, 0, 1, 0], dtype=np.int64)

WET_NP = 8
WET_PAD = np.array([1.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0])  # empty rectangle
PAYLOAD_NP = 9
PAYLOAD_PAD = np.array([-2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # robot −2: nobody

# Per-robot friction state handed to the plant (rx[r]): (mu scale, c scale, z_right, z_left).
RX_MU, RX_C, RX_ZR, RX_ZL = 0, 1, 2, 3
NRX = 4


@njit(cache=True)
def wet_factors(wet: np.ndarray, t: float, out: np.ndarray) -> None:
    """Rectangles and current (μ, c) scales of the wet patches at time t (into ``out``).

    The scale goes linearly from 1 at t_start to its full value at t_end, then stays.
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
def apply_payload(
    events: np.ndarray, fired: np.ndarray, r: int, t: float, x: float, y: float,
    mass: np.ndarray, inertia: np.ndarray,
) -> None:  # fmt: skip
    """Fire robot r's due payload events at control instant t (pose x, y): m += Δm, J += ΔJ."""
    for e in range(events.shape[0]):
        who = int(events[e, 0])
        if fired[e, r] or not (who == -1 or who == r):
            continue
        if events[e, 1] == 0.0:
            due = t >= events[e, 2] - 1e-9
        else:
            due = events[e, 3] <= x < events[e, 4] and events[e, 5] <= y < events[e, 6]
        if due:
            fired[e, r] = True
            mass[r] += events[e, 7]
            inertia[r] += events[e, 8]


@njit(cache=True)
def gauss(u1: float, u2: float) -> float:
    """Standard normal from two uniforms in [−1, 1) (Box–Muller)."""
    a = 1.0 - 0.5 * (u1 + 1.0)  # (0, 1]
    return math.sqrt(-2.0 * math.log(a)) * math.cos(math.pi * (u2 + 1.0))

"""One robot of the paper's closed loop as an ODE, for the general-purpose integrators.

The leader of the paper scenario: reference moving along the lemniscate at v_d,
backstepping kinematic law, proposed ASMC (its integrals and adaptive gains as
continuous states), wheel-torque saturation, and the plant of DESIGN.md §1 with the
per-wheel zone lookup and bump slope — the same functions the embedded kernel uses.

The control law is evaluated continuously (no 10 ms sample-and-hold): that is the
form ``solve_ivp`` and python-control integrate. The right-hand side is compiled with
numba, so the measured cost is the integrator's own overhead plus one compiled call
per evaluation — a lower bound on what a plain-Python right-hand side would cost, so
the speed-up of the embedded engine quoted against it is conservative.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from platoonlab.control.asmc import switch
from platoonlab.control.kinematic import kinematic_control, posture_error
from platoonlab.engine.batch import PathTable
from platoonlab.engine.plant_point import deriv as _deriv
from platoonlab.platoon.query import path_point
from platoonlab.scenario.compile import CompiledScenario

N_STATES = 13  # x, y, θ, v, ω, ∫e_v, ∫e_ω, K_v0, K_v1, K_ω2, K_ω0, K_ω1, K_v2


@njit(cache=True)
def leader_rhs(
    t: float,
    X: np.ndarray,
    p: np.ndarray,
    rob: np.ndarray,
    kin: np.ndarray,
    env: np.ndarray,
    zones: np.ndarray,
    surf0: np.ndarray,
    bumps: np.ndarray,
    px: np.ndarray,
    py: np.ndarray,
    pth: np.ndarray,
    pk: np.ndarray,
    ds: float,
    length: float,
    turn: float,
    start: float,
) -> np.ndarray:
    """dX/dt of the leader's continuous closed loop (see the module docstring)."""
    x, y, th, v, om, iv, iw = X[0], X[1], X[2], X[3], X[4], X[5], X[6]
    k1, k2, k3, vd = kin[0], kin[1], kin[2], kin[3]
    xr, yr, thr, kap = path_point(
        start + vd * t, PathTable(px, py, pth, pk, ds, length, True, turn, 0, px[:1]), False
    )
    e1, e2, e3 = posture_error(x, y, th, xr, yr, thr)
    vc, wc = kinematic_control(e1, e2, e3, vd, vd * kap, k1, k2, k3)
    ev = v - vc
    ew = om - wc
    sv = ev + p[0] * iv
    sw = ew + p[1] * iw
    xi_v = math.sqrt(ev * ev + iv * iv)
    xi_w = math.sqrt(ew * ew + iw * iw)
    rho_v = X[7] + X[8] * xi_v + X[9] * xi_w
    rho_w = X[10] + X[11] * xi_w + X[12] * xi_v
    F = -p[2] * sv - rho_v * switch(sv, p[4], p[12])
    T = -p[3] * sw - rho_w * switch(sw, p[5], p[12])
    m, J, Rw, L, tmax = rob[0], rob[1], rob[2], rob[3], rob[4]
    tq_r = min(tmax, max(-tmax, 0.5 * Rw * (F + T / L)))
    tq_l = min(tmax, max(-tmax, 0.5 * Rw * (F - T / L)))
    force = (tq_r + tq_l) / Rw
    torque = (tq_r - tq_l) * L / Rw
    dx, dy, dth, dv, dw = _deriv(
        th, v, om, x, y, force, torque, m, J, L, 0.5 * m * env[0], 0.0, 0.0, zones, surf0, bumps, env[1]
    )
    out = np.empty(N_STATES)
    out[0], out[1], out[2], out[3], out[4] = dx, dy, dth, dv, dw
    out[5] = ev
    out[6] = ew
    asv = abs(sv)
    asw = abs(sw)
    out[7] = asv - p[6] * X[7]
    out[8] = asv * xi_v - p[7] * X[8]
    out[9] = asw * xi_w - p[8] * X[9]
    out[10] = asw - p[9] * X[10]
    out[11] = asw * xi_w - p[10] * X[11]
    out[12] = asv * xi_v - p[11] * X[12]
    return out


@dataclass
class LeaderLoop:
    """The leader's closed loop bound to a compiled scenario's arrays."""

    world: CompiledScenario
    controller: str = "proposed"

    def __post_init__(self) -> None:
        w = self.world
        c = w.controller(self.controller)
        if c.kind != "proposed_asmc":
            raise ValueError("the ODE closed loop implements the proposed ASMC only")
        path = w.path
        turn = float(2 * np.pi * np.round((path.heading[-1] - path.heading[0]) / (2 * np.pi)))
        self.args = (
            c.params,
            w.robot_p[0],
            w.kin_p,
            w.env_p,
            w.zones,
            w.surface0,
            w.bumps,
            path.x,
            path.y,
            path.heading,
            path.curvature,
            path.ds,
            path.length,
            turn,
            float(w.s0[0]),
        )
        self.x0 = np.zeros(N_STATES)
        self.x0[:5] = w.state0[0]
        self.x0[7:13] = c.state0[2:8]

    def rhs(self, t: float, X: np.ndarray) -> np.ndarray:
        """dX/dt at (t, X)."""
        return leader_rhs(t, X, *self.args)

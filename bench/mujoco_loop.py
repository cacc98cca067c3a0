"""A minimal MuJoCo loop of the paper's platoon, for when the MuJoCo engine is absent.

Labelled "mujoco (minimal loop)" in the benchmark. Each robot is a chassis on a free
joint with two hinged wheels driven by torque motors and two frictionless casters;
MuJoCo steps at 1 ms (RK4, as the embedded engine) and Python runs the same control
as the embedded kernel every 10 ms: reference of Algorithm 1 (interpolated, from the
predecessor's target), backstepping kinematic law and the proposed ASMC law (the
project's compiled functions, called from Python). The ground is one flat surface:
the friction quadrants and bumps of the paper arena are not modelled, which only
makes this loop cheaper than the real engine.
"""

from __future__ import annotations

import math

import numpy as np

from platoonlab.control.kinematic import kinematic_control, posture_error
from platoonlab.engine.batch import PathTable
from platoonlab.platoon.query import path_point
from platoonlab.scenario.compile import CompiledScenario


def _mjcf(world: CompiledScenario) -> str:
    bodies = []
    actuators = []
    for i, rob in enumerate(world.robots):
        x, y, th = world.state0[i, :3]
        R, L = rob.wheel_radius, rob.half_track
        m_wheel = 0.1
        m_body = rob.mass - 2 * m_wheel
        j_body = rob.inertia - 2 * m_wheel * L * L  # yaw inertia J of the model, wheels included
        qw, qz = math.cos(th / 2), math.sin(th / 2)
        bodies.append(f"""
    <body name="r{i}" pos="{x} {y} {R}" quat="{qw} 0 0 {qz}">
      <freejoint/>
      <inertial pos="0 0 0" mass="{m_body}" diaginertia="{j_body / 2} {j_body / 2} {j_body}"/>
      <geom type="box" size="0.12 0.1 0.02" pos="0 0 0.03" contype="0" conaffinity="0"/>
      <geom type="sphere" size="{R / 2}" pos="-0.1 0 {-R / 2}" mass="0.01" condim="1"
            priority="1" friction="0 0 0"/>
      <geom type="sphere" size="{R / 2}" pos="0.1 0 {-R / 2}" mass="0.01" condim="1"
            priority="1" friction="0 0 0"/>
      <body name="r{i}_wr" pos="0 {-L} 0">
        <joint name="r{i}_jr" type="hinge" axis="0 1 0"/>
        <geom type="sphere" size="{R}" mass="{m_wheel}"/>
      </body>
      <body name="r{i}_wl" pos="0 {L} 0">
        <joint name="r{i}_jl" type="hinge" axis="0 1 0"/>
        <geom type="sphere" size="{R}" mass="{m_wheel}"/>
      </body>
    </body>""")
        lim = rob.torque_limit
        actuators.append(
            f'<motor joint="r{i}_jr" ctrlrange="{-lim} {lim}"/>'
            f'<motor joint="r{i}_jl" ctrlrange="{-lim} {lim}"/>'
        )
    return f"""
<mujoco model="platoon">
  <option timestep="{world.scenario.timing.dt}" integrator="RK4"/>
  <default><geom friction="1 0.005 0.0001"/></default>
  <worldbody>
    <geom type="plane" size="30 30 0.1"/>{"".join(bodies)}
  </worldbody>
  <actuator>{"".join(actuators)}</actuator>
</mujoco>"""


class MinimalMujocoPlatoon:
    """The paper platoon in MuJoCo with Python control at the control period."""

    def __init__(self, world: CompiledScenario, controller: str = "proposed") -> None:
        import mujoco

        self.mj = mujoco
        self.world = world
        self.model = mujoco.MjModel.from_xml_string(_mjcf(world))
        self.data = mujoco.MjData(self.model)
        self.ctrl = world.controller(controller)
        tm = world.scenario.timing
        self.n_sub = tm.substeps
        self.Tc = tm.control_period
        path = world.path
        self.turn = float(2 * np.pi * np.round((path.heading[-1] - path.heading[0]) / (2 * np.pi)))
        R = world.n_robots
        free = [mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, f"r{i}") for i in range(R)]
        jnt = [int(self.model.body_jntadr[b]) for b in free]
        self.qadr = [int(self.model.jnt_qposadr[j]) for j in jnt]
        self.vadr = [int(self.model.jnt_dofadr[j]) for j in jnt]
        self.z = np.tile(self.ctrl.state0, (R, 1))
        self.inp = np.zeros(8)
        self.out = np.zeros(6)
        self.vc_prev = np.zeros(R)
        self.wc_prev = np.zeros(R)
        self.k = 0

    def run(self, duration: float) -> float:
        """Simulate ``duration`` more seconds; return the leader's RMS position error (m)."""
        mj, m, d, w = self.mj, self.model, self.data, self.world
        path = w.path
        # No projection here (window 0): the reach table is not read.
        table = PathTable(
            path.x,
            path.y,
            path.heading,
            path.curvature,
            path.ds,
            path.length,
            True,
            self.turn,
            0,
            np.zeros(1),
        )
        k1, k2, k3, vd = w.kin_p
        gap, start = w.plat_p[0], w.plat_p[1]
        R = w.n_robots
        law, p = self.ctrl.law, self.ctrl.params
        n_ctrl = int(round(duration / self.Tc))
        se = 0.0
        for k in range(self.k, self.k + n_ctrl):
            t = k * self.Tc
            for r in range(R):
                qp = d.qpos[self.qadr[r] : self.qadr[r] + 7]
                qv = d.qvel[self.vadr[r] : self.vadr[r] + 6]
                x, y = qp[0], qp[1]
                qw, qx, qy, qz = qp[3], qp[4], qp[5], qp[6]
                th = math.atan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
                v = qv[0] * math.cos(th) + qv[1] * math.sin(th)
                om = qv[5]
                sr = (start + vd * t - r * gap) % path.length
                xr, yr, thr, kap = path_point(sr, table, False)
                if r == 0:
                    se += (xr - x) ** 2 + (yr - y) ** 2
                e1, e2, e3 = posture_error(x, y, th, xr, yr, thr)
                vc, wc = kinematic_control(e1, e2, e3, vd, vd * kap, k1, k2, k3)
                inp = self.inp
                inp[0], inp[1], inp[2], inp[3], inp[4], inp[5] = v - vc, om - wc, v, om, vc, wc
                inp[6] = (vc - self.vc_prev[r]) / self.Tc if k > 0 else 0.0
                inp[7] = (wc - self.wc_prev[r]) / self.Tc if k > 0 else 0.0
                self.vc_prev[r], self.wc_prev[r] = vc, wc
                law(p, self.z[r], inp, self.Tc, self.out)
                rob = w.robots[r]
                F, T = self.out[0], self.out[1]
                d.ctrl[2 * r] = 0.5 * rob.wheel_radius * (F + T / rob.half_track)
                d.ctrl[2 * r + 1] = 0.5 * rob.wheel_radius * (F - T / rob.half_track)
            mj.mj_step(m, d, nstep=self.n_sub)
        self.k += n_ctrl
        return math.sqrt(se / max(n_ctrl, 1))

"""The DART engine: the scenario on DART's rigid-contact physics, the controllers in the loop.

DART (the Dynamic Animation and Robotics Toolkit, through ``dartpy``) is modern Gazebo's
default physics engine. The world comes from :func:`platoonlab.engine.dart_model.dart_world`.
As on MuJoCo, DART supplies only the plant (docs/model.md §10.6): :class:`DartWorld`
implements the plant protocol of :class:`platoonlab.engine.contact_loop.Physics`, and the
period loop shared with MuJoCo (:func:`platoonlab.engine.contact_loop.run_periods`) reads
the pose and velocities of every robot from DART into a one-world batch at each control
instant t_k = k·T_c, runs the embedded engine's compiled control step on it
(:mod:`platoonlab.engine.control_step`), and the wheel joints hold the saturated wheel
torques while DART advances T_c in steps of ``timing.dt``.

Friction: Coulomb friction is the contacts' (a traction limit μN per wheel, μ the tile's);
the viscous term of docs/model.md §3.1 is the joint damping ``c·R²`` of each wheel, c from
the zone under the wheel, updated at each control instant. Beyond the 31 channels of
:data:`platoonlab.engine.layout.CHANNELS`, the result's ``extra`` holds the contact
diagnostics of :data:`platoonlab.engine.contact.EXTRA`.
"""

from __future__ import annotations

import numpy as np

from platoonlab.control.base import DynamicController
from platoonlab.engine.contact_loop import Physics, Reading, refuse_unsupported, run_periods
from platoonlab.engine.dart_model import dart_world
from platoonlab.engine.result import RunResult
from platoonlab.scenario.compile import CompiledScenario

_SETTLE_STEPS = 100


class DartWorld(Physics):
    """A scenario's DART world and its robots.

    Parameters
    ----------
    world : CompiledScenario
        The scenario.
    cone : {"pyramid", "round"} or None
        The friction cone (:func:`platoonlab.engine.dart_model.dart_world`); None: the
        scenario's ``contact.cone``.
    settle : bool
        Let the robots settle on their contacts (wheels and planar motion held) before
        t = 0, so that a run starts at rest on the road.

    Attributes
    ----------
    world : CompiledScenario
        The scenario.
    sim : dartpy.simulation.World
        The DART world (time step ``timing.dt``).
    robots : list of RobotBody
        The robots' skeletons and handles, in scenario order.
    """

    def __init__(self, world: CompiledScenario, *, cone: str | None = None, settle: bool = True) -> None:
        self.world = world
        self.sim, self.robots = dart_world(world, cone)
        if settle:
            self.settle()

    def settle(self, steps: int = _SETTLE_STEPS) -> None:
        """Step with wheels and planar motion held until the contacts carry the weight.

        The x, y and yaw velocities and the wheel speeds are zeroed after every step;
        afterwards x and y are put back to the initial pose, all velocities zeroed and
        the time reset to 0.

        Parameters
        ----------
        steps : int
            DART steps of ``timing.dt`` to take (default 100: 0.1 s at 1 ms).
        """
        for rb in self.robots:
            for j in rb.wheels:
                j.setForce(0, 0.0)
        for _ in range(steps):
            self.sim.step(False)
            for rb in self.robots:
                v = rb.chassis.getLinearVelocity()
                w = rb.chassis.getAngularVelocity()
                v[0] = v[1] = 0.0
                w[2] = 0.0
                rb.root.setLinearVelocity(v)
                rb.root.setAngularVelocity(w)
                for j in rb.wheels:
                    j.setVelocity(0, 0.0)
        for r, rb in enumerate(self.robots):
            q = rb.root.getPositions()
            q[3], q[4] = (float(v) for v in self.world.state0[r, :2])
            rb.root.setPositions(q)
            rb.skeleton.setVelocities(np.zeros(rb.skeleton.getNumDofs()))
        self.sim.setTime(0.0)

    def pose(self, r: int) -> tuple[float, float, float, float, float, float, float, float]:
        """(x, y, yaw, v, ω, lateral velocity, pitch, z) of robot r.

        Parameters
        ----------
        r : int
            Robot index (0: the leader).

        Returns
        -------
        tuple of float
            As :meth:`platoonlab.engine.dart_model.RobotBody.pose`.
        """
        return self.robots[r].pose()

    def step(self, n: int) -> None:
        """Advance n DART steps with the joint forces and external forces held.

        Parameters
        ----------
        n : int
            Steps of ``timing.dt``.
        """
        sim = self.sim
        for _ in range(n):
            sim.step(False)

    # The plant protocol (platoonlab.engine.contact_loop.Physics, whose docstrings these
    # inherit) on DART: the wheel joints' forces and damping coefficients, an external
    # force at the chassis' centre of mass and a torque (world frame), the chassis'
    # inertia, World.step; no fault of its own (a non-finite state diverges in the step).

    def read(self, r: int) -> Reading:
        rb = self.robots[r]
        return (*rb.pose(), rb.wheels[0].getVelocity(0), rb.wheels[1].getVelocity(0))

    def set_wheel_torques(self, r: int, tau_r: float, tau_l: float) -> None:
        wheels = self.robots[r].wheels
        wheels[0].setForce(0, float(tau_r))
        wheels[1].setForce(0, float(tau_l))

    def set_wheel_damping(self, r: int, side: int, damping: float) -> None:
        self.robots[r].wheels[side].setDampingCoefficient(0, float(damping))

    def push(self, r: int, fx: float, fy: float, tz: float) -> None:
        chassis = self.robots[r].chassis
        chassis.setExtForce(np.array([fx, fy, 0.0]), chassis.getLocalCOM(), False, True)
        chassis.setExtTorque(np.array([0.0, 0.0, tz]), False)

    def add_payload(self, r: int, dm: float, dj: float) -> None:
        rb = self.robots[r]
        rb.chassis_mass += float(dm)
        rb.chassis_izz += float(dj)
        inertia = rb.chassis.getInertia()
        mom = inertia.getMoment()
        mom[2, 2] = rb.chassis_izz
        inertia.setMass(rb.chassis_mass)
        inertia.setMoment(mom)
        rb.chassis.setInertia(inertia)

    def advance(self, n: int) -> None:
        self.step(n)

    def fault(self) -> str | None:
        return None


def run(world: CompiledScenario, controller: DynamicController | str, *, log: bool = True) -> RunResult:
    """Run one scenario with one controller on DART, with the shared control step.

    The period loop is :func:`platoonlab.engine.contact_loop.run_periods`, on a
    :class:`DartWorld`.

    Parameters
    ----------
    world : CompiledScenario
        The scenario.
    controller : DynamicController or str
        The dynamic controller, or the name of one of the scenario's controllers.
    log : bool
        Kept for the engine interface; the DART engine always records the time series.
        The friction cone and the wheels' μ come from the scenario's ``[contact]`` table
        (docs/model.md §10.6, §10.7).

    Raises
    ------
    ScenarioError
        For a scenario feature the DART engine does not model, naming the field.
    SimulationDiverged
        When a robot's state becomes non-finite, exceeds ``limits.max_speed`` or
        ``limits.max_yaw_rate``, or strays more than ``limits.max_tracking_error`` from
        its reference; its ``result`` holds the samples before the divergence.
    """
    refuse_unsupported(world, "dart", "DART")
    return run_periods(world, controller, DartWorld, "dart")

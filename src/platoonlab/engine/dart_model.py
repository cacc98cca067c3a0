"""A scenario built as a DART world: box-tile floor, cylinder bumps, differential-drive robots.

The world is always built from a :class:`~platoonlab.scenario.compile.CompiledScenario`, with
the floor tiles and the robots' mass layout the MuJoCo model uses too
(:mod:`platoonlab.engine.contact_model`), so the DART engine sees the same arena and robots
as the other two (docs/model.md §10.6).

Floor
    One static skeleton ``ground`` whose body carries a box per tile of
    :func:`platoonlab.engine.contact_model.floor_tiles` (top face at z = 0) and a solid cylinder per
    speed bump (its top ``height`` above the road), each shape with the friction coefficient
    of its surface.

Friction (choice)
    DART combines the friction coefficients of two touching shapes by their minimum, as
    Gazebo does: the wheels get :data:`WHEEL_MU`, larger than any zone's μ, so a wheel–tile
    contact grips at the tile's μ; the caster and the front stop get 0 (frictionless).
    Contacts are detected by ODE's collider (DART's default, FCL, gives wrong
    cylinder–box contacts: yaw drift, false slip), and solved as a boxed LCP whose friction
    cone is a four-sided pyramid with the first edge along world x (``cone = "pyramid"``,
    the default) or the round Coulomb cone of DART's FBF friction solver (``"round"``).

Contact (``[contact]``, docs/model.md §10.7)
    ``contact.cone`` picks the cone; ``contact.wheel_mu`` is the wheels' friction
    coefficient instead of :data:`WHEEL_MU`, which DART combines with the ground's by the
    minimum. dartpy 6.20 does not expose DART's contact constraint (its error reduction,
    force mixing, error allowance and max error-reduction velocity are static members of
    the C++ ``ContactConstraint`` only), so ``stiffness``, ``damping``, ``min_depth`` and
    ``max_velocity`` are refused when set and left out when they come from a profile.

Robots
    Each a skeleton from its preset (total mass m, yaw inertia J about the axle centre,
    wheel radius R, half track L, torque limit): a chassis on a free joint, its frame at
    the axle centre, whose centre of mass sits behind the axle so that the frictionless
    rear caster carries :data:`platoonlab.engine.contact_model.CASTER_LOAD` of the weight; a
    frictionless front stop sphere a few millimetres above the road; two cylinder wheels
    (width :data:`WHEEL_WIDTH`) on revolute joints about the body y axis, torque driven.
    The gear motor's reflected inertia (the MJCF hinge ``armature``) is added to each
    wheel's spin inertia. Viscous wheel friction is the joint damping ``c·R²`` (docs/model.md
    §3.1), set by the engine at each control instant. Robots do not collide with each
    other (as in the other engines): every pair of robot bodies is black-listed.
"""

from __future__ import annotations

import math

import dartpy as dart
import numpy as np

from platoonlab.engine.contact_model import (
    CASTER_ARM,
    CASTER_RADIUS,
    COM_HEIGHT,
    STOP_CLEARANCE,
    TILE_THICKNESS,
    WHEEL_ARMATURE,
    arena_gravity,
    chassis_layout,
    floor_tiles,
    surface_mu,
    wheel_mass,
)
from platoonlab.errors import ScenarioError
from platoonlab.scenario.compile import CompiledScenario
from platoonlab.scenario.contact import engine_contact

#: Friction coefficient of the wheels' surface (the contact takes the smaller of the two).
WHEEL_MU = 100.0
#: Width of each cylinder wheel (m): TurtleBot3's wheel.
WHEEL_WIDTH = 0.018
#: Friction cones the engine offers.
CONES = ("pyramid", "round")


def _iso(translation: tuple[float, float, float], rotation: np.ndarray | None = None) -> dart.math.Isometry3:
    tf = dart.math.Isometry3()
    tf.set_identity()
    if rotation is not None:
        tf.set_rotation(rotation)
    tf.set_translation(np.asarray(translation, dtype=float))
    return tf


def _rot_z_to(ax: float, ay: float, az: float) -> np.ndarray:
    """Rotation taking the local z axis onto the unit vector (ax, ay, az)."""
    z = np.array([ax, ay, az], dtype=float)
    z /= np.linalg.norm(z)
    helper = np.array([0.0, 0.0, 1.0]) if abs(z[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.column_stack([x, y, z])


def _shape(
    body: dart.dynamics.BodyNode, shape: dart.dynamics.Shape, name: str, mu: float, tf: dart.math.Isometry3
) -> dart.dynamics.ShapeNode:
    sn = body.createShapeNode(shape, name)
    sn.createCollisionAspect()
    sn.createDynamicsAspect()
    sn.createVisualAspect()
    sn.getDynamicsAspect().setFrictionCoeff(mu)
    sn.setRelativeTransform(tf)
    return sn


def ground(world: CompiledScenario) -> dart.dynamics.Skeleton:
    """The static ground skeleton: one box per floor tile, one cylinder per bump.

    Parameters
    ----------
    world : CompiledScenario
        The scenario (zones, bumps, path and robots in the engines' layout).

    Returns
    -------
    dartpy.dynamics.Skeleton
        Named ``ground``, not mobile; shapes ``tile_*`` and ``bump_<k>``.
    """
    sk = dart.dynamics.Skeleton("ground")
    _, body = sk.createWeldJointAndBodyNodePair()
    body.setName("ground")
    half = TILE_THICKNESS / 2
    for t in floor_tiles(world):
        box = dart.dynamics.BoxShape(np.array([t.xmax - t.xmin, t.ymax - t.ymin, TILE_THICKNESS]))
        _shape(body, box, t.name, t.mu, _iso(((t.xmin + t.xmax) / 2, (t.ymin + t.ymax) / 2, -half)))
    for k, b in enumerate(world.bumps):
        cx, cy, ax, ay, rad, h, hl = (float(v) for v in b)
        cyl = dart.dynamics.CylinderShape(rad, 2.0 * hl)
        tf = _iso((cx, cy, h - rad), _rot_z_to(ax, ay, 0.0))
        _shape(body, cyl, f"bump_{k}", surface_mu(world, cx, cy), tf)
    sk.setMobile(False)
    return sk


class RobotBody:
    """One robot's skeleton and the handles the engine reads and drives.

    Parameters
    ----------
    world : CompiledScenario
        The scenario.
    r : int
        Robot index (0: the leader).
    wheel_mu : float
        Friction coefficient of the wheels' surface (default :data:`WHEEL_MU`: the ground's
        μ governs).

    Attributes
    ----------
    skeleton : dartpy.dynamics.Skeleton
        Named after the robot.
    root : dartpy.dynamics.FreeJoint
        The chassis' free joint.
    chassis : dartpy.dynamics.BodyNode
        The chassis body, its frame at the axle centre.
    wheels : tuple of dartpy.dynamics.RevoluteJoint
        Right and left wheel joints (axis body y; a positive torque drives forward).
    chassis_mass, chassis_izz : float
        The chassis body's own mass (kg) and yaw inertia about its centre of mass (kg·m²),
        which payload events change.

    Raises
    ------
    ScenarioError
        When the preset's yaw inertia J is too small for the modelled wheels.
    """

    def __init__(self, world: CompiledScenario, r: int, wheel_mu: float = WHEEL_MU) -> None:
        p = world.robots[r]
        name = world.names[r]
        R, L = p.wheel_radius, p.half_track
        mw = wheel_mass(p.mass)
        iw_spin = 0.5 * mw * R * R + WHEEL_ARMATURE
        iw_across = mw * (3 * R * R + WHEEL_WIDTH**2) / 12
        mc, xc, izz, ixy = chassis_layout(world, r, mw, iw_across)
        sk = dart.dynamics.Skeleton(name)
        root, chassis = sk.createFreeJointAndBodyNodePair()
        chassis.setName(f"{name}_chassis")
        com = np.array([xc, 0.0, COM_HEIGHT])
        chassis.setInertia(dart.dynamics.Inertia(mc, com, np.diag([ixy, ixy, izz])))
        zc = -R + CASTER_RADIUS
        _shape(
            chassis,
            dart.dynamics.SphereShape(CASTER_RADIUS),
            f"{name}_caster",
            0.0,
            _iso((-CASTER_ARM, 0.0, zc)),
        )
        _shape(
            chassis,
            dart.dynamics.SphereShape(CASTER_RADIUS),
            f"{name}_stop",
            0.0,
            _iso((CASTER_ARM, 0.0, zc + STOP_CLEARANCE)),
        )
        spin_y = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # local z -> body y
        wheels = []
        for side, sgn in (("r", -1.0), ("l", 1.0)):
            props = dart.dynamics.RevoluteJointProperties()
            props.mName = f"{name}_hinge_{side}"
            props.mAxis = np.array([0.0, 1.0, 0.0])
            props.mT_ParentBodyToJoint = _iso((0.0, sgn * L, 0.0))
            joint, wheel = chassis.createRevoluteJointAndBodyNodePair(props)
            wheel.setName(f"{name}_wheel_{side}")
            wheel.setInertia(dart.dynamics.Inertia(mw, np.zeros(3), np.diag([iw_across, iw_spin, iw_across])))
            _shape(
                wheel,
                dart.dynamics.CylinderShape(R, WHEEL_WIDTH),
                f"{name}_wheel_{side}",
                wheel_mu,
                _iso((0.0, 0.0, 0.0), spin_y),
            )
            joint.setForceLowerLimit(0, -p.torque_limit)
            joint.setForceUpperLimit(0, p.torque_limit)
            wheels.append(joint)
        x, y, th = (float(v) for v in world.state0[r, :3])
        root.setPositions(np.array([0.0, 0.0, th, x, y, R]))
        self.skeleton, self.root, self.chassis = sk, root, chassis
        self.wheels = (wheels[0], wheels[1])
        self.chassis_mass, self.chassis_izz = mc, izz

    def pose(self) -> tuple[float, float, float, float, float, float, float, float]:
        """(x, y, yaw, v, ω, lateral velocity, pitch, z) of the robot (world yaw rate ω).

        Returns
        -------
        tuple of float
            Position x, y of the axle centre (m); yaw (rad, in (−π, π]); forward speed
            v and lateral velocity (m/s): the world velocity of the axle centre along and
            across the heading; yaw rate ω about world z (rad/s); pitch (rad, positive
            nose down); z, the height of the axle centre above z = 0 (m).
        """
        tf = self.chassis.getWorldTransform()
        p = tf.translation()
        rot = tf.rotation()
        yaw = math.atan2(rot[1, 0], rot[0, 0])
        pitch = math.asin(max(-1.0, min(1.0, -rot[2, 0])))
        vel = self.chassis.getLinearVelocity()
        wz = self.chassis.getAngularVelocity()[2]
        c, s = math.cos(yaw), math.sin(yaw)
        vx, vy = vel[0], vel[1]
        return p[0], p[1], yaw, c * vx + s * vy, wz, -s * vx + c * vy, pitch, p[2]


def dart_world(
    world: CompiledScenario, cone: str | None = None
) -> tuple[dart.simulation.World, list[RobotBody]]:
    """The DART world of a scenario and its robots (see the module docstring).

    Parameters
    ----------
    world : CompiledScenario
        The scenario; its ``[contact]`` table gives the wheels' μ and the cone.
    cone : {"pyramid", "round"} or None
        Friction cone: DART's boxed LCP (Dantzig) with a four-sided pyramid whose first
        edge is along world x, or the round Coulomb cone of its FBF friction solver;
        None: ``contact.cone`` of the scenario (``pyramid`` without one).

    Returns
    -------
    (dartpy.simulation.World, list of RobotBody)
        The world (time step ``timing.dt``, gravity ``arena.gravity`` tilted by an
        arena-wide slope (:func:`~platoonlab.engine.contact_model.arena_gravity`), ODE collision
        detection, sleeping off) and the robots in scenario order.

    Raises
    ------
    ScenarioError
        For an unknown ``cone``, a robot whose yaw inertia is too small for its wheels, or
        a ``[contact]`` field set that DART cannot honour.
    """
    cp = engine_contact(world.scenario.contact, "dart")
    cone = cp.cone if cone is None else cone
    if cone not in CONES:
        raise ScenarioError(f"engine dart: friction cone {cone!r} unknown, accepted: {', '.join(CONES)}")
    dw = dart.simulation.World(f"platoonlab-{world.scenario.name}")
    dw.setTimeStep(world.scenario.timing.dt)
    dw.setGravity(np.array(arena_gravity(world)))
    dw.setCollisionDetector(dart.simulation.CollisionDetectorType.ODE)
    opts = dw.getDeactivationOptions()
    opts.mEnabled = False
    dw.setDeactivationOptions(opts)
    solver = dw.getConstraintSolver()
    if cone == "round":
        solver.setBoxedLcpSolver(dart.constraint.FbfFrictionSolver())
    dw.addSkeleton(ground(world))
    wheel_mu = WHEEL_MU if cp.wheel_mu is None else cp.wheel_mu
    robots = [RobotBody(world, r, wheel_mu) for r in range(world.n_robots)]
    for rb in robots:
        dw.addSkeleton(rb.skeleton)
    if len(robots) > 1:
        filt = dart.collision.BodyNodeCollisionFilter()
        bodies = [[rb.skeleton.getBodyNode(i) for i in range(rb.skeleton.getNumBodyNodes())] for rb in robots]
        for i, bi in enumerate(bodies):
            for bj in bodies[i + 1 :]:
                for a in bi:
                    for b in bj:
                        filt.addBodyNodePairToBlackList(a, b)
        solver.getCollisionOption().collisionFilter = filt
    return dw, robots

"""MJCF generated from a scenario: box-tile floor, cylinder bumps, differential-drive robots.

The model is always built from a :class:`~platoonlab.scenario.compile.CompiledScenario`
(never kept by hand beside it), so the MuJoCo engine sees the same arena and robots as
the embedded engine (docs/model.md §10.5).

Floor
    Only box tiles, top face at z = 0, no plane under them: one tile per friction zone
    (when zones do not overlap; an overlapped zone is cut into the strips it owns, the
    first zone winning as in :func:`platoonlab.model.terrain.zone_index`), and strips of
    the default surface covering the rest of the arena's bounding box plus a margin.
    Tiles have ``priority = 1`` (robots 0), so the tile's friction is the one MuJoCo uses
    for a wheel–tile contact (without priority it takes the larger of the two).
    An arena-wide slope leaves the floor flat and tilts ``<option gravity>`` instead
    (:func:`~platoonlab.engine.contact_model.arena_gravity`, docs/model.md §10.5).

Friction (choice)
    Wheels are spheres of the wheel radius with ``condim = 3`` on an elliptic cone: the
    sliding friction of the contact is the tile's μ in every tangent direction, torsional
    and rolling terms tiny. MuJoCo's contact friction is isotropic per geom pair unless a
    ``<pair>`` gives two tangential coefficients, and those act along the contact frame
    chosen by the collider, which for sphere–box contacts is not tied to the wheel's
    heading (only a few colliders, e.g. capsule–plane, align it). So the lateral
    friction equals the longitudinal one, the tile's μ: ``arena.lateral_mu`` is honoured
    exactly where it equals the tile's μ (in the paper: every quadrant except Q3, where
    lateral friction is 0.13 instead of 0.1). :func:`lateral_mu_mismatch` lists the
    zones where it is not.

Robots
    Each from its preset (total mass m, yaw inertia J about the axle centre, wheel
    radius R, half track L, torque limit): a chassis body with a free joint, its frame
    at the axle centre, whose centre of mass sits slightly behind the axle so that a
    frictionless rear caster carries
    :data:`~platoonlab.engine.contact_model.CASTER_LOAD` of the weight and keeps the
    chassis level; a frictionless front stop sphere a few millimetres above the road
    limits forward pitch; two wheel bodies on hinges driven by torque ``<motor>``
    actuators (gear 1, ``ctrlrange`` ± torque limit). Viscous wheel friction is the
    hinge damping ``c·R²`` (the ground force is then ``c·ωR``, docs/model.md §3.1), set per
    control instant by the engine from the zone under each wheel.

Contact (``[contact]``, docs/model.md §10.7)
    ``wheel_mu`` lowers each tile's and bump's friction to min(μ, wheel_mu) (only wheels
    touch them with friction: the caster's priority 2 keeps it frictionless); ``stiffness``
    and ``damping`` become the tiles' ``solref`` in MuJoCo's direct form ``"-kp -kd"``
    (tiles have the priority, so theirs is the wheel contacts' solref; the other, when one
    is None, is that of MuJoCo's default solref 0.02 1, :data:`DEFAULT_KP`, :data:`DEFAULT_KD`).
    ``min_depth`` and ``max_velocity`` have no MuJoCo analog.
"""

from __future__ import annotations

import math
from xml.sax.saxutils import quoteattr

from platoonlab.engine.contact_model import (
    CASTER_ARM,
    CASTER_LOAD,
    CASTER_RADIUS,
    COM_HEIGHT,
    MARGIN,
    STOP_CLEARANCE,
    TILE_THICKNESS,
    WHEEL_ARMATURE,
    WHEEL_MASS,
    Tile,
    arena_bounds,
    arena_gravity,
    chassis_layout,
    floor_tiles,
    surface_mu,
    wheel_mass,
)
from platoonlab.scenario.compile import CompiledScenario
from platoonlab.scenario.contact import ContactParams, engine_contact

#: MuJoCo's default solref (timeconst 0.02 s, damping ratio 1) in the direct form: the same
#: reference acceleration (checked on mjData.efc_KBIP).
DEFAULT_KP, DEFAULT_KD = 2500.0, 100.0

#: With the model geometry of engine/contact_model.py, re-exported for the code that imports it here.
__all__ = [
    "CASTER_ARM",
    "CASTER_LOAD",
    "CASTER_RADIUS",
    "COM_HEIGHT",
    "MARGIN",
    "STOP_CLEARANCE",
    "TILE_THICKNESS",
    "WHEEL_ARMATURE",
    "WHEEL_MASS",
    "Tile",
    "arena_bounds",
    "build_mjcf",
    "floor_tiles",
    "lateral_mu_mismatch",
]

_COLORS = (
    "0.85 0.25 0.2 1",
    "0.2 0.45 0.85 1",
    "0.25 0.7 0.3 1",
    "0.9 0.65 0.1 1",
    "0.6 0.3 0.75 1",
    "0.1 0.7 0.7 1",
)


def _f(v: float) -> str:
    return f"{v:.9g}"


def lateral_mu_mismatch(world: CompiledScenario) -> list[str]:
    """Surfaces whose μ differs from ``arena.lateral_mu`` (lateral = longitudinal here).

    Parameters
    ----------
    world : CompiledScenario
        The scenario (zones, bumps, path and robots in the engines' layout).

    Returns
    -------
    list of str
        Names of those zones, in zone order, then ``"default"`` if the default surface
        is one; empty when the MuJoCo model honours ``lateral_mu`` everywhere.
    """
    lat = world.scenario.arena.lateral_mu
    out = [n for n, z in zip(world.zone_names, world.zones, strict=True) if abs(z[4] - lat) > 1e-12]
    if abs(world.surface0[0] - lat) > 1e-12:
        out.append("default")
    return out


def _yaw_quat(th: float) -> str:
    return f"{_f(math.cos(th / 2))} 0 0 {_f(math.sin(th / 2))}"


def _robot(world: CompiledScenario, r: int) -> str:
    p = world.robots[r]
    name = world.names[r]
    R, L = p.wheel_radius, p.half_track
    mw = wheel_mass(p.mass)
    iw_spin = 0.4 * mw * R * R
    mc, xc, izz, ixy = chassis_layout(world, r, mw, iw_spin)
    x, y, th = world.state0[r, :3]
    col = _COLORS[r % len(_COLORS)]
    zc = -R + CASTER_RADIUS
    wheels = []
    for side, sgn in (("r", -1.0), ("l", 1.0)):
        wheels.append(f"""
      <body name="{name}_wheel_{side}" pos="0 {_f(sgn * L)} 0">
        <joint name="{name}_hinge_{side}" type="hinge" axis="0 1 0" damping="0"
               armature="{_f(WHEEL_ARMATURE)}"/>
        <inertial pos="0 0 0" mass="{_f(mw)}" diaginertia="{_f(iw_spin)} {_f(iw_spin)} {_f(iw_spin)}"/>
        <geom name="{name}_wheel_{side}" type="sphere" size="{_f(R)}" class="wheel"/>
        <geom type="cylinder" size="{_f(R)} {_f(0.3 * R)}" euler="90 0 0" class="visual"
              rgba="0.1 0.1 0.1 1"/>
        <geom type="box" size="{_f(0.7 * R)} {_f(0.31 * R)} {_f(0.12 * R)}" class="visual"
              rgba="0.8 0.8 0.8 1"/>
      </body>""")
    return f"""
    <body name="{name}" pos="{_f(x)} {_f(y)} {_f(R)}" quat="{_yaw_quat(th)}">
      <freejoint name="{name}_root"/>
      <inertial pos="{_f(xc)} 0 {_f(COM_HEIGHT)}" mass="{_f(mc)}"
                diaginertia="{_f(ixy)} {_f(ixy)} {_f(izz)}"/>
      <geom type="box" size="{_f(CASTER_ARM * 0.9)} {_f(L * 0.7)} 0.03" pos="0 0 0.035"
            class="visual" rgba="{col}"/>
      <geom type="box" size="0.02 {_f(L * 0.3)} 0.01" pos="{_f(CASTER_ARM * 0.8)} 0 0.07"
            class="visual" rgba="1 1 1 1"/>
      <geom name="{name}_caster" type="sphere" size="{_f(CASTER_RADIUS)}"
            pos="{_f(-CASTER_ARM)} 0 {_f(zc)}" class="caster"/>
      <geom name="{name}_stop" type="sphere" size="{_f(CASTER_RADIUS)}"
            pos="{_f(CASTER_ARM)} 0 {_f(zc + STOP_CLEARANCE)}" class="caster"/>{"".join(wheels)}
    </body>"""


def _solref(cp: ContactParams) -> str:
    """The ground class' ``solref`` attribute for ``[contact]`` stiffness and damping, or ""."""
    if cp.stiffness is None and cp.damping is None:
        return ""
    kp = DEFAULT_KP if cp.stiffness is None else cp.stiffness
    kd = DEFAULT_KD if cp.damping is None else cp.damping
    return f' solref="{_f(-kp)} {_f(-kd)}"'


def build_mjcf(world: CompiledScenario) -> str:
    """The MJCF XML of a scenario (see the module docstring for the modelling choices).

    Names: tiles ``tile_*``, bumps ``bump_<k>`` (k from 0), robots by their scenario
    names with ``<robot>_root`` (free joint), ``<robot>_hinge_r``/``_l`` and motors
    ``<robot>_motor_r``/``_l``.

    Parameters
    ----------
    world : CompiledScenario
        The scenario (zones, bumps, path and robots in the engines' layout).

    Raises
    ------
    ScenarioError
        When a robot's yaw inertia J is too small for the modelled wheels, or the
        ``[contact]`` table sets a field MuJoCo has no analog of.
    """
    tm = world.scenario.timing
    cp = engine_contact(world.scenario.contact, "mujoco")
    wm = math.inf if cp.wheel_mu is None else cp.wheel_mu
    tiles = floor_tiles(world)
    x0, x1, y0, y1 = arena_bounds(world)
    lo = min(float(world.surface0[0]), *(t.mu for t in tiles))
    hi = max(float(world.surface0[0]), *(t.mu for t in tiles))
    geoms = []
    half = TILE_THICKNESS / 2
    for t in tiles:
        shade = 0.55 + 0.35 * ((t.mu - lo) / (hi - lo) if hi > lo else 0.5)
        rgba = f"{_f(shade * 0.8)} {_f(shade * 0.75)} {_f(shade * 0.6)} 1"
        geoms.append(
            f'    <geom name={quoteattr(t.name)} type="box" class="ground"'
            f' pos="{_f((t.xmin + t.xmax) / 2)} {_f((t.ymin + t.ymax) / 2)} {_f(-half)}"'
            f' size="{_f((t.xmax - t.xmin) / 2)} {_f((t.ymax - t.ymin) / 2)} {_f(half)}"'
            f' friction="{_f(min(t.mu, wm))} 0.0001 0.00001" rgba="{rgba}"/>'
        )
    for k, b in enumerate(world.bumps):
        cx, cy, ax, ay, rad, h, hl = (float(v) for v in b)
        mu = min(surface_mu(world, cx, cy), wm)
        geoms.append(
            f'    <geom name="bump_{k}" type="cylinder" class="ground"'
            f' pos="{_f(cx)} {_f(cy)} {_f(h - rad)}" size="{_f(rad)} {_f(hl)}"'
            f' zaxis="{_f(ax)} {_f(ay)} 0" friction="{_f(mu)} 0.0001 0.00001"'
            f' rgba="0.95 0.8 0.1 1"/>'
        )
    robots = "".join(_robot(world, r) for r in range(world.n_robots))
    motors = []
    for r, name in enumerate(world.names):
        tmax = world.robots[r].torque_limit
        for side in ("r", "l"):
            motors.append(
                f'    <motor name="{name}_motor_{side}" joint="{name}_hinge_{side}" gear="1"'
                f' ctrllimited="true" ctrlrange="{_f(-tmax)} {_f(tmax)}"/>'
            )
    extent = max(x1 - x0, y1 - y0)
    grav = " ".join(_f(v) for v in arena_gravity(world))
    return f"""<mujoco model={quoteattr("platoonlab-" + world.scenario.name)}>
  <compiler angle="degree" autolimits="true"/>
  <option timestep="{_f(tm.dt)}" gravity="{grav}" integrator="implicitfast"
          cone="elliptic" impratio="10"/>
  <size memory="32M"/>
  <statistic extent="{_f(extent)}" center="{_f((x0 + x1) / 2)} {_f((y0 + y1) / 2)} 0"/>
  <visual>
    <global offwidth="1920" offheight="1080"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.6 0.6 0.6"/>
    <map zfar="{_f(4 * extent)}"/>
  </visual>
  <default>
    <default class="ground">
      <geom contype="1" conaffinity="2" condim="3" priority="1"{_solref(cp)}/>
    </default>
    <default class="wheel">
      <geom contype="2" conaffinity="1" condim="3" priority="0" friction="1 0.0001 0.00001"
            rgba="0.1 0.1 0.1 0.0"/>
    </default>
    <default class="caster">
      <geom contype="2" conaffinity="1" condim="1" priority="2" friction="0 0 0"
            rgba="0.6 0.6 0.6 1"/>
    </default>
    <default class="visual">
      <geom contype="0" conaffinity="0" mass="0" group="1"/>
    </default>
  </default>
  <worldbody>
    <light pos="0 0 {_f(extent)}" dir="0 0 -1" directional="true" diffuse="0.5 0.5 0.5"/>
{chr(10).join(geoms)}{robots}
  </worldbody>
  <actuator>
{chr(10).join(motors)}
  </actuator>
</mujoco>
"""

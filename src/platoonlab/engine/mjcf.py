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
    frictionless rear caster carries :data:`CASTER_LOAD` of the weight and keeps the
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
from dataclasses import dataclass
from xml.sax.saxutils import quoteattr

import numpy as np

from platoonlab.errors import ScenarioError
from platoonlab.model.terrain import SURF_MU, ZONE_MU
from platoonlab.scenario.compile import CompiledScenario
from platoonlab.scenario.contact import ContactParams, engine_contact

#: Fraction of the robot's weight carried by the rear caster.
CASTER_LOAD = 0.05
#: Distance of the rear caster and the front stop from the axle (m).
CASTER_ARM = 0.12
#: Caster and stop sphere radius (m), front stop clearance above the road (m).
CASTER_RADIUS = 0.012
STOP_CLEARANCE = 0.003
#: Mass of each wheel (kg), included in the preset's total mass.
WHEEL_MASS = 0.05
#: Reflected rotor inertia of each wheel's gear motor (kg·m²), hinge ``armature``.
WHEEL_ARMATURE = 1e-4
#: Height of the chassis centre of mass above the axle (m).
COM_HEIGHT = 0.005
#: Tile thickness (m) and margin of default surface around everything (m).
TILE_THICKNESS = 0.1
MARGIN = 3.0
#: MuJoCo's default solref (timeconst 0.02 s, damping ratio 1) in the direct form: the same
#: reference acceleration (checked on mjData.efc_KBIP).
DEFAULT_KP, DEFAULT_KD = 2500.0, 100.0

_COLORS = ("0.85 0.25 0.2 1", "0.2 0.45 0.85 1", "0.25 0.7 0.3 1", "0.9 0.65 0.1 1",
           "0.6 0.3 0.75 1", "0.1 0.7 0.7 1")  # fmt: skip


@dataclass(frozen=True)
class Tile:
    """A floor tile: rectangle, friction and the zone it belongs to (-1: default).

    Attributes
    ----------
    name : str
        MJCF geom name: ``tile_<zone>`` for a whole zone, ``tile_<zone or default>_<n>``
        for the n-th strip of one.
    xmin, xmax, ymin, ymax : float
        The tile's rectangle in the world frame (m).
    mu : float
        Coulomb friction coefficient of the tile's surface (sliding friction of its
        contacts, docs/model.md §3.3).
    zone : int
        Index of the zone in ``world.zones``; -1 for the default surface.
    """

    name: str
    xmin: float
    xmax: float
    ymin: float
    ymax: float
    mu: float
    zone: int


def _f(v: float) -> str:
    return f"{v:.9g}"


def arena_bounds(world: CompiledScenario, margin: float = MARGIN) -> tuple[float, float, float, float]:
    """Bounding box (xmin, xmax, ymin, ymax) of zones, path and bumps, plus ``margin``.

    A bump counts as the square of half-side (half length + radius) about its centre.

    Parameters
    ----------
    world : CompiledScenario
        The scenario (zones, bumps, path and robots in the engines' layout).
    margin : float
        Added on every side (m); default :data:`MARGIN`.

    Returns
    -------
    (float, float, float, float)
        ``(xmin, xmax, ymin, ymax)`` in m.
    """
    xs = [world.path.x.min(), world.path.x.max()]
    ys = [world.path.y.min(), world.path.y.max()]
    for z in world.zones:
        xs += [z[0], z[1]]
        ys += [z[2], z[3]]
    for b in world.bumps:
        reach = b[6] + b[4]
        xs += [b[0] - reach, b[0] + reach]
        ys += [b[1] - reach, b[1] + reach]
    return min(xs) - margin, max(xs) + margin, min(ys) - margin, max(ys) + margin


def floor_tiles(world: CompiledScenario, margin: float = MARGIN) -> list[Tile]:
    """Non-overlapping tiles covering the arena: one per zone, default strips around them.

    The arena is cut on the zones' edges into a grid; each cell belongs to the first
    zone containing it (or the default surface). A zone that owns all cells of its
    rectangle becomes one tile; default cells (and cells of overlapped zones) are merged
    into horizontal strips.

    Parameters
    ----------
    world : CompiledScenario
        The scenario (zones, bumps, path and robots in the engines' layout).
    margin : float
        Margin of default surface around :func:`arena_bounds` (m).
    """
    x0, x1, y0, y1 = arena_bounds(world, margin)
    zones = world.zones
    xb = sorted({x0, x1, *[float(v) for z in zones for v in z[:2]]})
    yb = sorted({y0, y1, *[float(v) for z in zones for v in z[2:4]]})
    xb = [v for v in xb if x0 <= v <= x1]
    yb = [v for v in yb if y0 <= v <= y1]
    owner = np.full((len(yb) - 1, len(xb) - 1), -1, dtype=int)
    for j in range(len(yb) - 1):
        for i in range(len(xb) - 1):
            cx, cy = 0.5 * (xb[i] + xb[i + 1]), 0.5 * (yb[j] + yb[j + 1])
            for k, z in enumerate(zones):
                if z[0] <= cx < z[1] and z[2] <= cy < z[3]:
                    owner[j, i] = k
                    break
    tiles: list[Tile] = []
    whole = set()
    for k, z in enumerate(zones):
        ii = [i for i in range(len(xb) - 1) if z[0] <= 0.5 * (xb[i] + xb[i + 1]) < z[1]]
        jj = [j for j in range(len(yb) - 1) if z[2] <= 0.5 * (yb[j] + yb[j + 1]) < z[3]]
        if ii and jj and (owner[np.ix_(jj, ii)] == k).all():
            whole.add(k)
            tiles.append(Tile(f"tile_{world.zone_names[k]}", max(z[0], x0), min(z[1], x1),
                              max(z[2], y0), min(z[3], y1), float(z[4]), k))  # fmt: skip
    n_strip: dict[int, int] = {}
    for j in range(len(yb) - 1):
        i = 0
        while i < len(xb) - 1:
            k = owner[j, i]
            if k in whole:
                i += 1
                continue
            i2 = i
            while i2 + 1 < len(xb) - 1 and owner[j, i2 + 1] == k:
                i2 += 1
            n = n_strip.get(k, 0)
            n_strip[k] = n + 1
            label = "default" if k < 0 else world.zone_names[k]
            mu = float(world.surface0[SURF_MU]) if k < 0 else float(zones[k, ZONE_MU])
            tiles.append(Tile(f"tile_{label}_{n}", xb[i], xb[i2 + 1], yb[j], yb[j + 1], mu, k))
            i = i2 + 1
    return tiles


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


def _surface_mu(world: CompiledScenario, x: float, y: float) -> float:
    for z in world.zones:
        if z[0] <= x < z[1] and z[2] <= y < z[3]:
            return float(z[4])
    return float(world.surface0[0])


def _yaw_quat(th: float) -> str:
    return f"{_f(math.cos(th / 2))} 0 0 {_f(math.sin(th / 2))}"


def _robot(world: CompiledScenario, r: int) -> str:
    p = world.robots[r]
    name = world.names[r]
    m, J, R, L = p.mass, p.inertia, p.wheel_radius, p.half_track
    mw = min(WHEEL_MASS, 0.05 * m)
    mc = m - 2 * mw
    # Whole-robot COM at -CASTER_LOAD·arm (moments about the axle: caster carries the rest).
    xc = -CASTER_LOAD * CASTER_ARM * m / mc
    iw_spin = 0.4 * mw * R * R
    izz = J - 2 * (mw * L * L + iw_spin) - mc * xc * xc
    if izz <= 0:
        raise ScenarioError(
            f"platoon.robot.inertia: J = {J:g} kg·m² of {name} is too small for wheels of"
            f" {mw:g} kg at half track {L:g} m (needs J > {J - izz:.4g})"
        )
    ixy = 0.6 * izz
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
        mu = min(_surface_mu(world, cx, cy), wm)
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
    grav = world.scenario.arena.gravity
    return f"""<mujoco model={quoteattr("platoonlab-" + world.scenario.name)}>
  <compiler angle="degree" autolimits="true"/>
  <option timestep="{_f(tm.dt)}" gravity="0 0 {_f(-grav)}" integrator="implicitfast"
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

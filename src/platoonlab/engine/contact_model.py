"""What the contact engines' models share: floor tiles, bump friction, robot mass layout.

The MuJoCo model (:mod:`platoonlab.engine.mjcf`) and the DART world
(:mod:`platoonlab.engine.dart_model`) are built from the same geometry and data, kept here
once (docs/model.md §10.5, §10.6): the caster, stop, wheel and tile dimensions; the floor
cut into non-overlapping box tiles, one per friction zone and strips of the default
surface (:func:`floor_tiles`); the μ of the surface under a bump (:func:`surface_mu`); the
gravity vector, tilted by an arena-wide slope (:func:`arena_gravity`); and the chassis mass
layout that puts :data:`CASTER_LOAD` of the weight on the rear caster
(:func:`chassis_layout`). Only the engine calls that turn them into a model stay in those
modules.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from platoonlab.errors import ScenarioError
from platoonlab.model.terrain import SURF_MU, ZONE_MU
from platoonlab.scenario.compile import CompiledScenario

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


@dataclass(frozen=True)
class Tile:
    """A floor tile: rectangle, friction and the zone it belongs to (-1: default).

    Attributes
    ----------
    name : str
        Geom (MuJoCo) and shape (DART) name: ``tile_<zone>`` for a whole zone,
        ``tile_<zone or default>_<n>``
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
            tiles.append(
                Tile(
                    f"tile_{world.zone_names[k]}",
                    max(z[0], x0),
                    min(z[1], x1),
                    max(z[2], y0),
                    min(z[3], y1),
                    float(z[4]),
                    k,
                )
            )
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


def slope_covers_arena(world: CompiledScenario) -> bool:
    """Whether the scenario has exactly one slope and its rectangle covers the whole floor.

    The floor is :func:`arena_bounds` (zones, path and bumps plus :data:`MARGIN`); each of
    its four corners must lie in the slope's oriented rectangle (docs/model.md §4.3).

    Parameters
    ----------
    world : CompiledScenario
        The scenario.
    """
    slopes = world.scenario.arena.slopes
    if len(slopes) != 1:
        return False
    sl = slopes[0]
    n = math.hypot(*sl.direction)
    ux, uy = sl.direction[0] / n, sl.direction[1] / n
    x0, x1, y0, y1 = arena_bounds(world)
    for x, y in ((x0, y0), (x0, y1), (x1, y0), (x1, y1)):
        dx, dy = x - sl.center[0], y - sl.center[1]
        if abs(dx * ux + dy * uy) > sl.length / 2 or abs(-dx * uy + dy * ux) > sl.width / 2:
            return False
    return True


def arena_gravity(world: CompiledScenario) -> tuple[float, float, float]:
    """The contact engines' gravity vector (m/s²), tilted by an arena-wide slope.

    Flat ground: (0, 0, −g). One slope of angle β rising along the unit u over the whole
    floor (:func:`slope_covers_arena`; the engines refuse any other slope): the floor
    stays the plane z = 0 and gravity tilts instead (docs/model.md §10.5),

        g = g (−sin β u_x, −sin β u_y, −cos β).

    Parameters
    ----------
    world : CompiledScenario
        The scenario (``arena.gravity``, ``arena.slopes``).
    """
    g = world.scenario.arena.gravity
    if not world.scenario.arena.slopes:
        return 0.0, 0.0, -g
    sl = world.scenario.arena.slopes[0]
    n = math.hypot(*sl.direction)
    b = math.radians(sl.angle_deg)
    sb = g * math.sin(b)
    return -sb * sl.direction[0] / n, -sb * sl.direction[1] / n, -g * math.cos(b)


def surface_mu(world: CompiledScenario, x: float, y: float) -> float:
    """Coulomb μ of the surface at (x, y): the first zone containing it, else the default.

    Parameters
    ----------
    world : CompiledScenario
        The scenario.
    x, y : float
        The point (m), e.g. a bump's centre.
    """
    for z in world.zones:
        if z[0] <= x < z[1] and z[2] <= y < z[3]:
            return float(z[4])
    return float(world.surface0[0])


def wheel_mass(mass: float) -> float:
    """Mass of each wheel (kg): :data:`WHEEL_MASS`, at most 5 % of the robot's total mass.

    Parameters
    ----------
    mass : float
        The robot's total mass m (kg).
    """
    return min(WHEEL_MASS, 0.05 * mass)


def chassis_layout(
    world: CompiledScenario, r: int, mw: float, wheel_izz: float
) -> tuple[float, float, float, float]:
    """The chassis body of robot r: mass, centre of mass, yaw and roll/pitch inertia.

    The chassis carries the preset's mass less the wheels'; its centre of mass sits
    ``CASTER_LOAD · CASTER_ARM · m / m_c`` behind the axle, so that the whole robot's is
    ``CASTER_LOAD · CASTER_ARM`` behind it and the rear caster carries :data:`CASTER_LOAD`
    of the weight (moments about the axle); its yaw inertia about its centre of mass is
    what is left of the preset's J about the axle centre once the wheels (point masses at
    ±L plus their own inertia about z) and the offset are taken out.

    Parameters
    ----------
    world : CompiledScenario
        The scenario.
    r : int
        Robot index (0: the leader).
    mw : float
        Mass of each wheel (kg, :func:`wheel_mass`).
    wheel_izz : float
        Each wheel's own inertia about the body z axis (kg·m²), as the engine models the
        wheel (a sphere on MuJoCo, a cylinder on DART).

    Returns
    -------
    (float, float, float, float)
        Chassis mass m_c (kg), centre-of-mass x in the body frame (m, negative: behind the
        axle), yaw inertia I_zz and roll/pitch inertia 0.6·I_zz (kg·m²).

    Raises
    ------
    ScenarioError
        When the preset's yaw inertia J is too small for the modelled wheels.
    """
    p = world.robots[r]
    m, J, L = p.mass, p.inertia, p.half_track
    mc = m - 2 * mw
    xc = -CASTER_LOAD * CASTER_ARM * m / mc
    izz = J - 2 * (mw * L * L + wheel_izz) - mc * xc * xc
    if izz <= 0:
        raise ScenarioError(
            f"platoon.robot.inertia: J = {J:g} kg·m² of {world.names[r]} is too small for wheels of"
            f" {mw:g} kg at half track {L:g} m (needs J > {J - izz:.4g})"
        )
    return mc, xc, izz, 0.6 * izz

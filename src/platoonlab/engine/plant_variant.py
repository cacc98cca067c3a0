"""The block plant compiled per block width, arena shape, math path and integrator.

:func:`variant` re-creates every helper of :mod:`platoonlab.engine.plant` and
:mod:`platoonlab.engine.scratch` with the constants of
:func:`~platoonlab.engine.scratch.layout` and the math functions of the path, in one shared
namespace, so that each variant's functions call each other.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import NamedTuple

from platoonlab.engine import plant, scratch, vecmath
from platoonlab.engine.batch import RK4
from platoonlab.engine.jit import inner, rebind
from platoonlab.engine.scratch import layout


class PlantVariant(NamedTuple):
    """The plant compiled for one block width, zone and bump count and math path.

    Attributes
    ----------
    lanes : int
        Worlds per block.
    nscratch : int
        Length of a block's scratch vector.
    load_world, load_robot, store_robot, disturbances, advance : callable
        The compiled :func:`load_world`, :func:`load_robot`, :func:`store_robot`,
        :func:`disturbances` and :func:`advance` of this variant.
    start_sharp, restore_if_slow : callable
        The compiled :func:`~platoonlab.engine.scratch.start_sharp` and
        :func:`~platoonlab.engine.scratch.restore_if_slow` (a period without tanh, undone
        where a wheel was not saturated).
    """

    lanes: int
    nscratch: int
    load_world: Callable[..., None]
    load_robot: Callable[..., None]
    store_robot: Callable[..., None]
    disturbances: Callable[..., bool]
    advance: Callable[..., None]
    start_sharp: Callable[..., bool]
    restore_if_slow: Callable[..., bool]


_HELPERS = (
    "load_world",
    "load_robot",
    "store_robot",
    "disturbances",
    "periodic_disturbances",
    "wheel_forces",
    "derivative",
    "stage",
    "_rk4_lanes",
    "_euler_lanes",
    "step",
    "advance",
    "copy_state",
    "start_sharp",
    "restore_if_slow",
)
_INLINE = ("wheel_forces", "derivative", "stage", "_rk4_lanes", "_euler_lanes")
# Inlined in numba's IR, these are no compiled functions of their own (each would be
# optimised and code-generated for itself, then again inside every caller that links it
# in): advance, called once by the plant period; copy_state, called with literal row
# offsets that would compile it once per pair.
_IR_INLINE = ("advance", "copy_state")


@functools.cache
def variant(
    lanes: int, scalar: bool, n_zones: int = 0, n_bumps: int = 0, integrator: int = RK4
) -> PlantVariant:
    """The plant for blocks of ``lanes`` worlds with ``n_zones`` zones and ``n_bumps`` bumps.

    One source: every helper is re-created with the constants of :func:`layout` and the
    math functions of the path, under a distinct name (:func:`~platoonlab.engine.jit.rebind`)
    so that numba's disk cache keeps the variants apart and fresh.

    Parameters
    ----------
    lanes : int
        Worlds per block (a one-world batch runs blocks of one world instead of padding).
    scalar : bool
        Use libm (``math.sin`` …) instead of the vectorizable libmvec functions; forced
        when :data:`~platoonlab.engine.vecmath.SCALAR` is set or ``lanes`` is not a multiple
        of the vector width.
    n_zones, n_bumps : int
        Zones and bumps per world of the batch (:func:`platoonlab.engine.scratch.counts`).
    integrator : int
        :data:`~platoonlab.engine.batch.RK4` or :data:`~platoonlab.engine.batch.EULER`
        (the batch's ``timing.integrator``); only its step is compiled.
    """
    scalar = scalar or vecmath.SCALAR or lanes % max(vecmath.WIDTH, 1) != 0
    method = "rk4" if integrator == RK4 else "euler"
    tag = f"{lanes}_{n_zones}_{n_bumps}_{'scalar' if scalar else 'vector'}_{method}"
    g = {**vars(scratch), **vars(plant)}
    g.update(layout(lanes, n_zones, n_bumps))
    vector = (vecmath.vsin, vecmath.vcos, vecmath.vtanh)
    g["SIN"], g["COS"], g["TANH"] = (vecmath.ssin, vecmath.scos, vecmath.stanh) if scalar else vector
    for name in _HELPERS:
        py = getattr(plant, name).py_func
        # One shared namespace, so that the helpers call each other's variants.
        fn = rebind(py, f"{name}_{tag}", namespace=g)
        opts = {"inline": "always"} if name in _IR_INLINE else {"forceinline": name in _INLINE}
        g[name] = inner(error_model="numpy", **opts)(fn)
    g["_LANES"] = g["_rk4_lanes" if integrator == RK4 else "_euler_lanes"]
    return PlantVariant(
        lanes,
        g["NSCRATCH"],
        g["load_world"],
        g["load_robot"],
        g["store_robot"],
        g["disturbances"],
        g["advance"],
        g["start_sharp"],
        g["restore_if_slow"],
    )

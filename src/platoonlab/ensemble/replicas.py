"""The replicas of an ensemble and the twins of the sensitivity probe (docs/model.md §12).

Every replica is the compiled scenario with a perturbed start, surface or noise seed;
nothing else changes, so the replicas of one controller run as one batch on the
embedded engine (same path, robots, timing and modes) and one after another on MuJoCo.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from platoonlab.model.terrain import SURF_C, SURF_MU, ZONE_C, ZONE_MU, zone_index
from platoonlab.scenario.compile import CompiledScenario
from platoonlab.scenario.ensemble import EnsembleConfig

#: Columns of the initial state moved by a start offset: x, y, θ (docs/model.md §2).
_X, _Y, _TH = 0, 1, 2


def ensemble_config(world: CompiledScenario, size: int | None = None) -> EnsembleConfig:
    """The scenario's ``[ensemble]`` table (defaults where it has none), ``size`` overriding.

    Parameters
    ----------
    world : CompiledScenario
        The scenario.
    size : int or None
        Replicas (``--ensemble N``); None: the table's own size.
    """
    cfg = world.scenario.ensemble or EnsembleConfig()
    return cfg if size is None else cfg.model_copy(update={"size": EnsembleConfig(size=size).size})


def _rng(seed: int, index: int) -> np.random.Generator:
    """Replica ``index``'s own stream: the same replica draws the same numbers in any batch."""
    return np.random.default_rng([int(seed), int(index)])


def shifted(
    world: CompiledScenario, offsets: np.ndarray, heading: np.ndarray | None = None
) -> CompiledScenario:
    """``world`` whose robots start displaced by ``offsets`` (m) and turned by ``heading`` (rad).

    Parameters
    ----------
    world : CompiledScenario
        The nominal world.
    offsets : ndarray, shape (R, 2)
        Displacement (dx, dy) of each robot's start.
    heading : ndarray, shape (R,), optional
        Change of each robot's initial heading.
    """
    state0 = world.state0.copy()
    state0[:, [_X, _Y]] += offsets
    if heading is not None:
        state0[:, _TH] += heading
    return dataclasses.replace(world, state0=state0)


def replica(world: CompiledScenario, cfg: EnsembleConfig, index: int) -> CompiledScenario:
    """Replica ``index`` of ``world`` (docs/model.md §12.2); replica 0 is ``world`` itself.

    Parameters
    ----------
    world : CompiledScenario
        The nominal world.
    cfg : EnsembleConfig
        What is perturbed, by how much, and the perturbations' seed.
    index : int
        The replica, 0 … size − 1.
    """
    if index == 0:
        return world
    rng = _rng(cfg.seed, index)
    R = world.n_robots
    phi = rng.uniform(0.0, 2.0 * np.pi, R)
    heading = rng.uniform(-cfg.heading_offset, cfg.heading_offset, R)
    jitter_zones = rng.uniform(-cfg.friction_jitter, cfg.friction_jitter, (world.zones.shape[0], 2))
    jitter_surface = rng.uniform(-cfg.friction_jitter, cfg.friction_jitter, 2)
    offsets = cfg.start_offset * np.column_stack([np.cos(phi), np.sin(phi)])
    out = shifted(world, offsets, heading)
    if cfg.friction_jitter > 0:
        zones = world.zones.copy()
        zones[:, [ZONE_MU, ZONE_C]] *= 1.0 + jitter_zones
        surface0 = world.surface0.copy()
        surface0[[SURF_MU, SURF_C]] *= 1.0 + jitter_surface
        out = dataclasses.replace(out, zones=zones, surface0=surface0)
    if cfg.noise_seeds:
        sc = world.scenario
        seed = (int(sc.seed) + index) % 2**63
        out = dataclasses.replace(out, scenario=sc.model_copy(update={"seed": seed}))
    return out


def replicas(world: CompiledScenario, cfg: EnsembleConfig) -> list[CompiledScenario]:
    """Replicas 0 … size − 1 of ``world``.

    Parameters
    ----------
    world : CompiledScenario
        The nominal world.
    cfg : EnsembleConfig
        The ensemble.
    """
    return [replica(world, cfg, i) for i in range(cfg.size)]


def _surface(world: CompiledScenario, x: float, y: float) -> int:
    """The zone index under (x, y), −1 for the default surface (docs/model.md §3.3)."""
    return int(zone_index(float(x), float(y), world.zones)) if world.zones.shape[0] else -1


def twins(world: CompiledScenario, delta: float, count: int) -> list[CompiledScenario]:
    """The sensitivity probe's twins: every robot's start moved sideways by ``delta`` (m).

    Twin j moves every robot by (j // 2 + 1)·``delta`` along the normal of its initial
    heading, to the left for even j and to the right for odd j, or, where that would put
    the robot on another surface, along the first of the other side, backwards and
    forwards that keeps it on its own. A robot that starts on a zone's edge (the paper's
    leader starts on the corner of Q1, Q4 and the arena's outer edge) thus stays on its
    surface, and a twin differs from the nominal run only by the closed loop's response to
    the shift, not by a surface the shift itself changed.

    Parameters
    ----------
    world : CompiledScenario
        The nominal world.
    delta : float
        The shift δ (m).
    count : int
        Number of twins.
    """
    out = []
    for j in range(count):
        size = (j // 2 + 1) * delta
        offsets = np.zeros((world.n_robots, 2))
        for r, (x, y, th) in enumerate(world.state0[:, [_X, _Y, _TH]]):
            left, ahead = np.array([-np.sin(th), np.cos(th)]), np.array([np.cos(th), np.sin(th)])
            sides = [left, -left] if j % 2 == 0 else [-left, left]
            here = _surface(world, x, y)
            for d in [*sides, -ahead, ahead]:
                if _surface(world, x + size * d[0], y + size * d[1]) == here:
                    offsets[r] = size * d
                    break
            else:
                offsets[r] = size * sides[0]
        out.append(shifted(world, offsets))
    return out

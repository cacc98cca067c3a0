"""Which robot of which world each lane of a plant block holds.

The block plant advances ``LANES`` independent robots at once, one per lane of its scratch
(:mod:`platoonlab.engine.scratch`). Within a control period every robot's plant is
independent of the others (docs/model.md §10.1), so a block may hold

- robot r of worlds lo … lo + LANES − 1 (``across`` = 0: a batch of worlds), or
- robots r … r + LANES − 1 of world lo (``across`` = 1: one long platoon, which then runs
  at the block rate instead of robot by robot).

Past the last robot, the lanes of a block across robots repeat it: they are loaded and
integrated (the vector loop has no holes) but never stored (:func:`is_stored`).
"""

from __future__ import annotations

from platoonlab.engine.jit import inner
from platoonlab.engine.vecmath import LANES


@inner(forceinline=True)
def lane(r: int, lo: int, i: int, across: int, n_robots: int) -> tuple[int, int]:
    """(robot, world) of lane i of the block that starts at robot r, world lo.

    Parameters
    ----------
    r, lo : int
        The block's first robot and first world.
    i : int
        The lane (0 … LANES − 1).
    across : int
        1 for a block across robots of one world, 0 for one across worlds.
    n_robots : int
        Robots per world (lanes past the last robot hold the last one).
    """
    if across:
        return min(r + i, n_robots - 1), lo
    return r, lo + i


@inner(forceinline=True)
def is_stored(r: int, i: int, across: int, n_robots: int) -> bool:
    """Whether lane i of a block starting at robot r holds a robot of its own (not a repeat).

    Parameters
    ----------
    r : int
        The block's first robot.
    i : int
        The lane.
    across : int
        1 for a block across robots, 0 for one across worlds (every lane is stored).
    n_robots : int
        Robots per world.
    """
    return across == 0 or r + i < n_robots


def block_width(n_worlds: int) -> int:
    """Worlds per block: :data:`LANES` for batches that fill a block, else one.

    Parameters
    ----------
    n_worlds : int
        Worlds in the batch (before padding).
    """
    return LANES if n_worlds >= LANES else 1


#: Robots per world from which a batch of fewer than LANES worlds runs its plant across
#: robots, LANES at a time: measured on one core (20 s runs, medians of 3), a world of 4
#: robots runs in 0.65 of its robot-by-robot time, 10 in 0.35, 16 in 0.27; 3 robots in
#: 0.92 and 2 in 1.21, so the paper's platoon of 3 keeps the robot-by-robot plant (and its
#: libm bits).
ACROSS_MIN_ROBOTS = 4


def robots_across(n_worlds: int, n_robots: int, extended: bool = False) -> bool:
    """Whether a batch runs each world as a block, its plant :data:`LANES` robots at a time.

    For batches too small to fill a block of worlds whose platoons are at least
    :data:`ACROSS_MIN_ROBOTS` long, and without plant extensions (whose point-wise plant
    runs world by world).

    Parameters
    ----------
    n_worlds, n_robots : int
        Worlds in the batch and robots per world.
    extended : bool
        Whether a world uses a plant extension.
    """
    return n_worlds < LANES and n_robots >= ACROSS_MIN_ROBOTS and not extended

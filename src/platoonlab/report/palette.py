"""One colour per controller in every figure; robots told apart by line style.

Every figure that draws a controller's data takes its colour from
:func:`controller_colour`, so ``standard`` is the same blue in the run report, a plugin
run, the sim-to-sim comparison and the bound check. Robots of one controller are told
apart by :func:`robot_style` (or by panel), engines by :func:`engine_colour`, never by
another hue. Only the standard library and matplotlib's colour names are used.
"""

from __future__ import annotations

import zlib
from collections.abc import Iterable

from matplotlib.colors import to_rgb

#: Fixed colours of the built-in controller labels (the paper's pair first).
FIXED: dict[str, str] = {
    "standard": "#1f77b4",  # blue
    "proposed": "#d62728",  # red
    "pid": "#2ca02c",  # green
    "constant": "#7f7f7f",  # grey
}
#: Colours a controller not in :data:`FIXED` (a plugin, a renamed law) is hashed onto:
#: hues far from the fixed blue, red, green and grey.
FALLBACK: tuple[str, ...] = (
    "#ff7f0e",
    "#9467bd",
    "#8c564b",
    "#e377c2",
    "#17becf",
    "#bcbd22",
    "#e6ab02",
    "#000000",
)
#: Line styles of the robots of one controller, leader first (they repeat after four).
ROBOT_STYLES: tuple[str | tuple[int, tuple[int, ...]], ...] = ("-", "--", ":", "-.", (0, (5, 1, 1, 1, 1, 1)))
#: How much of white is mixed into a controller's colour on each engine; a negative share
#: mixes in black instead: full on the embedded engine, light on MuJoCo, dark on DART.
ENGINE_LIGHTEN = {"embedded": 0.0, "mujoco": 0.5, "dart": -0.45}
#: The shade of each engine in words, for titles and captions.
ENGINE_SHADE = {"embedded": "full colour", "mujoco": "light", "dart": "dark"}


def _slot(name: str) -> int:
    """A stable index into :data:`FALLBACK` (CRC-32 of the name, the same in every process)."""
    return zlib.crc32(name.encode("utf-8")) % len(FALLBACK)


def controller_colour(name: str) -> tuple[float, float, float]:
    """The colour of a controller label, the same in every figure and run.

    Parameters
    ----------
    name : str
        Controller label (``standard``, ``proposed``, a plugin's label, ...). A label of
        :data:`FIXED` gets its colour; any other a :data:`FALLBACK` colour chosen by a
        hash of the label, stable across processes.

    Returns
    -------
    tuple of float
        RGB in [0, 1].
    """
    return to_rgb(FIXED.get(str(name), FALLBACK[_slot(str(name))]))


def colours(names: Iterable[str]) -> dict[str, tuple[float, float, float]]:
    """Controller label -> colour for the controllers of one figure, in order.

    Each label gets :func:`controller_colour`; only when two labels not in
    :data:`FIXED` hash onto the same colour in one figure does the later one take the
    next free :data:`FALLBACK` colour (so a run's figures, which list the same
    controllers, always agree).

    Parameters
    ----------
    names : iterable of str
        Controller labels (a dict gives its keys).

    Returns
    -------
    dict of str to tuple of float
        Label -> RGB in [0, 1].
    """
    out: dict[str, tuple[float, float, float]] = {}
    taken = set(FIXED.values())
    for name in names:
        name = str(name)
        if name in FIXED:
            out[name] = controller_colour(name)
            continue
        k = _slot(name)
        for j in range(len(FALLBACK)):
            if FALLBACK[(k + j) % len(FALLBACK)] not in taken:
                k = (k + j) % len(FALLBACK)
                break
        taken.add(FALLBACK[k])
        out[name] = to_rgb(FALLBACK[k])
    return out


def robot_style(i: int) -> str | tuple[int, tuple[int, ...]]:
    """The line style of robot i (0: the leader) in a figure that shows several robots.

    Parameters
    ----------
    i : int
        Robot index in the platoon; styles repeat after :data:`ROBOT_STYLES`.
    """
    return ROBOT_STYLES[i % len(ROBOT_STYLES)]


def engine_colour(name: str, engine: str) -> tuple[float, float, float]:
    """A controller's colour on an engine: full on the embedded one, light on MuJoCo, dark on DART.

    Parameters
    ----------
    name : str
        Controller label (:func:`controller_colour`).
    engine : str
        ``"embedded"``, ``"mujoco"`` or ``"dart"`` (:data:`ENGINE_LIGHTEN`; any other:
        full colour).

    Returns
    -------
    tuple of float
        RGB in [0, 1].
    """
    w = ENGINE_LIGHTEN.get(engine, 0.0)
    r, g, b = controller_colour(name)
    if w < 0:
        return (r * (1 + w), g * (1 + w), b * (1 + w))
    return (r + (1 - r) * w, g + (1 - g) * w, b + (1 - b) * w)


__all__ = [
    "ENGINE_LIGHTEN",
    "ENGINE_SHADE",
    "FALLBACK",
    "FIXED",
    "ROBOT_STYLES",
    "colours",
    "controller_colour",
    "engine_colour",
    "robot_style",
]

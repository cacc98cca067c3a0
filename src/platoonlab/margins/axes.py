"""The axes of a margin search: a scenario number by its dotted path, and its range.

An axis is written ``PATH[:LO:HI]`` (``platoon.robot.payload:0:1``,
``arena.zones.Q3.mu:0.05:0.6``): any number of the scenario by its dotted path
(:mod:`platoonlab.sweep.paths`), or one of the names of :data:`ALIASES`. The search
walks from the scenario's own value (the nominal) towards each end of the range that
lies beyond it (docs/model.md §13.1). Two axes are not plain paths:

- ``timing.control_period`` is snapped to a whole number of physics steps ``dt``, and
  the duration to a whole number of periods;
- ``start_offset`` moves every robot's start sideways (to its left, m), a number the
  scenario does not hold (nominal 0).
"""

from __future__ import annotations

import math
import typing
from dataclasses import dataclass
from typing import Any

from pydantic import BaseModel

from platoonlab.errors import ScenarioError
from platoonlab.sweep.paths import get_path

#: Short names for common axes -> dotted path.
ALIASES: dict[str, str] = {
    "payload": "platoon.robot.payload",
    "control_period": "timing.control_period",
    "speed": "platoon.speed",
    "force_noise": "disturbance.force_noise",
    "torque_noise": "disturbance.torque_noise",
    "force_amplitude": "disturbance.force_amplitude",
    "position_noise": "sensing.position",
    "delay": "actuation.delay",
    "sensing_rate": "sensing.rate",
}

#: The axis that is not a scenario number: a sideways start offset of every robot (m).
START_OFFSET = "start_offset"

#: Default ranges of axes whose nominal value is 0 (a range of [0, 4 × nominal] otherwise).
DEFAULT_RANGES: dict[str, tuple[float, float]] = {
    "platoon.robot.payload": (0.0, 1.0),
    START_OFFSET: (0.0, 2.0),
    "disturbance.force_noise": (0.0, 5.0),
    "disturbance.torque_noise": (0.0, 1.0),
    "disturbance.force_amplitude": (0.0, 5.0),
    "disturbance.torque_amplitude": (0.0, 1.0),
    "disturbance.force": (0.0, 5.0),
    "disturbance.torque": (0.0, 1.0),
    "sensing.position": (0.0, 0.2),
    "actuation.delay": (0.0, 5.0),
    "sensing.heading": (0.0, 0.2),
    "sensing.speed": (0.0, 0.5),
    "sensing.yaw_rate": (0.0, 0.5),
}

_PERIOD = "timing.control_period"


@dataclass(frozen=True)
class Axis:
    """One axis: the path it sets, its range and the scenario's own value on it.

    Attributes
    ----------
    path : str
        Dotted path into the scenario mapping, or :data:`START_OFFSET`.
    lo, hi : float
        The range searched (lo < hi); the nominal lies in [lo, hi].
    nominal : float
        The scenario's value.
    integer : bool
        True when the scenario holds an integer there (values are rounded).
    step : float
        The grid values snap to (``dt`` for the control period; 1 for an integer
        axis; 0: none).
    period : float
        For ``sensing.rate``: the control period T_c; a rate snaps to 1/(M T_c), the
        rates a hold of M whole periods gives (docs/model.md §5.5); 0 otherwise.
    """

    path: str
    lo: float
    hi: float
    nominal: float
    integer: bool = False
    step: float = 0.0
    period: float = 0.0

    @property
    def label(self) -> str:
        """The axis as tables name it (its dotted path)."""
        return self.path

    def directions(self) -> list[tuple[str, float]]:
        """``("up", hi)`` and ``("down", lo)`` for each end that lies beyond the nominal."""
        out = []
        if self.hi > self.nominal:
            out.append(("up", self.hi))
        if self.lo < self.nominal:
            out.append(("down", self.lo))
        return out

    def snap(self, value: float) -> float:
        """``value`` as the scenario can hold it (a whole number of steps, an integer).

        Parameters
        ----------
        value : float
            A point of the search.
        """
        if self.period > 0 and value > 0:
            hold = max(1, round(1.0 / (value * self.period)))
            return float(f"{1.0 / (hold * self.period):.12g}")
        if self.step > 0:
            value = max(self.step, round(value / self.step) * self.step)
            value = float(f"{value:.12g}")
        return float(round(value)) if self.integer else float(value)

    def overrides(self, value: float, data: dict[str, Any]) -> dict[str, Any]:
        """Dotted overrides that put the scenario at ``value`` on this axis.

        Parameters
        ----------
        value : float
            The (snapped) value.
        data : dict
            The nominal scenario mapping (for the duration of a period axis).
        """
        if self.path == START_OFFSET:
            return {}
        if self.path == _PERIOD:
            dur = data["timing"]["duration"]
            periods = max(1, math.floor(dur / value + 1e-9))
            return {_PERIOD: value, "timing.duration": float(f"{periods * value:.12g}")}
        return {self.path: int(value) if self.integer else value}


def _number(text: str, spec: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ScenarioError(f"--axis {spec}: {what} is not a number: {text!r}") from None
    if not math.isfinite(value):
        raise ScenarioError(f"--axis {spec}: {what} must be finite, got {text}")
    return value


def _optional_model(annotation: Any) -> type[BaseModel] | None:
    """The model class of a ``Model | None`` field (None for any other field)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in typing.get_args(annotation):
        if isinstance(arg, type) and issubclass(arg, BaseModel):
            return arg
    return None


def with_optional_tables(data: dict[str, Any], path: str) -> dict[str, Any]:
    """``data`` with the absent optional tables that ``path`` enters filled with their defaults.

    A scenario without sensing noise has ``sensing = None`` and one without actuator delay
    ``actuation = None``; an axis on ``sensing.position``, ``sensing.odometry.track_error``
    or ``actuation.delay`` then starts from the table's defaults (features off).

    Parameters
    ----------
    data : dict
        A scenario mapping (changed in place and returned).
    path : str
        The axis' dotted path.
    """
    from platoonlab.scenario.schema import Scenario

    node: Any = data
    model: type[BaseModel] | None = Scenario
    for part in path.split(".")[:-1]:
        if not isinstance(node, dict) or model is None or part not in model.model_fields:
            break
        sub = _optional_model(model.model_fields[part].annotation)
        if node.get(part) is None and sub is not None:
            try:
                node[part] = sub().model_dump(mode="json")
            except ValueError:
                break  # a table without defaults for every field: the path error says so
        node, model = node.get(part), sub
    return data


def parse_axis(spec: str, data: dict[str, Any]) -> Axis:
    """An :class:`Axis` from ``PATH[:LO:HI]`` against the scenario mapping ``data``.

    Parameters
    ----------
    spec : str
        The ``--axis`` text.
    data : dict
        The scenario's JSON mapping; missing optional tables the path enters are filled
        in (:func:`with_optional_tables`).

    Returns
    -------
    Axis
        The axis, its range the given one or the default (:data:`DEFAULT_RANGES`, else
        [0, 4 × nominal]).

    Raises
    ------
    ScenarioError
        One line naming the axis: unknown path, a value that is not a number, a range
        that does not hold the nominal, or no range for a nominal of 0.
    """
    parts = spec.split(":")
    if len(parts) not in (1, 3):
        raise ScenarioError(f"--axis {spec}: expected PATH or PATH:LO:HI, e.g. platoon.robot.payload:0:1")
    path = ALIASES.get(parts[0].strip(), parts[0].strip())
    if path == START_OFFSET:
        nominal, integer = 0.0, False
    else:
        with_optional_tables(data, path)
        value = get_path(data, path, label="--axis")
        if path == "sensing.rate" and value is None:
            value = 1.0 / float(data["timing"]["control_period"])  # measured every period
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ScenarioError(f"--axis {spec}: {path} holds {value!r}, not a number")
        nominal, integer = float(value), isinstance(value, int)
    if len(parts) == 3:
        lo, hi = _number(parts[1], spec, "LO"), _number(parts[2], spec, "HI")
    elif path in DEFAULT_RANGES:
        lo, hi = DEFAULT_RANGES[path]
    elif nominal > 0:
        lo, hi = 0.0, 4.0 * nominal
    else:
        raise ScenarioError(f"--axis {spec}: the scenario's value is {nominal:g}; give a range PATH:LO:HI")
    if not lo < hi:
        raise ScenarioError(f"--axis {spec}: LO must be below HI, got {lo:g} and {hi:g}")
    if not lo <= nominal <= hi:
        raise ScenarioError(
            f"--axis {spec}: the range [{lo:g}, {hi:g}] must hold the scenario's value {nominal:g}"
        )
    step = float(data["timing"]["dt"]) if path == _PERIOD else (1.0 if integer else 0.0)
    period = float(data["timing"]["control_period"]) if path == "sensing.rate" else 0.0
    return Axis(path, lo, hi, nominal, integer, step, period)

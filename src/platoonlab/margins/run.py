"""A margins study from the command line's terms: scenario, axis texts, controllers, settings."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from platoonlab.errors import ScenarioError
from platoonlab.margins.axes import ALIASES, Axis, parse_axis
from platoonlab.margins.judge import Judge, LawVariant
from platoonlab.margins.mechanism import Diagnosis, diagnose
from platoonlab.margins.search import FAILS_AT_NOMINAL, MARGIN
from platoonlab.margins.study import MarginStudy, check_range, fix_candidates, margin_map, run_margins
from platoonlab.margins.write import answer
from platoonlab.scenario.schema import Scenario


@dataclass
class Plan:
    """A finished margins study and what its folder needs.

    Attributes
    ----------
    study : MarginStudy
        The searches and their rows.
    diagnoses : list of (dict, Diagnosis or None)
        Each failing margin's row and the mechanism at its edge.
    meta : dict
        The settings ``margins.json`` records.
    map_labels : (str, str) or None
        The 2-D map's axes.
    answer : list of str
        The answer in sentences (:func:`platoonlab.margins.write.answer`).
    """

    study: MarginStudy
    diagnoses: list[tuple[dict[str, Any], Diagnosis | None]] = field(default_factory=list)
    meta: dict[str, Any] = field(default_factory=dict)
    map_labels: tuple[str, str] | None = None
    answer: list[str] = field(default_factory=list)


def laws_of(scenario: Scenario, controllers: list[str] | None, fixes: bool) -> list[LawVariant]:
    """The law variants searched: each chosen controller as given, then its fix candidates.

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    controllers : list of str or None
        Controller names (None: all of the scenario's).
    fixes : bool
        Add :func:`~platoonlab.margins.study.fix_candidates`.

    Raises
    ------
    ScenarioError
        For a controller the scenario lacks.
    """
    names = controllers or list(scenario.controllers)
    out = []
    for c in names:
        if c not in scenario.controllers:
            raise ScenarioError(
                f"--controller: {c!r} is not in this scenario; controllers: {', '.join(scenario.controllers)}"
            )
        out.append(LawVariant(c))
        if fixes:
            out += fix_candidates(scenario, c)
    return out


def _map_pair(spec: str, axes: list[Axis]) -> tuple[Axis, Axis]:
    names = [ALIASES.get(p.strip(), p.strip()) for p in spec.split(",")]
    by_path = {a.path: a for a in axes}
    if len(names) != 2 or names[0] == names[1] or any(n not in by_path for n in names):
        raise ScenarioError(
            f"--map: expected two different --axis paths as PATH,PATH; axes: {', '.join(by_path)}"
        )
    return by_path[names[0]], by_path[names[1]]


@dataclass
class Setup:
    """A checked margins study, ready to run: everything bad input can refuse is refused here.

    Attributes
    ----------
    scenario : Scenario
        The scenario.
    judge : Judge
        Runs and judges the points.
    axes : list of Axis
        The parsed axes.
    laws : list of LawVariant
        The law variants.
    pair : (Axis, Axis) or None
        The 2-D map's axes.
    settings : dict
        accuracy, resolution, points, replicas, map_points.
    """

    scenario: Scenario
    judge: Judge
    axes: list[Axis]
    laws: list[LawVariant]
    pair: tuple[Axis, Axis] | None
    settings: dict[str, Any]


def prepare(
    scenario: Scenario,
    base_dir: Path | None,
    axis_specs: list[str],
    controllers: list[str] | None = None,
    *,
    fixes: bool = True,
    accuracy: float = 0.5,
    resolution: float = 0.01,
    points: int = 8,
    replicas: int = 1,
    map_axes: str | None = None,
    map_points: int = 9,
) -> Setup:
    """Parse and check a margins study (docs/model.md §13); no run yet.

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    base_dir : Path or None
        Folder of its relative files.
    axis_specs : list of str
        ``PATH[:LO:HI]`` texts (``--axis``).
    controllers : list of str or None
        The controllers (None: all).
    fixes : bool
        Search the fix candidates too.
    accuracy : float
        Largest RMS position error of a passing run (m), > 0.
    resolution : float
        Bracket width as a fraction of each searched range, in (0, 1).
    points : int
        Points per round, 1 … 64.
    replicas : int
        Replicas per point, 1 … 64.
    map_axes : str or None
        ``PATH,PATH``: also map those two axes.
    map_points : int
        Map points per axis, 2 … 64.

    Raises
    ------
    ScenarioError
        One line naming the option or field at fault.
    """
    if not accuracy > 0:
        raise ScenarioError(f"--accuracy: must be > 0 (m), got {accuracy:g}")
    if not 0 < resolution < 1:
        raise ScenarioError(f"--resolution: must lie in (0, 1), a fraction of the range, got {resolution:g}")
    for name, v, lo in (
        ("--points", points, 1),
        ("--replicas", replicas, 1),
        ("--map-points", map_points, 2),
    ):
        if not lo <= v <= 64:
            raise ScenarioError(f"{name}: must be an integer in [{lo}, 64], got {v}")
    if not axis_specs:
        raise ScenarioError("--axis: give at least one axis, e.g. --axis platoon.robot.payload:0:1")
    data = scenario.model_dump(mode="json")
    axes = [parse_axis(s, data) for s in axis_specs]
    laws = laws_of(scenario, controllers, fixes)
    pair = _map_pair(map_axes, axes) if map_axes else None
    judge = Judge(scenario, base_dir, accuracy, replicas)
    check_range(judge, laws, axes)
    settings = {
        "accuracy": accuracy,
        "resolution": resolution,
        "points": points,
        "replicas": replicas,
        "map_points": map_points,
    }
    return Setup(scenario, judge, axes, laws, pair, settings)


def margins_study(setup: Setup, progress: Callable[[str], None] | None = None) -> Plan:
    """Run a prepared margins study and diagnose each edge (docs/model.md §13).

    Parameters
    ----------
    setup : Setup
        :func:`prepare`.
    progress : callable, optional
        Receives progress lines.
    """
    judge, laws, axes, pair, cfg = setup.judge, setup.laws, setup.axes, setup.pair, setup.settings
    study = run_margins(judge, laws, axes, resolution=cfg["resolution"], k=cfg["points"], progress=progress)
    plan = Plan(study)
    for (law, axis, m), row in zip(study.margins, study.rows, strict=True):
        if m.status != MARGIN or m.failure is None:
            continue
        what = f"{law.controller} ({law.name}) at {axis.label} = {m.first_failure:.4g}"
        plan.diagnoses.append(
            (row, diagnose(judge, law, axis, float(m.first_failure), m.failure.detail, what))
        )
    if pair:
        given = [law for law in laws if law.name == "as given"]
        if progress:
            progress(f"mapping {pair[0].label} × {pair[1].label} ({cfg['map_points']}² points per law)…")
        study.grid = margin_map(judge, given, pair, cfg["map_points"])
        plan.map_labels = (pair[0].label, pair[1].label)
        study.runs = judge.runs
    failing = sum(1 for r in study.rows if r["status"] == FAILS_AT_NOMINAL)
    plan.meta = {
        "scenario": setup.scenario.name,
        "engine": "embedded",
        **cfg,
        "axes": [a.label for a in axes],
        "laws": [f"{law.controller} / {law.name}" for law in laws],
        "fails_at_nominal": failing,
    }
    plan.answer = answer(study.table())
    return plan

"""Expand a sweep into runs: one validated scenario, controller and content hash each."""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from platoonlab import budget
from platoonlab.engine import get_engine
from platoonlab.errors import PlatoonlabNote, ScenarioError
from platoonlab.scenario.builtins import BUILTINS
from platoonlab.scenario.compile import compile_scenario
from platoonlab.scenario.contact import ContactConfig, embedded_note
from platoonlab.scenario.load import builtin, load_scenario, validate
from platoonlab.sweep.paths import get_path, resolve, set_path
from platoonlab.sweep.spec import SweepSpec


def canonical_json(obj: Any) -> str:
    """Deterministic JSON: sorted keys, no whitespace, floats as Python repr.

    Parameters
    ----------
    obj : object
        JSON-serialisable data (dicts, lists, str, int, finite float, bool, None); a NaN
        or infinity raises ``ValueError``.
    """
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def run_hash(scenario: dict[str, Any], controller: str, engine: str) -> str:
    """Content hash of one run: the full validated scenario, the controller and the engine.

    Parameters
    ----------
    scenario : dict
        The full validated scenario (``Scenario.model_dump(mode="json")``).
    controller : str
        Name of the scenario's controller the run uses.
    engine : str
        Engine name (``"embedded"``).

    Returns
    -------
    str
        The first 20 hex digits of the SHA-256 of their :func:`canonical_json`.
    """
    blob = canonical_json({"scenario": scenario, "controller": controller, "engine": engine})
    return hashlib.sha256(blob.encode()).hexdigest()[:20]


@dataclass(frozen=True)
class Run:
    """One run of a sweep.

    Attributes
    ----------
    variant : int
        Position of the run in the expanded sweep (0 …).
    controller : str
        The base scenario's controller it runs.
    factors : dict
        Dotted path -> value of each factor (as the validated scenario holds it).
    scenario : dict
        The full validated scenario (``Scenario.model_dump(mode="json")``).
    run_hash : str
        :func:`run_hash` of the run (its id in the results).
    engine : str
        The engine it runs on (``"embedded"``, ``"mujoco"``, ``"dart"``).
    """

    variant: int
    controller: str
    factors: dict[str, Any]
    scenario: dict[str, Any] = field(repr=False)
    run_hash: str = ""
    engine: str = "embedded"


@dataclass(frozen=True)
class SweepPlan:
    """A fully expanded and validated sweep.

    Attributes
    ----------
    spec : SweepSpec
        The sweep file it was expanded from.
    base : dict
        The base scenario, validated, before ``fixed`` and the factors
        (``Scenario.model_dump(mode="json")``).
    base_dir : str or None
        Folder of the base scenario file (for its relative paths, e.g. a path CSV);
        ``None`` for a built-in.
    factor_values : dict
        Dotted path -> the distinct values the factor takes (as the validated scenarios
        hold them), in first-seen order; with ``replicates`` it includes ``seed``.
    runs : list of Run
        Every distinct run (variant × controller), numbered in order.
    """

    spec: SweepSpec
    base: dict[str, Any]
    base_dir: str | None
    factor_values: dict[str, list[Any]]
    runs: list[Run]

    @property
    def factor_names(self) -> list[str]:
        """The factor columns of the results (dotted paths), in sweep-file order."""
        return list(self.factor_values)

    def to_json(self) -> dict[str, Any]:
        """The expanded sweep as written to ``DIR/sweep.json``."""
        return {
            "spec": self.spec.model_dump(mode="json"),
            "base": self.base,
            "base_dir": self.base_dir,
            "factors": self.factor_values,
            "runs": [
                {
                    "variant": r.variant,
                    "controller": r.controller,
                    "run_hash": r.run_hash,
                    "factors": r.factors,
                }
                for r in self.runs
            ],
        }


def _load_base(spec: SweepSpec, folder: Path | None) -> tuple[dict[str, Any], str | None]:
    ref = spec.base
    p = Path(ref)
    # A folder never shadows a built-in; a file next to the sweep file does (with a note).
    if folder is not None and not p.is_absolute() and (p.suffix.lower() == ".toml" or (folder / p).is_file()):
        if ref in BUILTINS:
            warnings.warn(
                PlatoonlabNote(f"base {ref!r}: using the file {folder / p}, not the built-in of that name"),
                stacklevel=2,
            )
        p = folder / p
        ref = str(p)
    elif folder is not None and ref in BUILTINS and (folder / p).exists():
        warnings.warn(
            PlatoonlabNote(f"base {ref!r}: using the built-in; {folder / p} is a folder"), stacklevel=2
        )
        ref = spec.base
    try:
        scenario, base_dir = (
            load_scenario(ref, log=spec.timeseries) if ref not in BUILTINS else (builtin(ref), None)
        )
    except ScenarioError as exc:
        raise ScenarioError(f"base: {exc}") from None
    return scenario.model_dump(mode="json"), str(base_dir) if base_dir else None


def _axes(spec: SweepSpec, base: dict[str, Any]) -> tuple[list[list[str]], list[list[list[Any]]]]:
    """Axes of the cartesian product: names and zipped value lists of each."""
    names: list[list[str]] = []
    values: list[list[list[Any]]] = []
    groups: dict[str, int] = {}
    for path, factor in spec.factors.items():
        resolve(base, path)
        vals = factor.expand(path, spec.seed)
        if factor.group is None:
            names.append([path])
            values.append([vals])
            continue
        if factor.group not in groups:
            groups[factor.group] = len(names)
            names.append([])
            values.append([])
        k = groups[factor.group]
        if values[k] and len(vals) != len(values[k][0]):
            raise ScenarioError(
                f"factors.{path}: group {factor.group!r} zips factors of equal length;"
                f" {names[k][0]} has {len(values[k][0])} values, this one {len(vals)}"
            )
        names[k].append(path)
        values[k].append(vals)
    if spec.replicates > 1:
        names.append(["seed"])
        values.append([[base["seed"] + r for r in range(spec.replicates)]])
    return names, values


def _describe(assign: dict[str, Any]) -> str:
    return ", ".join(f"{k} = {v!r}" for k, v in assign.items()) or "the base scenario"


def expand(spec: SweepSpec, folder: Path | None = None) -> SweepPlan:
    """Expand and validate every run of a sweep before any work starts.

    Each variant (one combination of the factor axes) is the base scenario with
    ``fixed`` and the variant's values set, validated; each distinct path and platoon
    layout is also compiled once and checked against the memory budget. A run repeated
    by the grid (same scenario, controller and engine) is kept once.

    Parameters
    ----------
    spec : SweepSpec
        The validated sweep file.
    folder : Path, optional
        The sweep file's folder: a ``base`` naming a file is looked up there (a file
        there shadows a built-in of the same name, with a note); ``None``: ``base`` as is.

    Returns
    -------
    SweepPlan
        The base, the factor values and every run with its hash.

    Raises
    ------
    ScenarioError
        For an unknown field path (naming the valid keys at the failing level), an
        engine whose extra is not installed (:class:`~platoonlab.errors.MissingExtra`,
        naming it), an unknown controller, or the first variant whose scenario is invalid (naming its
        factor values and the field).
    """
    engines = spec.engines
    for name in engines:
        get_engine(name)  # a missing extra is one line before any work
    base, base_dir = _load_base(spec, folder)
    names = list(spec.controllers or base["controllers"])
    unknown = [c for c in names if c not in base["controllers"]]
    if unknown:
        raise ScenarioError(
            f"controllers: {', '.join(map(repr, unknown))} not in the base scenario; it has"
            f" {', '.join(base['controllers'])}"
        )
    from platoonlab.margins.axes import with_optional_tables

    fixed = copy.deepcopy(base)
    for path, value in spec.fixed.items():  # contact.wheel_mu into an absent [contact]: its defaults
        set_path(with_optional_tables(fixed, path), path, value, label="fixed")
    for path in spec.factors:
        with_optional_tables(fixed, path)
    budget.check_sweep_size(spec)
    axis_names, axis_values = _axes(spec, fixed)
    flat_names = [n for group in axis_names for n in group]
    factor_values: dict[str, list[Any]] = {n: [] for n in flat_names}
    if len(engines) > 1:  # the engine is one more factor of the results
        factor_values["engine"] = list(engines)
    runs: list[Run] = []
    checked: set[str] = set()
    seen: set[str] = set()
    sizes = [range(len(v[0])) for v in axis_values]
    for combo in itertools.product(*sizes):
        assign = {
            name: axis_values[a][j][i] for a, i in enumerate(combo) for j, name in enumerate(axis_names[a])
        }
        data = copy.deepcopy(fixed)
        for path, value in assign.items():
            set_path(data, path, value)
        where = f"variant ({_describe(assign)})"
        scenario = validate(data, source=where, log=spec.timeseries)
        key = canonical_json(
            [
                scenario.path.model_dump(mode="json"),
                scenario.platoon.n_robots,
                scenario.platoon.gap,
                scenario.platoon.start_s,
            ]
        )
        if key not in checked:
            try:
                budget.check_batch(scenario, spec.batch_size, log=spec.timeseries)
                compile_scenario(scenario, Path(base_dir) if base_dir else None)
            except ScenarioError as exc:
                raise ScenarioError(f"{where}: {exc}") from None
            checked.add(key)
        canon = scenario.model_dump(mode="json")
        values = {name: get_path(canon, name) for name in flat_names}
        for name, v in values.items():
            factor_values[name].append(v)
        for engine, ctrl in itertools.product(engines, names):
            h = run_hash(canon, ctrl, engine)
            if h in seen:  # a repeated grid value: the same run, done once
                continue
            seen.add(h)
            factors = {**values, "engine": engine} if len(engines) > 1 else values
            runs.append(Run(len(runs), ctrl, factors, canon, h, engine))
    factor_values = {k: _unique(v) for k, v in factor_values.items()}
    tables = [r.scenario.get("contact") for r in runs if r.engine == "embedded" and r.scenario.get("contact")]
    if tables:  # the embedded engine ignores [contact]: said once, not per run (docs/model.md §10.7)
        shown = min(tables, key=lambda t: t.get("profile") == "default")  # a profile in use, if any
        warnings.warn(PlatoonlabNote(embedded_note(ContactConfig(**shown)) or ""), stacklevel=2)
    return SweepPlan(spec, base, base_dir, factor_values, runs)


def _unique(values: list[Any]) -> list[Any]:
    out: list[Any] = []
    for v in values:
        if v not in out:
            out.append(v)
    return out


def expand_variants(path: str | Path) -> list[tuple[str, dict[str, Any]]]:
    """The distinct variants of a sweep file as ``(name, dotted overrides)``.

    The overrides are the sweep's ``[fixed]`` values plus each variant's factor values
    (controllers are not a variant here); used by ``platoonlab tune --sweep`` to tune
    robustly over the same variants a sweep would run.

    Parameters
    ----------
    path : str or Path
        The sweep TOML file.
    """
    from platoonlab.sweep.spec import read_sweep

    spec, folder = read_sweep(path)
    plan = expand(spec, folder)
    seen: dict[str, tuple[str, dict[str, Any]]] = {}
    for run in plan.runs:
        overrides = {**spec.fixed, **run.factors}
        key = canonical_json(overrides)
        if key not in seen:
            seen[key] = (_describe(run.factors) or "base", overrides)
    return list(seen.values())

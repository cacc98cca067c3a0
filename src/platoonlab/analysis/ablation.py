"""Ablations: one scenario under a set of controller variants, tabulated.

Factors, each varied alone from the scenario's configuration of the controller:
``cross_adaptation`` (paper, lyapunov), ``switching`` (sat, sign), the boundary-layer
width ε_v = ε_ω (0.01, 0.05, 0.2), the control period (5, 10, 20 ms, physics step
unchanged) and the adaptive gains' initial values (all 0.01, 1, 10). The scenario's
other controllers are added as reference rows. Variants sharing law and timing run
in one :func:`platoonlab.engine.embedded.run_batch` call.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from platoonlab.analysis.variants import apply_overrides, headline
from platoonlab.control.base import build_controller
from platoonlab.engine import embedded
from platoonlab.errors import ScenarioError
from platoonlab.io import atomic_dir
from platoonlab.metrics import summarize
from platoonlab.scenario.compile import CompiledScenario, compile_scenario
from platoonlab.scenario.load import validate

#: Boundary-layer widths ε_v = ε_ω tried (m/s and rad/s).
EPS_VALUES = (0.01, 0.05, 0.2)
#: Control periods T_c tried (s).
PERIODS = (0.005, 0.01, 0.02)
#: Initial values K̂(0) tried, the same for every adaptive gain.
INITIAL_GAINS = (0.01, 1.0, 10.0)


@dataclass(frozen=True)
class Variant:
    """One ablation row: a factor, its value, and the scenario overrides that make it.

    Attributes
    ----------
    factor : str
        What is varied: ``"baseline"``, ``"cross_adaptation"``, ``"switching"``,
        ``"boundary_layer"``, ``"control_period"``, ``"initial_gains"``, or
        ``"reference"`` for another controller of the scenario run unchanged.
    value : str
        The factor's value as the table shows it (``"lyapunov"``, ``"20 ms"``, …; the
        other controller's name for a reference row).
    controller : str
        The controller that runs in this row.
    overrides : dict
        Dotted-path overrides of the scenario mapping that make the variant
        (:func:`~platoonlab.analysis.variants.apply_overrides`); empty for the
        baseline and reference rows.
    """

    factor: str
    value: str
    controller: str
    overrides: dict[str, Any]


def default_controller(world: CompiledScenario) -> str:
    """The scenario's first proposed-ASMC controller (else its first controller).

    Parameters
    ----------
    world : CompiledScenario
        The compiled scenario.
    """
    ctrls = world.scenario.controllers
    for name, cfg in ctrls.items():
        if cfg.type == "proposed_asmc":
            return name
    return next(iter(ctrls))


def variants(world: CompiledScenario, controller: str) -> list[Variant]:
    """The ablation variants of ``controller`` in ``world`` (factors its type supports).

    Parameters
    ----------
    world : CompiledScenario
        The compiled scenario; the variants start from its configuration.
    controller : str
        Name of the controller to vary.

    Returns
    -------
    list of Variant
        The baseline, one row per value of each factor whose field the controller's
        config has (the control period always), then the scenario's other
        controllers as reference rows.

    Raises
    ------
    ScenarioError
        When ``controller`` is not in the scenario.
    """
    ctrls = world.scenario.controllers
    if controller not in ctrls:
        raise ScenarioError(
            f"--controller: {controller!r} is not in this scenario; controllers: {', '.join(ctrls)}"
        )
    cfg = ctrls[controller]
    fields = type(cfg).model_fields
    pre = f"controllers.{controller}"
    out = [Variant("baseline", "scenario", controller, {})]
    if "cross_adaptation" in fields:
        out += [
            Variant("cross_adaptation", v, controller, {f"{pre}.cross_adaptation": v})
            for v in ("paper", "lyapunov")
        ]
    if "switching" in fields:
        out += [Variant("switching", v, controller, {f"{pre}.switching": v}) for v in ("sat", "sign")]
    if "eps_v" in fields:
        out += [
            Variant("boundary_layer", f"{e:g}", controller, {f"{pre}.eps_v": e, f"{pre}.eps_w": e})
            for e in EPS_VALUES
        ]
    out += [
        Variant("control_period", f"{p * 1000:g} ms", controller, {"timing.control_period": p})
        for p in PERIODS
    ]
    if "initial_gains" in fields:
        names = list(type(cfg.initial_gains).model_fields)
        out += [
            Variant("initial_gains", f"{g:g}", controller, {f"{pre}.initial_gains.{n}": g for n in names})
            for g in INITIAL_GAINS
        ]
    for other in ctrls:
        if other != controller:
            out.append(Variant("reference", other, other, {}))
    return out


def run_ablation(world: CompiledScenario, controller: str | None = None) -> pd.DataFrame:
    """Run every variant and return one row per variant with its headline metrics.

    Columns: factor, value, controller, rms_x, rms_y (means over robots, m), rms_gap
    (mean over pairs, m), chattering (N·m/s) and effort (RMS wheel torque, N·m), diverged.

    Parameters
    ----------
    world : CompiledScenario
        The compiled scenario to vary.
    controller : str, optional
        The controller to vary; None: :func:`default_controller`.

    Returns
    -------
    pandas.DataFrame
        One row per :func:`variants` entry, in their order.
    """
    controller = controller or default_controller(world)
    base = world.scenario.model_dump(mode="json")
    todo = variants(world, controller)
    # Group by (law, timing): one kernel call per group; identical scenarios run once.
    groups: dict[tuple[str, str], list[tuple[int, CompiledScenario, Any]]] = {}
    compiled: dict[str, CompiledScenario] = {}
    for i, var in enumerate(todo):
        data = apply_overrides(base, var.overrides, source=f"ablation {var.factor}={var.value}")
        key = json.dumps(data["timing"], sort_keys=True)
        w = compiled.get(key)
        if w is None:
            # Worlds of one timing share the compiled path; only the controller differs.
            scen = validate(apply_overrides(base, {"timing": data["timing"]}), source="ablation")
            w = compiled[key] = compile_scenario(scen)
        cfg_scen = validate(data, source=f"ablation {var.factor}={var.value}")
        ctrl = build_controller(var.controller, cfg_scen.controllers[var.controller])
        groups.setdefault((str(id(ctrl.law)), key), []).append((i, w, ctrl))
    rows: list[dict[str, Any] | None] = [None] * len(todo)
    for items in groups.values():
        results = embedded.run_batch(
            [w for _, w, _ in items], [c for _, _, c in items], log=False, raise_on_divergence=False
        )
        for (i, _, _), res in zip(items, results, strict=True):
            var = todo[i]
            rows[i] = {
                "factor": var.factor,
                "value": var.value,
                "controller": var.controller,
                **headline(summarize(res)),
                "diverged": "diverged" in res.extra,
            }
    return pd.DataFrame(rows)


def write_ablation(table: pd.DataFrame, out: Path, meta: dict[str, Any]) -> Path:
    """Write ``ablation.csv`` and ``ablation.json`` into ``out`` atomically.

    Parameters
    ----------
    table : pandas.DataFrame
        The ablation table (:func:`run_ablation`).
    out : Path
        The output folder, replaced as a whole once both files are written.
    meta : dict
        JSON-ready fields written at the top of ``ablation.json`` (scenario, controller,
        duration …), before its ``rows``.

    Returns
    -------
    Path
        ``out``.
    """
    with atomic_dir(Path(out)) as tmp:
        table.to_csv(tmp / "ablation.csv", index=False)
        doc = {**meta, "rows": table.to_dict(orient="records")}
        (tmp / "ablation.json").write_text(json.dumps(doc, indent=2, allow_nan=True))
    return Path(out)

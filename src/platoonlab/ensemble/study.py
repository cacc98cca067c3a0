"""An experiment's answer: sensitivity, replicas, intervals and the claims' verdicts.

:func:`study` takes the nominal runs of an experiment (replica 0, with time series) and
adds what makes them an answer (docs/model.md §12): the sensitivity probe of each
controller, the other replicas of the ensemble, every table value as a mean with its
confidence interval, and the paper's claims as paired comparisons.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from platoonlab.engine.result import RunResult
from platoonlab.ensemble import claims as cl
from platoonlab.ensemble.replicas import ensemble_config, replicas
from platoonlab.ensemble.run import Outcome, outcome, run_replicas
from platoonlab.ensemble.sensitivity import Sensitivity, probe
from platoonlab.ensemble.stats import METHOD, mean_ci
from platoonlab.ensemble.values import table_values
from platoonlab.model.terrain import SURF_C, SURF_MU, ZONE_C, ZONE_MU
from platoonlab.scenario.compile import CompiledScenario
from platoonlab.scenario.ensemble import EnsembleConfig

#: The controller types whose claims are compared (proposed first).
PROPOSED, STANDARD = "proposed_asmc", "standard_asmc"


@dataclass
class Study:
    """What the ensemble adds to an experiment.

    Attributes
    ----------
    config : EnsembleConfig
        The ensemble as run (its size included).
    outcomes : dict of str to list of Outcome
        Controller → replica i's outcome at index i (replica 0 is the nominal run).
    sensitivity : dict of str to Sensitivity
        Controller → the probe's findings.
    claims : list of dict
        :func:`platoonlab.ensemble.claims.evaluate` of each claim; empty unless the
        scenario runs a proposed and a standard ASMC.
    compared : (str, str) or None
        The controllers the claims compare (proposed, standard).
    """

    config: EnsembleConfig
    outcomes: dict[str, list[Outcome]]
    sensitivity: dict[str, Sensitivity] = field(default_factory=dict)
    claims: list[dict[str, Any]] = field(default_factory=list)
    compared: tuple[str, str] | None = None

    def values_table(self) -> pd.DataFrame:
        """Every value of Tables I and II per controller: mean, interval, n, divergences.

        Returns
        -------
        pandas.DataFrame
            Long form: ``table``, ``row``, ``quantity``, ``window``, ``controller``,
            ``mean``, ``low``, ``high``, ``half_width``, ``sd`` (m), ``n`` (completed
            replicas), ``diverged`` (replicas that diverged; left out of the mean).
        """
        rows = []
        for ctrl, outs in self.outcomes.items():
            done = [o for o in outs if not o.diverged]
            vals = [table_values(o.summary) for o in done]
            keys = table_values(outs[0].summary).keys()
            for key in keys:
                iv = mean_ci([v.get(key, np.nan) for v in vals], self.config.confidence)
                rows.append(
                    {**key._asdict(), "controller": ctrl, **iv.as_dict(), "diverged": len(outs) - len(done)}
                )
        return pd.DataFrame(rows)

    def as_dict(self) -> dict[str, Any]:
        """What metrics.json keeps under ``ensemble``, ``claims`` and ``sensitivity``."""
        runs = {
            c: {
                "replicas": len(o),
                "diverged": sum(x.diverged for x in o),
                "diverged_replicas": [i for i, x in enumerate(o) if x.diverged],
                "nominal_diverged": o[0].diverged,
            }
            for c, o in self.outcomes.items()
        }
        return {
            "ensemble": {
                **self.config.model_dump(mode="json"),
                "method": METHOD,
                "runs": runs,
                "compared": list(self.compared) if self.compared else None,
            },
            "claims": self.claims,
            "sensitivity": {c: s.as_dict() for c, s in self.sensitivity.items()},
        }


def grippy_zone(world: CompiledScenario) -> str | None:
    """The zone whose friction differs most from the default surface (Q3 on the paper's arena).

    Parameters
    ----------
    world : CompiledScenario
        The scenario.
    """
    if not world.zones.shape[0]:
        return None
    mu0, c0 = world.surface0[SURF_MU], world.surface0[SURF_C]
    diff = np.abs(world.zones[:, ZONE_MU] - mu0) / max(mu0, 1e-12) + np.abs(
        world.zones[:, ZONE_C] - c0
    ) / max(c0, 1e-12)
    k = int(np.argmax(diff))
    return world.zone_names[k] if diff[k] > 0 else None


def compared_pair(world: CompiledScenario, names: list[str]) -> tuple[str, str] | None:
    """The first proposed and the first standard ASMC among ``names``, if both run.

    Parameters
    ----------
    world : CompiledScenario
        The scenario.
    names : list of str
        The controllers of the experiment.
    """
    kinds = {n: getattr(world.scenario.controllers.get(n), "type", None) for n in names}
    prop = next((n for n in names if kinds[n] == PROPOSED), None)
    std = next((n for n in names if kinds[n] == STANDARD), None)
    return (prop, std) if prop and std else None


def study(
    world: CompiledScenario,
    results: dict[str, RunResult],
    records: dict[str, dict[str, Any]],
    engine: str = "embedded",
    size: int | None = None,
    progress: Callable[[str], None] | None = None,
    sensitivity: bool = True,
) -> Study:
    """Sensitivity, replicas and claims around an experiment's nominal runs.

    Parameters
    ----------
    world : CompiledScenario
        The scenario (replica 0).
    results : dict of str to RunResult
        Controller → its nominal run with time series (cut at a divergence).
    records : dict of str to dict
        Controller → its divergence record (``metrics.json`` ``runs``).
    engine : str
        The engine of the nominal runs; the replicas and twins run on it too.
    size : int or None
        Replicas (``--ensemble N``); None: the scenario's ``[ensemble]`` size (1 without one).
    progress : callable or None
        Called with a line of what runs now.
    sensitivity : bool
        Run the sensitivity probe (with ``ensemble.sensitivity_twins`` twins).
    """
    cfg = ensemble_config(world, size)
    others = replicas(world, cfg)[1:]
    st = Study(cfg, {})
    for name, res in results.items():
        if name not in world.scenario.controllers:  # a Python policy: no replicas of it
            continue
        ctrl = world.controller(name)
        rec = records[name]
        if sensitivity and cfg.sensitivity_twins:
            if progress:
                twins = f"{cfg.sensitivity_twins} twins, δ {cfg.sensitivity_offset:g} m"
                progress(f"sensitivity probe of {name} ({twins})")
            st.sensitivity[name] = probe(world, ctrl, res, rec.get("time_s"), cfg, engine)
        if progress and others:
            progress(f"{len(others)} more replicas of {name} ({engine})")
        step = (
            (lambda i, n, name=name: progress(f"replica {i + 1} of {n + 1} of {name} ({engine})"))
            if progress
            else None
        )
        st.outcomes[name] = [outcome(res, rec), *run_replicas(others, ctrl, engine, step)]
    st.compared = compared_pair(world, list(st.outcomes))
    if st.compared:
        prop, std = st.compared
        first = st.outcomes[prop][0].summary
        st.claims = [
            cl.evaluate(c, st.outcomes[prop], st.outcomes[std], cfg.confidence)
            for c in cl.paper_claims(first, grippy_zone(world))
        ]
    return st

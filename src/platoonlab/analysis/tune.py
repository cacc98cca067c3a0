"""Gain tuning with Optuna (TPE, seeded), trials evaluated in batches.

The objective of a controller configuration is

    J = w_tracking · mean_robots(½(rms_x + rms_y)) + w_gap · mean_pairs(rms_gap)
        + w_effort · mean_robots(effort)

(RMS in m, effort the RMS wheel torque in N·m; a diverged run scores
:data:`~platoonlab.analysis.variants.DIVERGED_PENALTY`), averaged over the scenario
variants when tuning robustly. Trials are asked in batches, evaluated as
:func:`evaluate_task` calls through an :mod:`~platoonlab.analysis.executor` (each call
one :func:`~platoonlab.engine.embedded.run_batch` per variant), and told back. The
study lives in ``DIR/study.db`` (SQLite), so running again with the same ``--study``
resumes it and continues its trial count. The search space (default ranges,
``--param`` specs, configs from a trial's values) is :mod:`platoonlab.analysis.tune_space`'s.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w

from platoonlab.analysis.executor import Executor, SerialExecutor
from platoonlab.analysis.tune_space import (
    Range,
    build_space,
    config_value,
    parse_param,
    tunable_names,
    with_params,
)
from platoonlab.analysis.variants import DIVERGED_PENALTY, apply_overrides, headline, objective
from platoonlab.control.base import CONTROLLER_TYPES, build_controller
from platoonlab.engine import embedded
from platoonlab.errors import ScenarioError
from platoonlab.io import atomic_write_bytes
from platoonlab.metrics import summarize
from platoonlab.scenario.compile import compile_scenario
from platoonlab.scenario.load import validate

#: Name of the Optuna study inside ``study.db``.
STUDY_NAME = "platoonlab-tune"


# ---------------------------------------------------------------- evaluation


def evaluate_task(task: dict[str, Any]) -> list[float]:
    """Objective of each controller config of ``task`` (module-level: picklable for Dask).

    Each variant is one :func:`~platoonlab.engine.embedded.run_batch` over the configs
    (no time series kept, a diverged run scored with the penalty); the mean over the
    variants is returned.

    Parameters
    ----------
    task : dict
        Plain data: ``scenarios`` (scenario mappings, one per variant),
        ``controller`` (the controller's name in them), ``configs`` (controller config
        mappings, each with its ``type``), ``weights`` (see
        :func:`~platoonlab.analysis.variants.objective`) and ``base_dir`` (the folder
        relative paths in the scenarios are resolved against, or None).

    Returns
    -------
    list of float
        The objective of each config, in order (empty without configs).
    """
    configs = task["configs"]
    if not configs:
        return []
    base = Path(task["base_dir"]) if task.get("base_dir") else None
    total = np.zeros(len(configs))
    for sdict in task["scenarios"]:
        world = compile_scenario(validate(sdict, source="tune variant"), base)
        ctrls = [
            build_controller(task["controller"], CONTROLLER_TYPES[c["type"]].config.model_validate(c))
            for c in configs
        ]
        results = embedded.run_batch([world] * len(ctrls), ctrls, log=False, raise_on_divergence=False)
        total += [objective(headline(summarize(r)), task["weights"], "diverged" in r.extra) for r in results]
    return [float(v) for v in total / len(task["scenarios"])]


def evaluate(executor: Executor, base_task: dict[str, Any], configs: list[dict[str, Any]]) -> list[float]:
    """Evaluate configs, split in one chunk per worker, through ``executor``.

    Config i goes to chunk i mod n (n = min(workers, configs)); the values come back in
    the order of ``configs``.

    Parameters
    ----------
    executor : Executor
        Where the chunks run (one :func:`evaluate_task` call each).
    base_task : dict
        A task of :func:`evaluate_task` without its ``configs``.
    configs : list of dict
        Controller config mappings to evaluate.

    Returns
    -------
    list of float
        The objective of each config.
    """
    n = max(1, min(executor.n_workers, len(configs)))
    chunks = [configs[i::n] for i in range(n)]
    out = executor.map(evaluate_task, [{**base_task, "configs": c} for c in chunks])
    values = [0.0] * len(configs)
    for i, vals in enumerate(out):
        for j, v in enumerate(vals):
            values[i + j * n] = v
    return values


# ---------------------------------------------------------------- the study


@dataclass
class TuneResult:
    """Outcome of a tuning session.

    Attributes
    ----------
    best_value : float
        The study's best objective, or the starting gains' when no trial beat them.
    best_params : dict of str to float
        The best trial's values of the searched fields.
    best_config : dict
        The controller config to use: the best trial's, or the starting config when
        no trial beat it.
    start_value : float
        Objective of the starting config itself (the study's trial 0 is that config
        clipped into the space).
    n_trials : int
        Trials in the study, those of earlier sessions included.
    new_trials : int
        Trials run in this session.
    folder : Path
        The study folder.
    snippet : str
        The content of ``best.toml``: a comment with the objectives and a
        ``[controllers.NAME]`` table ready to paste into a scenario.
    diverged_trials : int
        Trials of the study in which a run diverged (scored with the divergence penalty).
    """

    best_value: float
    best_params: dict[str, float]
    best_config: dict[str, Any]
    start_value: float
    n_trials: int
    new_trials: int
    folder: Path
    snippet: str
    diverged_trials: int = 0


def _study(folder: Path, seed: int) -> Any:
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    folder.mkdir(parents=True, exist_ok=True)
    storage = f"sqlite:///{(folder / 'study.db').resolve()}"
    study = optuna.create_study(
        study_name=STUDY_NAME, storage=storage, load_if_exists=True, direction="minimize"
    )
    # Seeded TPE; offset by the trials done so a resumed study does not replay its start-up draws.
    n = len(study.trials)
    study.sampler = optuna.samplers.TPESampler(seed=seed + n, constant_liar=True)
    return study


def tune(
    scenario: dict[str, Any],
    controller: str,
    trials: int,
    *,
    folder: Path,
    space: dict[str, Range] | None = None,
    params: list[str] | None = None,
    weights: dict[str, float] | None = None,
    variants: list[dict[str, Any]] | None = None,
    executor: Executor | None = None,
    seed: int = 0,
    batch: int = 4,
    base_dir: Path | None = None,
    on_batch: Callable[[int, int, float], None] | None = None,
) -> TuneResult:
    """Tune ``controller`` of ``scenario`` (a scenario mapping) over ``trials`` new trials.

    Parameters
    ----------
    scenario : dict
        The scenario's JSON mapping; its controller config is the starting point.
    controller : str
        Name of the controller in the scenario.
    trials : int
        New trials to run (a resumed study continues its count).
    folder : Path
        Study folder: ``study.db``, ``best.toml``, ``objective.png``, ``trials.csv``.
    space, params
        The search space (default :func:`~platoonlab.analysis.tune_space.build_space` of
        the type with ``params``) and ``--param`` specs. A resumed study keeps its space;
        ``params`` may change or add ranges but not change a scale.
    weights : dict
        Objective weights (``tracking``, ``gap``, ``effort``); default 1, 1, 0.01.
    variants : list of dict
        Dotted overrides, one per scenario variant (robust tuning); None: the scenario alone.
    executor : Executor
        Where evaluations run (default serial).
    seed : int
        TPE seed (offset by the trials already in a resumed study).
    batch : int
        Trials asked per round (at least the executor's worker count).
    base_dir : Path, optional
        The folder relative paths in the scenario (``path.file``) are resolved against.
    on_batch : callable, optional
        Called after each round as ``on_batch(done, trials, best)``: new trials done so far,
        new trials asked for, and the best objective in the study.
    """
    import optuna

    if trials < 1:
        raise ScenarioError(f"--trials: must be >= 1, got {trials}")
    ctrls = scenario.get("controllers", {})
    if controller not in ctrls:
        raise ScenarioError(
            f"--controller: {controller!r} is not in this scenario; controllers: {', '.join(ctrls)}"
        )
    start_cfg = validate(scenario).controllers[controller].model_dump(mode="json", exclude_none=True)
    kind = start_cfg["type"]
    space = space or build_space(kind, start_cfg, params)
    if not space:
        raise ScenarioError(f"--param: controller type {kind!r} has no default space; give --param ranges")
    weights = weights or {"tracking": 1.0, "gap": 1.0, "effort": 0.01}
    scenarios = [
        apply_overrides(scenario, ov, source=f"variant {i + 1}") for i, ov in enumerate(variants or [{}])
    ]
    for i, s in enumerate(scenarios):
        validate(s, source=f"variant {i + 1}")
    executor = executor or SerialExecutor()
    folder = Path(folder)
    study = _study(folder, seed)
    attrs = study.user_attrs
    if attrs.get("controller") not in (None, controller):
        raise ScenarioError(
            f"--study: {folder} tunes controller {attrs['controller']!r}, not {controller!r};"
            " use another --study"
        )
    if "space" in attrs:
        # A resumed study keeps its space; --param may change ranges but not lin/log scales.
        stored = {n: (float(lo), float(hi), bool(lg)) for n, (lo, hi, lg) in attrs["space"].items()}
        user = dict(parse_param(p, tunable_names(CONTROLLER_TYPES[kind].config)) for p in params or [])
        for n, rng in user.items():
            if n in stored and stored[n][2] != rng[2]:
                scale = "log" if stored[n][2] else "linear"
                raise ScenarioError(
                    f"--param {n}: the study {folder} searches it on a {scale} scale;"
                    " keep the scale or use another --study"
                )
        space = {**stored, **user}
    study.set_user_attr("space", {n: list(r) for n, r in space.items()})
    base_task = {
        "scenarios": scenarios,
        "controller": controller,
        "weights": weights,
        "base_dir": str(base_dir) if base_dir else None,
    }
    dists = {n: optuna.distributions.FloatDistribution(lo, hi, log=lg) for n, (lo, hi, lg) in space.items()}
    extra: list[dict[str, Any]] = []
    if "start_value" not in attrs:
        study.set_user_attr("controller", controller)
        study.set_user_attr("scenario", scenario.get("name", "custom"))
        study.set_user_attr("weights", weights)
        study.set_user_attr("start_config", start_cfg)
        # Trial 0 is the starting point (clipped into the space), an anchor for TPE.
        study.enqueue_trial(
            {
                n: float(min(max(float(config_value(start_cfg, n)), lo), hi))
                for n, (lo, hi, _) in space.items()
            }
        )
        extra = [start_cfg]
    done = 0
    batch = max(batch, executor.n_workers, 1)
    while done < trials:
        k = min(batch, trials - done)
        asked = [study.ask(dists) for _ in range(k)]
        configs = [with_params(kind, start_cfg, t.params) for t in asked]
        values = evaluate(executor, base_task, configs + extra)
        if extra:
            study.set_user_attr("start_value", values[-1])
            values, extra = values[:-1], []
        for t, v in zip(asked, values, strict=True):
            study.tell(t, v)
        done += k
        if on_batch is not None:
            on_batch(done, trials, float(min(study.best_value, study.user_attrs["start_value"])))
    best = study.best_trial
    best_cfg = with_params(kind, start_cfg, best.params)
    start_value = float(study.user_attrs["start_value"])
    if best.value > start_value:
        best_cfg = study.user_attrs["start_config"]
    snippet = (
        f"# platoonlab tune: objective {min(best.value, start_value):.6g} (starting gains "
        f"{start_value:.6g}) after {len(study.trials)} trials on {scenario.get('name', 'custom')}\n"
        + tomli_w.dumps({"controllers": {controller: best_cfg}})
    )
    atomic_write_bytes(folder / "best.toml", snippet.encode())
    write_study_outputs(study, folder, start_value)
    # A trial whose run diverged on one of the variants scores at least the penalty / variants.
    floor = DIVERGED_PENALTY / len(scenarios)
    diverged = sum(1 for t in study.trials if t.value is not None and t.value >= floor)
    return TuneResult(
        float(min(best.value, start_value)),
        dict(best.params),
        best_cfg,
        start_value,
        len(study.trials),
        trials,
        folder,
        snippet,
        diverged,
    )


def write_study_outputs(study: Any, folder: Path, start_value: float) -> None:
    """``trials.csv``, ``tune.json``, the objective plot ``objective.png`` and ``report.html``.

    Parameters
    ----------
    study : optuna.Study
        The study, with its ``controller``, ``scenario`` and other user attributes.
    folder : Path
        The study folder; the files are written into it atomically, one by one, and
        ``best.toml`` there (if any) is shown on the page.
    start_value : float
        Objective of the starting gains, drawn as a reference line.
    """
    import io

    from matplotlib.figure import Figure
    from matplotlib.ticker import MaxNLocator

    df = study.trials_dataframe()
    atomic_write_bytes(folder / "trials.csv", df.to_csv(index=False).encode())
    done = [t for t in study.trials if t.value is not None]
    num = np.array([t.number for t in done])
    val = np.array([t.value for t in done])
    fig = Figure(figsize=(7, 4), layout="constrained")
    ax = fig.subplots()
    ax.scatter(num, val, s=12, label="trial")
    ax.step(num, np.minimum.accumulate(val), where="post", color="C3", label="best so far")
    ax.axhline(start_value, color="0.4", ls="--", lw=0.8, label="starting gains")
    ax.set_yscale("log")
    ax.set_xlabel("trial")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_ylabel("objective")
    ax.set_title(f"{study.user_attrs.get('controller', '')} on {study.user_attrs.get('scenario', '')}")
    ax.legend(fontsize=8)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    atomic_write_bytes(folder / "objective.png", buf.getvalue())
    summary = {
        "n_trials": len(study.trials),
        "best_value": study.best_value,
        "best_params": study.best_params,
        "start_value": start_value,
        "user_attrs": study.user_attrs,
    }
    atomic_write_bytes(folder / "tune.json", json.dumps(summary, indent=2, default=str).encode())
    from platoonlab.report.analysis_pages import write_tune_page

    best = folder / "best.toml"
    write_tune_page(
        folder,
        json.loads(json.dumps(summary, default=str)),
        df,
        folder / "objective.png",
        best.read_text() if best.is_file() else None,
    )

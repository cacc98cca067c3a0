"""Pin every built-in scenario's results, so that refactors of the engines can be checked.

Writes ``tests/data/builtin_pins.json``: for each built-in, controller and engine, the
metric accumulators of every robot, the divergence status, the last logged state and the
per-channel sums of |log| (a fingerprint of the whole time series). The embedded engine
runs each scenario for its full duration; the MuJoCo engine (where the scenario is one it
models, with at most 10 robots) for its first ``MUJOCO_SECONDS`` seconds.

A pin's tolerance is measured, not chosen (docs/model.md §12.5). Two twin runs whose
start differs by ``DELTA`` = 1e-9 m give, per fingerprint field, the largest relative
change ``r`` that so small a change of the start causes; the pin holds to
``max(1e-9, r)``. A run whose fingerprint moves by more than ``CHAOTIC`` under that δ (or
whose twins diverge differently) is hypersensitive: a bit-level difference of another
CPU's arithmetic moves it as much as any δ, so it is pinned as an ensemble instead —
the mean and standard deviation over ``REPLICAS`` replicas whose starts differ by
``DELTA``, compared with a bound on the difference of two such means.

Run it only when a change is *meant* to move results, and say so in the commit.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from platoonlab.engine.layout import CHANNELS, Z0
from platoonlab.ensemble.replicas import replicas, twins
from platoonlab.ensemble.values import table_values
from platoonlab.errors import SimulationDiverged
from platoonlab.metrics import summarize
from platoonlab.scenario import builtin, validate
from platoonlab.scenario.builtins import BUILTINS
from platoonlab.scenario.compile import CompiledScenario, compile_scenario
from platoonlab.scenario.ensemble import EnsembleConfig

MUJOCO_SECONDS = 2.0
OUT = Path(__file__).resolve().parent / "data" / "builtin_pins.json"
#: Start shift of the twins and spacing of the ensemble replicas (m).
DELTA = 1e-9
TWINS = 2
#: Relative change under DELTA above which a run is pinned as an ensemble.
CHAOTIC = 1e-4
REPLICAS = 8
#: Values below this are compared absolutely (sums of squares of errors that are ~0).
ATOL = 1e-12
FIELDS = ("acc", "last_state", "abs_sums")


def embedded_world(name: str) -> CompiledScenario:
    """The built-in as it is pinned on the embedded engine (its full duration)."""
    return compile_scenario(builtin(name))


def mujoco_world(name: str) -> CompiledScenario | None:
    """The built-in cut to MUJOCO_SECONDS for MuJoCo; None where MuJoCo does not model it."""
    from platoonlab.engine import mujoco_engine

    data = builtin(name).model_dump(mode="json")
    data["timing"]["duration"] = MUJOCO_SECONDS
    data["timing"]["steady_after"] = min(data["timing"]["steady_after"], 1.0)
    w = compile_scenario(validate(data))
    if mujoco_engine.unsupported_features(w) or w.n_robots > 10:
        return None
    return w


def run(world: CompiledScenario, ctrl: str, engine: str) -> tuple[Any, np.ndarray | None]:
    """One run and its divergence status (cause, robot, sample) or None."""
    if engine == "embedded":
        from platoonlab.engine import embedded

        res = embedded.run_batch([world], [world.controller(ctrl)], log=True, raise_on_divergence=False)[0]
        return res, res.extra.get("diverged")
    from platoonlab.engine import mujoco_engine

    try:
        return mujoco_engine.run(world, ctrl), None
    except SimulationDiverged as err:
        res = err.result  # type: ignore[attr-defined]
        return res, np.array([1, world.names.index(err.robot), res.log.shape[1]])


def fingerprint(res: Any, status: np.ndarray | None) -> dict:
    """What the pin keeps of one run."""
    n = res.log.shape[1] if status is None else int(status[2])
    log = res.log[:, :n]
    return {
        "acc": res.acc.tolist(),
        "status": [int(s) for s in status] if status is not None else [0, 0, 0],
        "last_state": log[:, -1, :5].tolist() if n else [],
        "abs_sums": np.abs(log).sum(axis=1).tolist(),
    }


#: Channels of ``abs_sums`` a pin does not compare: arc lengths on a closed path wrap at its
#: length, so a robot whose projection lies on the path's start (the paper's leader at t = 0)
#: adds either 0 or the path's length for the same position, whichever way the last bit of
#: the projection falls. The gap metrics of ``acc`` compare them wrapped.
WRAPPED = [CHANNELS.index("s_path"), CHANNELS.index("s_ref")]


def compared(fp: dict, field: str, engine: str) -> np.ndarray:
    """The part of a fingerprint field a pin compares.

    The MuJoCo engine used to log the controller state after the law's update; the shared
    control step logs the state the law used at t_k, as the embedded engine always did, so
    on MuJoCo those channels of ``abs_sums`` are not compared (every metric is); nor are
    the :data:`WRAPPED` arc lengths on either engine.
    """
    v = np.array(fp[field], dtype=float)
    if field != "abs_sums" or not v.size:
        return v
    keep = [c for c in range(v.shape[1]) if c not in WRAPPED and (engine != "mujoco" or c < Z0)]
    return v[:, keep]


def relative_change(a: dict, b: dict, engine: str) -> dict[str, float]:
    """Largest |a − b| / max(|b|, ATOL) per fingerprint field (inf where shapes differ)."""
    out = {}
    for f in FIELDS:
        x, y = compared(a, f, engine), compared(b, f, engine)
        if x.shape != y.shape:
            out[f] = float("inf")
            continue
        out[f] = float(np.max(np.abs(x - y) / np.maximum(np.abs(y), ATOL), initial=0.0))
    return out


def ensemble_values(world: CompiledScenario, ctrl: str, engine: str) -> dict:
    """Tables I and II over REPLICAS replicas DELTA apart: per value mean and sd over the
    completed replicas, and how many diverged."""
    cfg = EnsembleConfig(size=REPLICAS, start_offset=DELTA, noise_seeds=False, sensitivity_twins=0)
    vals: dict[str, list[float]] = {}
    diverged = 0
    for w in replicas(world, cfg):
        res, status = run(w, ctrl, engine)
        diverged += status is not None
        if status is not None:  # left out of the means, as in an ensemble's tables
            continue
        for key, v in table_values(summarize(res)).items():
            vals.setdefault(key.label(), []).append(v)
    return {
        "replicas": REPLICAS,
        "diverged": diverged,
        "values": {
            k: {"mean": float(np.mean(v)), "sd": float(np.std(v, ddof=1)) if len(v) > 1 else 0.0}
            for k, v in vals.items()
        },
    }


def pin(world: CompiledScenario, ctrl: str, engine: str) -> dict:
    """The pin of one run: fingerprint and measured tolerances, or an ensemble."""
    res, status = run(world, ctrl, engine)
    fp = fingerprint(res, status)
    worst = dict.fromkeys(FIELDS, 0.0)
    for twin in twins(world, DELTA, TWINS):
        t_fp = fingerprint(*run(twin, ctrl, engine))
        same_status = t_fp["status"] == fp["status"]
        for f, r in relative_change(t_fp, fp, engine).items():
            worst[f] = max(worst[f], r if same_status else float("inf"))
    sensitivity = max(worst.values())
    if sensitivity > CHAOTIC:
        sensitivity = min(sensitivity, 1e300)  # inf (twins diverged differently) is not JSON
        return {"mode": "ensemble", "sensitivity": sensitivity, **ensemble_values(world, ctrl, engine)}
    return {
        "mode": "exact",
        "sensitivity": sensitivity,
        "rtol": {f: max(1e-9, r) for f, r in worst.items()},
        **fp,
    }


def main() -> None:
    pins: dict = {"mujoco_seconds": MUJOCO_SECONDS, "delta_m": DELTA, "embedded": {}, "mujoco": {}}
    for name in BUILTINS:
        mj = mujoco_world(name)
        for ctrl in builtin(name).controllers:
            key = f"{name}/{ctrl}"
            pins["embedded"][key] = pin(embedded_world(name), ctrl, "embedded")
            if mj is not None:
                pins["mujoco"][key] = pin(mj, ctrl, "mujoco")
            modes = pins["embedded"][key]["mode"], pins["mujoco"].get(key, {}).get("mode")
            print(key, *modes, file=sys.stderr)
    OUT.write_text(json.dumps(pins))


if __name__ == "__main__":
    main()

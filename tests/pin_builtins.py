"""Pin every built-in scenario's results, so that refactors of the engines can be checked.

Writes ``tests/data/builtin_pins.json``: for each built-in, controller and engine, the
metric accumulators of every robot, the divergence status, the last logged state and the
per-channel sums of |log| (a fingerprint of the whole time series). The embedded engine
runs each scenario for its full duration; the MuJoCo engine (where the scenario is one it
models, with at most 10 robots) for its first ``MUJOCO_SECONDS`` seconds.

Run it only when a change is *meant* to move results, and say so in the commit.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from platoonlab.errors import SimulationDiverged
from platoonlab.scenario import builtin, validate
from platoonlab.scenario.builtins import BUILTINS
from platoonlab.scenario.compile import compile_scenario

MUJOCO_SECONDS = 2.0
OUT = Path(__file__).resolve().parent / "data" / "builtin_pins.json"


def fingerprint(res, status) -> dict:  # noqa: ANN001
    """What the pin keeps of one run."""
    n = res.log.shape[1] if status is None else int(status[2])
    log = res.log[:, :n]
    return {
        "acc": res.acc.tolist(),
        "status": [int(s) for s in status] if status is not None else [0, 0, 0],
        "last_state": log[:, -1, :5].tolist() if n else [],
        "abs_sums": np.abs(log).sum(axis=1).tolist(),
    }


def embedded_pin(name: str, ctrl: str) -> dict:
    from platoonlab.engine import embedded

    w = compile_scenario(builtin(name))
    res = embedded.run_batch([w], [w.controller(ctrl)], log=True, raise_on_divergence=False)[0]
    return fingerprint(res, res.extra.get("diverged"))


def mujoco_pin(name: str, ctrl: str) -> dict | None:
    from platoonlab.engine import mujoco_engine

    data = builtin(name).model_dump(mode="json")
    data["timing"]["duration"] = MUJOCO_SECONDS
    data["timing"]["steady_after"] = min(data["timing"]["steady_after"], 1.0)
    w = compile_scenario(validate(data))
    if mujoco_engine.unsupported_features(w) or w.n_robots > 10:
        return None
    try:
        res = mujoco_engine.run(w, ctrl)
        status = None
    except SimulationDiverged as err:
        res = err.result  # type: ignore[attr-defined]
        status = np.array([1, w.names.index(err.robot), res.log.shape[1]])
    return fingerprint(res, status)


def main() -> None:
    pins: dict = {"mujoco_seconds": MUJOCO_SECONDS, "embedded": {}, "mujoco": {}}
    for name in BUILTINS:
        for ctrl in builtin(name).controllers:
            key = f"{name}/{ctrl}"
            pins["embedded"][key] = embedded_pin(name, ctrl)
            mj = mujoco_pin(name, ctrl)
            if mj is not None:
                pins["mujoco"][key] = mj
            print(key, file=sys.stderr)
    OUT.write_text(json.dumps(pins))


if __name__ == "__main__":
    main()

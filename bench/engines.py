"""Control periods per second of the three engines on one scenario, measured in one window.

``python -m bench.engines [--scenario paper] [--duration 5] [--rounds 3]``

Each round runs the embedded, the MuJoCo and the DART engine once each on the same world
with the same controller (time series kept, as the contact engines always keep them),
one after the other, so that the machine's load falls on all three alike; the table
gives each engine's median over the rounds and its ratio to the embedded engine. A run
that diverges counts the periods it completed (the paper's step start diverges on the
contact engines, docs/model.md §10.5). An engine whose extra is not installed is left
out with a note. One untimed warm-up run per engine first (compile, model build cache).
"""

from __future__ import annotations

import argparse
import importlib
import statistics
import time
from typing import Any

from platoonlab.errors import SimulationDiverged
from platoonlab.scenario import builtin
from platoonlab.scenario.compile import CompiledScenario, compile_scenario

#: The engines in the order of a round: module and display name.
ENGINES = (
    ("embedded", "platoonlab.engine.embedded"),
    ("mujoco", "platoonlab.engine.mujoco_engine"),
    ("dart", "platoonlab.engine.dart_engine"),
)


def world(scenario: str, duration: float) -> CompiledScenario:
    """The built-in ``scenario`` cut to ``duration`` seconds."""
    sc = builtin(scenario)
    sc = sc.model_copy(update={"timing": sc.timing.model_copy(update={"duration": duration})})
    return compile_scenario(sc)


def _one(run: Any, w: CompiledScenario, controller: str) -> tuple[float, int]:
    """Wall seconds of one run and the control periods it completed."""
    tc = w.scenario.timing.control_period
    t0 = time.perf_counter()
    try:
        run(w, controller)
        periods = w.scenario.timing.n_control
    except SimulationDiverged as exc:
        periods = int(round(float(exc.time) / tc))
    return time.perf_counter() - t0, periods


def measure(
    scenario: str = "paper",
    duration: float = 5.0,
    rounds: int = 3,
    controller: str = "proposed",
    log: Any = print,
) -> dict[str, Any]:
    """Periods per second of every available engine, alternated over ``rounds`` rounds.

    Parameters
    ----------
    scenario : str
        A built-in scenario's name.
    duration : float
        Simulated seconds of each run.
    rounds : int
        Rounds; each runs every engine once.
    controller : str
        The controller of the scenario to run.
    log : callable
        Progress printer.
    """
    w = world(scenario, duration)
    runs: dict[str, Any] = {}
    notes: list[str] = []
    for name, module in ENGINES:
        try:
            runs[name] = importlib.import_module(module).run
        except ImportError as exc:
            notes.append(f"{name}: not installed ({exc.name})")
    for run in runs.values():  # warm-up, untimed
        _one(run, w, controller)
    samples: dict[str, list[float]] = {name: [] for name in runs}
    periods: dict[str, int] = {}
    for i in range(rounds):
        log(f"round {i + 1}/{rounds} …")
        for name, run in runs.items():
            wall, n = _one(run, w, controller)
            samples[name].append(n / wall)
            periods[name] = n
    rows = {}
    for name, rates in samples.items():
        rows[name] = {
            "periods_per_s": statistics.median(rates),
            "rounds": rates,
            "periods": periods[name],
            "robot_periods_per_s": statistics.median(rates) * w.n_robots,
        }
    base = rows.get("embedded", {}).get("periods_per_s")
    for row in rows.values():
        row["over_embedded"] = row["periods_per_s"] / base if base else None
    return {
        "scenario": scenario,
        "duration_s": duration,
        "controller": controller,
        "robots": w.n_robots,
        "rounds": rounds,
        "n_control": w.scenario.timing.n_control,
        "engines": rows,
        "notes": notes,
    }


def lines(res: dict[str, Any]) -> list[str]:
    """The table of :func:`measure` as text lines."""
    out = [
        f"{res['scenario']}, {res['duration_s']:g} s, {res['controller']}, {res['robots']} robots,"
        f" median of {res['rounds']} alternated rounds:"
    ]
    for name, row in res["engines"].items():
        stop = "" if row["periods"] == res["n_control"] else f" (diverged after {row['periods']})"
        ratio = row["over_embedded"]
        out.append(f"  {name:9s} {row['periods_per_s']:12,.0f} periods/s  {ratio:8.4f}× embedded{stop}")
    out.extend(f"  note: {n}" for n in res["notes"])
    return out


def main(argv: list[str] | None = None) -> int:
    """Command line: print the table."""
    ap = argparse.ArgumentParser(prog="python -m bench.engines", description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="paper")
    ap.add_argument("--duration", type=float, default=5.0)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--controller", default="proposed")
    args = ap.parse_args(argv)
    res = measure(args.scenario, args.duration, args.rounds, args.controller)
    print("\n".join(lines(res)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Table of built-in scenarios × controllers × mean RMS metrics.

Usage: ``python scripts/builtin_metrics_table.py [OUT.json [SCENARIO ...]]``. Not a test:
it runs the paper scenarios and the built-ins of the optional features (or the named
SCENARIOs) for both controllers (75 s each) and prints a Markdown table plus the
string-stability ratios of the 10- and 50-robot platoons; with OUT.json it also writes
the rows there.
"""

from __future__ import annotations

import json
import sys
import time
import warnings

import numpy as np

from platoonlab.engine import embedded
from platoonlab.errors import SimulationDiverged
from platoonlab.metrics import summarize
from platoonlab.metrics.string_stability import string_stability
from platoonlab.scenario import builtin
from platoonlab.scenario.compile import compile_scenario

warnings.filterwarnings("ignore")
SCENARIOS = sys.argv[2:] or [
    "paper", "paper-target", "slope", "payload-start", "payload-pickup", "tyre-wear", "wet-patch",
    "stribeck", "lugre", "noisy-sensing", "lossy-comms", "rough-road", "platoon-10", "long-platoon",
]
CONTROLLERS = ["proposed", "standard"]


def main() -> None:
    rows = []
    for name in SCENARIOS:
        world = compile_scenario(builtin(name))
        for ctrl in CONTROLLERS:
            t0 = time.perf_counter()
            row = {"scenario": name, "controller": ctrl, "robots": world.n_robots}
            res = embedded.run_batch([world], [world.controller(ctrl)], raise_on_divergence=False)[0]
            if "diverged" in res.extra:
                # Report it, and the metrics of the samples before the divergence.
                st = res.extra["diverged"]
                exc = SimulationDiverged(world.names[int(st[1])], float(st[2]) * 0.01, f"cause {int(st[0])}")
                row["diverged"] = str(exc)
                print(name, ctrl, "DIVERGED", exc, flush=True)
            m = summarize(res)
            row |= {
                "rms_x": float(np.mean([r["rms_x"] for r in m["robots"]])),
                "rms_y": float(np.mean([r["rms_y"] for r in m["robots"]])),
                "rms_gap": float(np.mean([p["rms_gap"] for p in m["pairs"]])),
                "rms_gap_steady": float(np.mean([p["rms_gap_steady"] for p in m["pairs"]])),
                "max_gap": float(np.max([p["max_gap"] for p in m["pairs"]])),
                "wall_s": time.perf_counter() - t0,
            }
            if world.n_robots >= 3:
                row["string_stability"] = string_stability(m)
            rows.append(row)
            print(name, ctrl, {k: v for k, v in row.items() if k != "string_stability"}, flush=True)
    print("\n| scenario | controller | mean RMS x (m) | mean RMS y (m) | mean RMS gap (m) |"
          " steady RMS gap (m) | worst ratio |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        if "diverged" in r:
            print(f"| {r['scenario']} | {r['controller']} | diverged: {r['diverged']} (metrics before it:) |")
        worst = r.get("string_stability", {}).get("worst_ratio", float("nan"))
        print(f"| {r['scenario']} | {r['controller']} | {r['rms_x']:.4f} | {r['rms_y']:.4f} |"
              f" {r['rms_gap']:.4f} | {r['rms_gap_steady']:.4f} | {worst:.3f} |")
    for r in rows:
        if r["scenario"] in ("platoon-10", "long-platoon") and "string_stability" in r:
            ss = r["string_stability"]
            print(f"\n{r['scenario']} {r['controller']}: ratios",
                  " ".join(f"{f['ratio']:.3f}" for f in ss["followers"]),
                  f"| worst {ss['worst_ratio']:.3f} at {ss['worst_follower']}, stable {ss['string_stable']}",
                  "| steady ratios", " ".join(f"{f['ratio_steady']:.3f}" for f in ss["followers"]),
                  "| rms_gap", " ".join(f"{g:.4f}" for g in ss["rms_gap"]))
    if len(sys.argv) > 1:
        with open(sys.argv[1], "w") as fh:
            json.dump(rows, fh, indent=1, default=float)


if __name__ == "__main__":
    main()

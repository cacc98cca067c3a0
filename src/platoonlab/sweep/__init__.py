"""Sweeps: thousands of scenario variants, batched, on Dask, resumable (docs/architecture.md).

>>> from platoonlab.sweep import read_sweep, expand, run_sweep, load_results
>>> spec, folder = read_sweep("examples/sweep_q3_payload.toml")   # doctest: +SKIP
>>> plan = expand(spec, folder)                                     # doctest: +SKIP
>>> run_sweep(plan, "results/q3", workers=2)                        # doctest: +SKIP
>>> df = load_results("results/q3")                                 # doctest: +SKIP
"""

from platoonlab.sweep.batches import Batch, make_batches
from platoonlab.sweep.expand import Run, SweepPlan, expand, expand_variants, run_hash
from platoonlab.sweep.runner import BatchDone, SweepOutcome, run_sweep
from platoonlab.sweep.spec import Factor, SweepSpec, parse_sweep, read_sweep
from platoonlab.sweep.store import load_results, stored_hashes
from platoonlab.sweep.worker import execute_batch, flatten_metrics

__all__ = [
    "Batch",
    "BatchDone",
    "Factor",
    "Run",
    "SweepOutcome",
    "SweepPlan",
    "SweepSpec",
    "execute_batch",
    "expand",
    "expand_variants",
    "flatten_metrics",
    "load_results",
    "make_batches",
    "parse_sweep",
    "read_sweep",
    "run_hash",
    "run_sweep",
    "stored_hashes",
]

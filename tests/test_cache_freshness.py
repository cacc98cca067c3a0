"""numba's disk cache follows an edit of any source that compiled code inlines.

numba stamps a cached function with its own source file only, but the control step
inlines Algorithm 1 from ``platoon/reference.py`` (and the plant the friction laws of
``model/friction.py``, ...): a cache written before such a helper changed must not be
loaded after it (``docs/architecture.md``, ``engine/jit.py``). The test runs a short
paper scenario from a copy of the package on a cache of its own, edits the copy's
Algorithm 1, and runs it again on the same, warm, cache. It compiles the paper kernel
cold twice (under a minute) and, unmarked, runs wherever the suite runs.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import platoonlab

# A paper-short cut to half a second; prints the followers' last positions, the
# running metric sums, and how many compiled functions missed the disk cache.
_RUN = """
import gc, json, warnings
warnings.filterwarnings("ignore")
from numba.core.registry import CPUDispatcher
from platoonlab.engine import embedded
from platoonlab.engine.layout import CH
from platoonlab.scenario import validate
from platoonlab.scenario.builtins import BUILTINS
from platoonlab.scenario.compile import compile_scenario
data = BUILTINS["paper-short"][0]()
data["timing"].update(duration=0.5, steady_after=0.1)
res = embedded.run(compile_scenario(validate(data, log=True)), "proposed", log=True)
misses = sum(sum(d.stats.cache_misses.values()) for d in gc.get_objects() if isinstance(d, CPUDispatcher))
print(json.dumps({"x": res.log[1:, -1, CH["x"]].tolist(), "y": res.log[1:, -1, CH["y"]].tolist(),
                  "acc": res.acc.tolist(), "misses": misses}))
"""

# Followers' references a quarter metre further behind their predecessors.
_OLD = "    sr = base - gap\n"
_NEW = "    sr = base - gap - 0.25\n"


def _run(pkg_root: Path, cache: Path) -> dict:
    """Run the scenario with ``pkg_root`` as the only platoonlab on the path."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    env.update(PYTHONPATH=str(pkg_root), NUMBA_CACHE_DIR=str(cache))
    proc = subprocess.run(
        [sys.executable, "-c", _RUN], env=env, capture_output=True, text=True, cwd=pkg_root, timeout=600
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


def test_an_edited_inlined_helper_is_recompiled_into_its_cached_callers(tmp_path: Path) -> None:
    pkg_root, cache = tmp_path / "src", tmp_path / "numba"
    shutil.copytree(
        Path(platoonlab.__file__).parent,
        pkg_root / "platoonlab",
        ignore=shutil.ignore_patterns("__pycache__"),
    )
    cold = _run(pkg_root, cache)
    assert cold["misses"] > 20, "the kernel was loaded, not compiled"
    warm = _run(pkg_root, cache)
    assert warm["misses"] == 0, "an unedited package must load every function from the cache"
    assert warm == {**cold, "misses": 0}

    reference = pkg_root / "platoonlab" / "platoon" / "reference.py"
    text = reference.read_text()
    assert text.count(_OLD) == 1, "Algorithm 1's interpolated walk moved; update the edit"
    reference.write_text(text.replace(_OLD, _NEW))
    edited = _run(pkg_root, cache)
    assert edited["x"] != cold["x"] and edited["acc"] != cold["acc"], "the stale callers were loaded"
    assert edited["misses"] > 20, "the callers of the edited helper were loaded from the stale cache"

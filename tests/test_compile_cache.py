"""numba's disk cache can tell every compiled function of the package apart.

The cache keys a function by its source file and qualified name (and signature), not by
its compile options. Two dispatchers of one source under one name but with different
options (say, one with the Python wrapper and a copy without it for compiled callers)
would share a cache entry: whichever compiled last wins, and a call from Python into a
wrapper-less entry crashes the interpreter. Every copy must carry a name of its own.
"""

from __future__ import annotations

import ast
import importlib
import json
import os
import pkgutil
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import pytest
from numba.core.caching import NullCache
from numba.core.registry import CPUDispatcher

import platoonlab
from platoonlab.engine.jit import PACKAGE_ROOT, PackageCacheLocator


def dispatchers() -> list[CPUDispatcher]:
    """Every numba dispatcher bound at module level in the package's modules."""
    found: dict[int, CPUDispatcher] = {}
    for info in pkgutil.walk_packages(platoonlab.__path__, prefix="platoonlab."):
        try:
            module = importlib.import_module(info.name)
        except ImportError:  # an optional extra that is not installed
            continue
        for obj in vars(module).values():
            if isinstance(obj, CPUDispatcher):
                found[id(obj)] = obj
    return list(found.values())


def clashes(disps: list[CPUDispatcher]) -> list[str]:
    """(file, qualname) pairs compiled under more than one set of options."""
    groups: dict[tuple[str, str], set[str]] = defaultdict(set)
    for d in disps:
        key = (d.py_func.__code__.co_filename, d.py_func.__qualname__)
        groups[key].add(repr(sorted(d.targetoptions.items())))
    return [
        f"{name} ({file}): {len(opts)} option sets" for (file, name), opts in groups.items() if len(opts) > 1
    ]


def test_no_two_option_sets_share_a_cache_name() -> None:
    disps = dispatchers()
    assert len(disps) > 50
    assert not clashes(disps), "\n".join(clashes(disps))


def test_every_cached_function_carries_the_package_stamp() -> None:
    """Each cached dispatcher of the package is stamped with the digest of the whole package.

    numba's own stamp covers the defining file only, not the helpers compiled code inlines
    from other modules (``tests/test_cache_freshness.py`` shows what that breaks).
    """
    cached = [d for d in dispatchers() if not isinstance(d._cache, NullCache)]
    assert len(cached) > 50
    other = [
        d.py_func.__qualname__ for d in cached if not isinstance(d._cache._impl.locator, PackageCacheLocator)
    ]
    assert not other, other


def test_a_function_that_cannot_be_cached_is_a_warning_naming_its_file() -> None:
    """numba warns that a function cannot be cached (one that keeps a compiled function as a
    value) by naming the locator's file; the package's locator must have one to name."""
    import warnings

    from numba import NumbaWarning

    from platoonlab.engine.jit import njit

    code = "def keeps(f):\n    return f\n\ndef caller():\n    return keeps(helper)\n"
    src = Path(platoonlab.engine.jit.__file__)
    ns: dict = {}
    exec(compile(code, str(src), "exec"), ns)  # noqa: S102  (a function "of" the package)
    ns["helper"] = njit(cache=False)(lambda: 1)
    ns["keeps"] = njit(cache=False)(ns["keeps"])
    caller = njit(cache=True)(ns["caller"])
    assert isinstance(caller._cache._impl.locator, PackageCacheLocator)
    assert caller._cache._impl.locator._py_file == str(src)
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        caller()
    assert any(issubclass(w.category, NumbaWarning) and "Cannot cache" in str(w.message) for w in seen)


def test_no_jitter_is_a_run_time_zero() -> None:
    """Without a loop, jitter_before's j is an int64, not the literal 0.

    A literal j typed the point plant's integrator (point_advance.advance_robot) a
    second time for the branch that integrates the first j steps: ~1 s more of every cold
    compile of a plant-extension kernel.
    """
    import numpy as np
    from numba import njit, types

    from platoonlab.engine.batch import Memory
    from platoonlab.engine.jitter import jitter_before

    @njit(cache=False)
    def call(mem: Memory) -> tuple:
        return jitter_before(None, 0, 0, 0, mem)

    mem = Memory(*(np.zeros((1, 1)) for _ in Memory._fields))
    assert call(mem) == (0, 0.0, 0.0)
    j_type = call.nopython_signatures[0].return_type[0]
    assert j_type == types.int64 and not isinstance(j_type, types.Literal), j_type


def _numba_decorators(path: Path) -> list[str]:
    """``njit``/``jit`` taken from numba itself in a source (rather than from ``engine/jit.py``)."""
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module == "numba":
            found += [a.name for a in node.names if a.name in ("njit", "jit", "generated_jit")]
        elif (
            isinstance(node, ast.Attribute)
            and node.attr in ("njit", "jit")
            and isinstance(node.value, ast.Name)
            and node.value.id == "numba"
        ):
            found.append(f"numba.{node.attr}")
    return found


def test_compiling_modules_take_njit_from_the_jit_module() -> None:
    """Importing ``engine/jit.py`` first puts the package's locator in front of numba's.

    A module decorating with numba's ``njit`` before that import would get numba's stamp:
    whether it does would depend on which module a process imports first.
    """
    direct = {
        str(p.relative_to(PACKAGE_ROOT)): names
        for p in sorted(PACKAGE_ROOT.rglob("*.py"))
        if p.name != "jit.py" and (names := _numba_decorators(p))
    }
    assert not direct, direct


def test_clash_detector_finds_a_shared_name() -> None:
    from numba import njit

    def f(x: float) -> float:
        return x + 1.0

    assert clashes([njit(cache=True)(f), njit(cache=True, _nrt=False)(f)]) != []
    assert clashes([njit(cache=True)(f), njit(cache=True)(f)]) == []


_COLD_COMPILE = """
import gc, json, warnings
warnings.filterwarnings("ignore")
import pytest
from numba.core.caching import NullCache
from numba.core.registry import CPUDispatcher
from platoonlab.engine import embedded
from platoonlab.scenario import builtin
from platoonlab.scenario.compile import compile_scenario
sc = builtin("paper")
sc = sc.model_copy(update={"timing": sc.timing.model_copy(update={"duration": sc.timing.control_period})})
embedded.run(compile_scenario(sc), "proposed", log=False)
embedded.run(compile_scenario(sc), "standard", log=False)
disps = [o for o in gc.get_objects() if isinstance(o, CPUDispatcher) and o.overloads]
print(json.dumps({d.py_func.__qualname__: [str(s) for s in d.overloads] for d in disps}))
"""


@pytest.fixture(scope="module")
def cold_compile(tmp_path_factory: pytest.TempPathFactory) -> dict[str, list[str]]:
    """What a cold run of the paper's two laws compiles: qualified name -> signatures."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path_factory.mktemp("numba")))
    proc = subprocess.run(
        [sys.executable, "-c", _COLD_COMPILE],
        env=env,
        capture_output=True,
        text=True,
        check=True,
        timeout=600,
    )
    compiled = json.loads(proc.stdout.strip().splitlines()[-1])
    assert len(compiled) > 20, "the kernel was loaded, not compiled"
    return compiled


def test_a_cold_compile_types_each_function_once(cold_compile: dict[str, list[str]]) -> None:
    """On an empty cache, the paper's kernel compiles each function for one signature only.

    A literal argument (``f(x, False)``) types, and compiles, a callee and everything it
    calls a second time, beside its run-time ``bool`` signature: the plant's world loop
    was compiled twice that way, a tenth of the cold start.
    """
    twice = {name: sigs for name, sigs in cold_compile.items() if len(sigs) > 1}
    assert not twice, twice


def test_the_built_in_laws_share_one_compiled_loop(cold_compile: dict[str, list[str]]) -> None:
    """The proposed and the standard ASMC run in one compiled loop and one control step.

    Each law compiled into a loop of its own doubled the cold start of ``platoonlab paper``.
    """
    loops = sorted(n for n in cold_compile if n.startswith(("run_", "_control_")))
    assert len(loops) == 2 and all("builtin" in n for n in loops), loops

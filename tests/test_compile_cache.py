"""numba's disk cache can tell every compiled function of the package apart.

The cache keys a function by its source file and qualified name (and signature), not by
its compile options. Two dispatchers of one source under one name but with different
options (say, one with the Python wrapper and a copy without it for compiled callers)
would share a cache entry: whichever compiled last wins, and a call from Python into a
wrapper-less entry crashes the interpreter. Every copy must carry a name of its own.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections import defaultdict

from numba.core.registry import CPUDispatcher

import platoonlab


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
    return [f"{name} ({file}): {len(opts)} option sets"
            for (file, name), opts in groups.items() if len(opts) > 1]  # fmt: skip


def test_no_two_option_sets_share_a_cache_name() -> None:
    disps = dispatchers()
    assert len(disps) > 50
    assert not clashes(disps), "\n".join(clashes(disps))


def test_clash_detector_finds_a_shared_name() -> None:
    from numba import njit

    def f(x: float) -> float:
        return x + 1.0

    assert clashes([njit(cache=True)(f), njit(cache=True, _nrt=False)(f)]) != []
    assert clashes([njit(cache=True)(f), njit(cache=True)(f)]) == []

"""How the engine is compiled: the numba options its compiled functions share.

Every compiled function of the engine is cached on disk and runs without reference
counting (``_nrt=False``: the bundles passed around are records of many arrays, and
counting each at every call costs more than the arithmetic). A function that only other
compiled code calls is compiled without the wrappers that a call from Python (or through
a C function pointer) needs: for a function taking the batch, unboxing its hundred-odd
arrays from Python objects is about a second of compile time, and the C wrapper another.

A small function with a single call site is best inlined in numba's IR (``inline="always"``):
numba links each separately compiled function into its caller, where LLVM optimises and
code-generates it again. Large ones (the control step's observe and record) and helpers
called from several places stay separate functions inlined by LLVM (``forceinline``):
inlining in numba's IR re-runs its untyped passes on the callee at each call site, which
for those costs more than it saves.

A constant argument (``f(s, False)``, or a module-level row offset) reaches a separately
compiled callee as a literal type, so numba types and compiles that callee, and all it
calls, once more beside its run-time signature: compiled code passes run-time values to
such callees, or inlines them in numba's IR.
"""

from __future__ import annotations

import hashlib
import types
from collections.abc import Callable
from pathlib import Path
from typing import Any

from numba import njit


def inner(fn: Callable[..., Any] | None = None, **options: Any) -> Any:
    """``njit`` for a function called only from compiled code (no Python or C wrapper).

    Usable bare (``@inner``) or with numba options (``@inner(error_model="numpy")``).

    Parameters
    ----------
    fn : callable, optional
        The function to compile (when used bare).
    **options : Any
        Further numba options (``error_model``, ``forceinline``, ``cache``, …).
    """
    opts = {"cache": True, "_nrt": False, "no_cpython_wrapper": True, "no_cfunc_wrapper": True, **options}
    return njit(**opts)(fn) if fn is not None else njit(**opts)


def entry(fn: Callable[..., Any] | None = None, **options: Any) -> Any:
    """``njit`` for a function that Python calls (it keeps the Python wrapper, not the C one).

    Parameters
    ----------
    fn : callable, optional
        The function to compile (when used bare).
    **options : Any
        Further numba options (``nogil``, ``cache``, …).
    """
    opts = {"cache": True, "_nrt": False, "no_cfunc_wrapper": True, **options}
    return njit(**opts)(fn) if fn is not None else njit(**opts)


def _source_digest() -> str:
    """A short digest of every compiled source of the package (engine, control, model, platoon).

    Compiled loops inline functions of other modules, and numba's disk cache checks only
    the file that defines a function: a loop cached before ``plant.py`` changed would keep
    the old plant. Names carrying this digest make every change a new cache entry.
    """
    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha1()
    for sub in ("engine", "control", "model", "platoon"):
        for f in sorted((root / sub).glob("*.py")):
            h.update(f.name.encode())
            h.update(f.read_bytes())
    return h.hexdigest()[:10]


#: Appended to the name of every re-created function (see :func:`rebind`).
SOURCE_DIGEST = _source_digest()


def rebind(fn: Callable[..., object], name: str, *, namespace: dict | None = None,
           **names: object) -> Callable[..., object]:  # fmt: skip
    """A copy of ``fn`` named ``name`` whose globals ``names`` are rebound.

    One source, several compiled specialisations: numba cannot cache a kernel that takes a
    function argument. The distinct name, suffixed with :data:`SOURCE_DIGEST`, keeps their
    on-disk caches apart and fresh.

    Parameters
    ----------
    fn : callable
        A plain Python function (for a numba dispatcher, its ``py_func``).
    name : str
        Distinct per specialisation; the copy's ``__name__`` and ``__qualname__`` are
        ``name`` followed by :data:`SOURCE_DIGEST`.
    namespace : dict, optional
        The copy's globals (shared with other copies that should call each other); by
        default a copy of ``fn``'s module globals.
    **names : object
        Globals to rebind in the copy (the original's other globals are shared by value).

    Returns
    -------
    callable
        The copy, not compiled (wrap it in ``njit``).
    """
    glb = dict(fn.__globals__) if namespace is None else namespace
    glb.update(names)
    qualname = f"{name}_{SOURCE_DIGEST}"
    out = types.FunctionType(fn.__code__, glb, qualname, fn.__defaults__)
    out.__qualname__ = qualname
    return out

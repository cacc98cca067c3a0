"""How the engine is compiled: the numba options its compiled functions share.

Every compiled function of the engine is cached on disk and runs without reference
counting (``_nrt=False``: the bundles passed around are records of many arrays, and
counting each at every call costs more than the arithmetic). A function that only other
compiled code calls is compiled without the wrappers that a call from Python (or through
a C function pointer) needs: for a function taking the batch, unboxing its hundred-odd
arrays from Python objects is about a second of compile time, and the C wrapper another.
"""

from __future__ import annotations

from collections.abc import Callable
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

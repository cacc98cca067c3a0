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

numba's disk cache stamps a function's entry with its defining file only, but compiled
code inlines helpers of other modules (Algorithm 1 of ``platoon/reference.py`` into the
control step, the friction laws of ``model/friction.py`` into the plant): after
an edit of a helper, or a new version of the package, its cached callers would run the
old helper. Here every cached function of the package is stamped instead with
:func:`package_digest`, a digest of all the package's sources, through
:class:`PackageCacheLocator`, put first in numba's locators when this module is imported
(every module of the package that compiles takes ``njit`` from here). Any edit of the
package makes every entry of the package stale: numba compiles it again and overwrites
it, in the folder numba picks anyway (``NUMBA_CACHE_DIR`` or ``__pycache__``).
A user law (a plugin's, or one given to ``register_controller``) lives outside the package:
the kernel that calls it is a copy of the package's loop named after the law
(:func:`law_key`) and stamped with the package digest *and* :func:`source_digest` of the
law's file, set as the copy's ``__platoonlab_source__``; an edit of the package or of the
law's file makes it stale. A law whose source is not a file (typed at a prompt) is compiled
in each process (docs/architecture.md).
"""

from __future__ import annotations

import functools
import hashlib
import os
import types
from collections.abc import Callable
from pathlib import Path
from typing import Any

from numba import njit
from numba.core import caching
from numba.core.caching import _CacheLocator

# Older numba versions name it _CacheImpl.
_CacheImpl = getattr(caching, "CacheImpl", None) or caching._CacheImpl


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


#: The package's folder: every source that compiled code of the package can inline.
PACKAGE_ROOT = Path(__file__).resolve().parents[1]


@functools.cache
def package_digest() -> str:
    """A digest of every source of the package (all ``*.py`` under it: names and bytes).

    Computed once per process (a few milliseconds for the whole package). It is the disk
    cache's validity stamp of every compiled function of the package (see the module).

    Returns
    -------
    str
        A hex SHA-1 digest.
    """
    files = []
    for folder, subs, names in os.walk(PACKAGE_ROOT):
        subs[:] = [d for d in subs if d != "__pycache__"]
        rel = Path(folder).relative_to(PACKAGE_ROOT).as_posix()
        files += [
            (n if rel == "." else f"{rel}/{n}", os.path.join(folder, n)) for n in names if n.endswith(".py")
        ]
    h = hashlib.sha1()
    for rel, path in sorted(files):
        with open(path, "rb", buffering=0) as f:  # unbuffered: half the cost of read_bytes
            h.update(rel.encode() + b"\0" + f.read() + b"\0")
    return h.hexdigest()


def source_digest(fn: Callable[..., Any]) -> str | None:
    """The SHA-256 of the file that defines ``fn`` (a numba dispatcher or a function).

    The source identity of a user law: the disk cache's stamp of its kernel (see the
    module) and what a run folder records of its law. Helpers the law calls from *other*
    files are not covered (keep a law and the functions it calls in one file).

    Parameters
    ----------
    fn : callable
        The law (its ``py_func`` for a dispatcher).

    Returns
    -------
    str or None
        The hex digest, or None when the source is not a readable file.
    """
    code = getattr(getattr(fn, "py_func", fn), "__code__", None)
    path = getattr(code, "co_filename", "")
    try:
        st = os.stat(path)
    except (OSError, ValueError):
        return None
    return _file_digest(os.path.realpath(path), st.st_mtime_ns, st.st_size)


@functools.cache
def _file_digest(path: str, mtime_ns: int, size: int) -> str | None:
    """The digest of ``path`` at that modification time and size (read once per version)."""
    try:
        with open(path, "rb") as f:
            return hashlib.sha256(f.read()).hexdigest()
    except OSError:
        return None


def law_key(fn: Callable[..., Any]) -> str:
    """A name for a user law's kernels: a short digest of its module and name.

    Kernels of different laws get different names (their disk-cache entries apart); a
    new version of a law's file keeps the name and changes the stamp, so its entries are
    overwritten, not piled up. The same file in another folder has the same kernels.

    Parameters
    ----------
    fn : callable
        The law (its ``py_func`` for a dispatcher).
    """
    py = getattr(fn, "py_func", fn)
    ident = f"{py.__module__}:{py.__qualname__}"
    return "law_" + hashlib.sha1(ident.encode()).hexdigest()[:12]


@functools.cache
def _in_package(py_file: str) -> bool:
    """Whether ``py_file`` is a source file of this package (not a plugin, not a placeholder)."""
    if not os.path.isfile(py_file):
        return False
    return Path(os.path.realpath(py_file)).is_relative_to(PACKAGE_ROOT)


class PackageCacheLocator(_CacheLocator):
    """numba's own choice of cache folder for a function of the package, under the package's stamp.

    numba stamps an index with the defining file only; this stamp is
    :func:`package_digest`, so an edit of any source of the package (or a new version of
    it) makes every cached function of the package stale: numba recompiles it, helpers
    it inlines included, and overwrites its entry. The folder, file names and
    disambiguator are those of the locator numba would have picked (``NUMBA_CACHE_DIR``,
    the ``__pycache__`` beside the source, or the user-wide folder).

    Parameters
    ----------
    base : numba.core.caching._CacheLocator
        The locator numba picked for the function.
    source : str
        The :func:`source_digest` of the user law the function calls ("" for none).
    """

    def __init__(self, base: _CacheLocator, source: str = "") -> None:
        self._base = base
        self._source = source

    @property
    def _py_file(self) -> str:
        """The defining file (numba names it when it warns that a function cannot be cached)."""
        return self._base._py_file

    def ensure_cache_path(self) -> None:
        self._base.ensure_cache_path()

    def get_cache_path(self) -> str:
        return self._base.get_cache_path()

    def get_source_stamp(self) -> object:
        return ("platoonlab", package_digest(), self._source)

    def get_disambiguator(self) -> str:
        return self._base.get_disambiguator()

    @classmethod
    def from_function(cls, py_func: Callable[..., Any], py_file: str) -> PackageCacheLocator | None:
        """The locator for ``py_func`` if it is defined in the package, else ``None`` (numba's turn).

        Parameters
        ----------
        py_func : callable
            The Python function numba compiles.
        py_file : str
            The file that defines it.
        """
        if not _in_package(py_file):
            return None
        for other in _LOCATORS:
            if other is not cls:
                base = other.from_function(py_func, py_file)
                if base is not None:
                    return cls(base, getattr(py_func, "__platoonlab_source__", ""))
        return None


#: numba's list of locator classes, tried in order when a cached function is decorated
#: (``NUMBA_CACHE_LOCATOR_CLASSES`` replaces it, this locator included). Every module of
#: the package that compiles imports ``njit`` from here, so this comes first.
_LOCATORS: list = _CacheImpl._locator_classes
_LOCATORS[:] = [PackageCacheLocator, *(c for c in _LOCATORS if c.__qualname__ != "PackageCacheLocator")]


def copy_for(
    f: Callable[..., object], where: str, *, compiler: Callable[..., Any] | None = None, **names: object
) -> Callable[..., object]:
    """A compiled copy of the compiled helper ``f`` for one caller: ``<name>_<where>``.

    A caller that inlines a helper the package also calls from Python (with its wrapper)
    needs a copy of its own: numba's disk cache keys a function by its name and file, not
    by its options, so a same-named copy would share (and overwrite) the original's entry.

    Parameters
    ----------
    f : numba dispatcher
        The helper.
    where : str
        The caller's suffix (``in_step``, ``in_point``, ``in_record``).
    compiler : callable, optional
        What compiles the copy (default: :func:`inner` with ``forceinline=True``).
    **names : object
        Globals of the copy rebound (the copies of the helpers it calls).
    """
    py = f.py_func  # type: ignore[attr-defined]
    copy = rebind(py, f"{py.__name__}_{where}", **names)
    return (compiler or inner(forceinline=True))(copy)


def rebind(
    fn: Callable[..., object], name: str, *, namespace: dict | None = None, **names: object
) -> Callable[..., object]:
    """A copy of ``fn`` named ``name`` whose globals ``names`` are rebound.

    One source, several compiled specialisations: numba cannot cache a kernel that takes a
    function argument. The distinct name keeps their on-disk caches apart; the package's
    stamp (:class:`PackageCacheLocator`) keeps them fresh.

    Parameters
    ----------
    fn : callable
        A plain Python function (for a numba dispatcher, its ``py_func``).
    name : str
        Distinct per specialisation: the copy's ``__name__`` and ``__qualname__``.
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
    out = types.FunctionType(fn.__code__, glb, name, fn.__defaults__)
    out.__qualname__ = name
    return out

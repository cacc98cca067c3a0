"""Vector math over blocks of worlds: glibc's libmvec where the platform has it, else libm.

The plant evaluates sin, cos and tanh for every world of a block at once
(:mod:`platoonlab.engine.plant`). On Linux with glibc ≥ 2.35 these go to libmvec's SIMD
variants (``_ZGVeN8v_sin`` with AVX-512, ``_ZGVdN4v_sin`` with AVX2), called through a
small numba intrinsic on ``WIDTH`` contiguous doubles; elsewhere, or when
``PLATOONLAB_SCALAR_MATH=1`` is set, :data:`SCALAR` selects the scalar loop over
:func:`math.sin` etc. Blocks are padded to a multiple of :data:`LANES`, so each world goes
through the same vector function whatever the batch it is in.

libmvec is accurate to a few ulp, libm to < 1 ulp: the two paths agree to rounding in
each call; see ``docs/model.md`` (integration) for what that means for chaotic runs.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import math
import os
from collections.abc import Callable

import numpy as np
from llvmlite import binding as llvm
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

#: Lanes every block is padded to (the widest vector variant used, 8 doubles).
LANES = 16


def _cpu_flags() -> set[str]:
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as f:
            for line in f:
                if line.startswith("flags"):
                    return set(line.split(":", 1)[1].split())
    except OSError:
        pass
    return set()


def _detect() -> tuple[int, str]:
    """(vector width, libmvec ISA letter), or (0, "") when no vector library is usable."""
    if os.environ.get("PLATOONLAB_SCALAR_MATH", "") not in ("", "0"):
        return 0, ""
    name = ctypes.util.find_library("mvec")
    if not name:
        return 0, ""
    try:
        lib = ctypes.CDLL(name, mode=ctypes.RTLD_GLOBAL)
    except OSError:
        return 0, ""
    flags = _cpu_flags()
    if "avx512f" in flags:
        width, isa = 8, "e"
    elif "avx2" in flags:
        width, isa = 4, "d"
    else:
        return 0, ""
    for fn in ("sin", "cos", "tanh"):
        if not hasattr(lib, f"_ZGV{isa}N{width}v_{fn}"):
            return 0, ""
    llvm.load_library_permanently(name)
    return width, isa


WIDTH, _ISA = _detect()
#: True when the scalar path is used (no libmvec, no AVX2, or forced by the environment).
SCALAR = WIDTH == 0


def _vector_call(fn: str) -> Callable[..., None]:
    """An intrinsic ``call(a, src, dst)``: a[dst:dst+WIDTH] = fn(a[src:src+WIDTH]) via libmvec."""
    width = max(WIDTH, 1)
    symbol = f"_ZGV{_ISA}N{width}v_{fn}"

    @intrinsic
    def call(typingctx, a, src, dst):  # noqa: ANN001, ANN202, ARG001
        sig = types.void(a, types.intp, types.intp)

        def codegen(context, builder, signature, args):  # noqa: ANN001, ANN202, ARG001
            arr = context.make_array(signature.args[0])(context, builder, args[0])
            vty = ir.VectorType(ir.DoubleType(), width)
            src_ptr = builder.bitcast(builder.gep(arr.data, [args[1]]), vty.as_pointer())
            dst_ptr = builder.bitcast(builder.gep(arr.data, [args[2]]), vty.as_pointer())
            vec = builder.load(src_ptr, align=8)
            f = cgutils.get_or_insert_function(builder.module, ir.FunctionType(vty, [vty]), symbol)
            builder.store(builder.call(f, [vec]), dst_ptr, align=8)
            return context.get_dummy_value()

        return sig, codegen

    return call


_vsin = _vector_call("sin")
_vcos = _vector_call("cos")
_vtanh = _vector_call("tanh")
_W = max(WIDTH, 1)


@njit(cache=True, inline="always")
def vsin(a: np.ndarray, src: int, dst: int) -> None:
    """``a[dst:dst+LANES] = sin(a[src:src+LANES])`` with libmvec.

    Parameters
    ----------
    a : ndarray
        A float64 vector (the plant's scratch); the two ranges must not overlap partly.
    src, dst : int
        Offsets of the input and the output range, each :data:`LANES` values.
    """
    for i in range(0, LANES, _W):
        _vsin(a, src + i, dst + i)


@njit(cache=True, inline="always")
def vcos(a: np.ndarray, src: int, dst: int) -> None:
    """``a[dst:dst+LANES] = cos(a[src:src+LANES])`` with libmvec.

    Parameters
    ----------
    a : ndarray
        A float64 vector (the plant's scratch); the two ranges must not overlap partly.
    src, dst : int
        Offsets of the input and the output range, each :data:`LANES` values.
    """
    for i in range(0, LANES, _W):
        _vcos(a, src + i, dst + i)


@njit(cache=True, inline="always")
def vtanh(a: np.ndarray, src: int, dst: int) -> None:
    """``a[dst:dst+LANES] = tanh(a[src:src+LANES])`` with libmvec.

    Parameters
    ----------
    a : ndarray
        A float64 vector (the plant's scratch); the two ranges must not overlap partly.
    src, dst : int
        Offsets of the input and the output range, each :data:`LANES` values.
    """
    for i in range(0, LANES, _W):
        _vtanh(a, src + i, dst + i)


@njit(cache=True, inline="always")
def ssin(a: np.ndarray, src: int, dst: int) -> None:
    """``a[dst:dst+LANES] = sin(a[src:src+LANES])`` with libm.

    Parameters
    ----------
    a : ndarray
        A float64 vector (the plant's scratch); the two ranges must not overlap partly.
    src, dst : int
        Offsets of the input and the output range, each :data:`LANES` values.
    """
    for i in range(LANES):
        a[dst + i] = math.sin(a[src + i])


@njit(cache=True, inline="always")
def scos(a: np.ndarray, src: int, dst: int) -> None:
    """``a[dst:dst+LANES] = cos(a[src:src+LANES])`` with libm.

    Parameters
    ----------
    a : ndarray
        A float64 vector (the plant's scratch); the two ranges must not overlap partly.
    src, dst : int
        Offsets of the input and the output range, each :data:`LANES` values.
    """
    for i in range(LANES):
        a[dst + i] = math.cos(a[src + i])


@njit(cache=True, inline="always")
def stanh(a: np.ndarray, src: int, dst: int) -> None:
    """``a[dst:dst+LANES] = tanh(a[src:src+LANES])`` with libm.

    Parameters
    ----------
    a : ndarray
        A float64 vector (the plant's scratch); the two ranges must not overlap partly.
    src, dst : int
        Offsets of the input and the output range, each :data:`LANES` values.
    """
    for i in range(LANES):
        a[dst + i] = math.tanh(a[src + i])


def padded(n: int) -> int:
    """``n`` rounded up to a multiple of :data:`LANES`.

    Parameters
    ----------
    n : int
        A number of worlds.
    """
    return -(-n // LANES) * LANES

"""Vector math over blocks of worlds: glibc's libmvec where the platform has it, else libm.

The plant (:mod:`platoonlab.engine.plant`) is a loop over the worlds of a block whose body
is plain scalar code; the compiler vectorizes it, worlds across the vector lanes. What it
cannot vectorize on its own are calls to sin, cos and tanh: :func:`vsin`, :func:`vcos` and
:func:`vtanh` are scalar functions that carry the vector function ABI's
``vector-function-abi-variant`` attribute, which tells LLVM's loop vectorizer that glibc's
libmvec has 2-, 4- (and with AVX-512 8-) lane versions (``_ZGVdN4v_sin`` and so on). A
vectorized loop then calls those; a loop that is not vectorized (a block of one world)
calls libm through the scalar body.

libmvec is used on Linux with glibc ≥ 2.35 on CPUs with AVX2 or AVX-512; elsewhere, or when
``PLATOONLAB_SCALAR_MATH=1`` is set, :data:`SCALAR` is true and the plant is compiled with
:func:`math.sin` etc. instead. libmvec is accurate to a few ulp, libm to < 1 ulp: the two
paths agree to rounding in each call; ``docs/model.md`` §10.4 says what that means for
chaotic runs. Blocks are padded to :data:`LANES` worlds, so a world goes through the same
vector function whatever the batch it is in.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import math
import os
from collections.abc import Callable

from llvmlite import binding as llvm
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

#: Worlds per block (a multiple of every vector width used).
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


#: libmvec's ISA letters and lane counts, widest last: SSE4 (b), AVX2 (d), AVX-512 (e).
_VARIANTS = {"d": (("b", 2), ("d", 4)), "e": (("b", 2), ("d", 4), ("e", 8))}


def _detect() -> tuple[int, str]:
    """(widest vector width, libmvec ISA letter), or (0, "") when no vector library is usable."""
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
        isa = "e"
    elif "avx2" in flags:
        isa = "d"
    else:
        return 0, ""
    for fn in ("sin", "cos", "tanh"):
        for letter, n in _VARIANTS[isa]:
            if not hasattr(lib, f"_ZGV{letter}N{n}v_{fn}"):
                return 0, ""
    llvm.load_library_permanently(name)
    return _VARIANTS[isa][-1][1], isa


WIDTH, _ISA = _detect()
#: True when the scalar path is used (no libmvec, no AVX2, or forced by the environment).
SCALAR = WIDTH == 0


#: Attributes of the math functions' declarations: no side effect, no memory access.
_PURE = ("nounwind", "willreturn", "memory(none)")


def _vectorizable(fn: str) -> Callable[[float], float]:
    """A scalar ``fn(x)`` (libm) that LLVM's loop vectorizer may replace by libmvec's variants.

    The call goes to a small wrapper ``platoonlab_vm_<fn>`` around libm's function (a name
    LLVM does not treat as the math built-in, which it would turn into an intrinsic and
    scalarize again), marked free of side effects and tagged with the vector variants; the
    variants' declarations are kept alive by weak globals until the vectorizer has run.
    """
    wrapper = f"platoonlab_vm_{fn}"

    @intrinsic
    def call(typingctx, x):  # noqa: ANN001, ANN202, ARG001
        sig = types.float64(types.float64)

        def codegen(context, builder, signature, args):  # noqa: ANN001, ANN202, ARG001
            mod = builder.module
            d = ir.DoubleType()
            w = mod.globals.get(wrapper)
            if w is None:
                base = cgutils.get_or_insert_function(mod, ir.FunctionType(d, [d]), fn)
                w = ir.Function(mod, ir.FunctionType(d, [d]), wrapper)
                w.linkage = "linkonce_odr"
                body = ir.IRBuilder(w.append_basic_block())
                body.ret(body.call(base, w.args))
                tags = []
                for letter, n in _VARIANTS.get(_ISA, ()):
                    name = f"_ZGV{letter}N{n}v_{fn}"
                    vty = ir.VectorType(d, n)
                    vf = cgutils.get_or_insert_function(mod, ir.FunctionType(vty, [vty]), name)
                    # Pure, like the scalar function: a vector call whose result is not used
                    # (tanh in the period that takes it as its sign) is then deleted.
                    for a in _PURE:
                        set.add(vf.attributes, a)
                    keep = ir.GlobalVariable(mod, vf.type, f"platoonlab_keep_{name}")
                    keep.linkage = "weak"
                    keep.initializer = vf
                    tags.append(f"_ZGV_LLVM_N{n}v_{wrapper}({name})")
                attrs = ["noinline", *_PURE]
                if tags:
                    attrs.append('"vector-function-abi-variant"="' + ",".join(tags) + '"')
                for a in attrs:
                    # String attributes are not in llvmlite's list of known ones: add as is.
                    set.add(w.attributes, a)
            return builder.call(w, args)

        return sig, codegen

    return call


@intrinsic
def wide_vectors(typingctx):  # noqa: ANN001, ANN201, ARG001
    """Let the vectorizer use the full register width in the function that calls this.

    LLVM's tuning for recent x86 server cores prefers 256-bit vectors even where AVX-512
    is present; the world loops are pure arithmetic that runs about 1.5× faster with
    512-bit ones. The call marks its caller's LLVM function with
    ``"prefer-vector-width"="512"`` (a no-op without AVX-512) and emits no code.
    """

    def codegen(context, builder, signature, args):  # noqa: ANN001, ANN202, ARG001
        if _ISA == "e":
            set.add(builder.function.attributes, '"prefer-vector-width"="512"')
        return context.get_dummy_value()

    return types.none(), codegen


#: sin, cos, tanh for the plant's world loops: libmvec in vectorized loops, else libm.
vsin = _vectorizable("sin")
vcos = _vectorizable("cos")
vtanh = _vectorizable("tanh")
#: The scalar path's functions, under the names the plant binds (libm through numba).
ssin, scos, stanh = math.sin, math.cos, math.tanh


def padded(n: int) -> int:
    """``n`` rounded up to a multiple of :data:`LANES`.

    Parameters
    ----------
    n : int
        A number of worlds.
    """
    return -(-n // LANES) * LANES

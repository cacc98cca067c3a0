"""The plant's period without tanh changes no bit.

Away from bumps and with every wheel rolling fast, the block plant takes tanh(v_j/ε) as
its sign (``docs/model.md`` §3.1: the friction is then exactly μN sign(v_j) + c v_j), and
runs the period again with tanh if any evaluated argument was below ``SATURATED``. That is
exact only because libm's and libmvec's tanh are exactly ±1 there: checked first, on
this machine; then whole batches with the shortcut against the same batches without it.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from numba import njit

from platoonlab.engine import embedded, plant_variant, scratch, vecmath
from platoonlab.scenario import builtin
from platoonlab.scenario.compile import compile_scenario

VTANH = vecmath.vtanh


@njit(error_model="numpy")
def _vector_tanh(x: np.ndarray, out: np.ndarray) -> None:
    vecmath.wide_vectors()
    for i in range(x.shape[0]):
        out[i] = VTANH(x[i])


def test_tanh_is_exactly_one_where_the_plant_says_so() -> None:
    rng = np.random.default_rng(5)
    x = np.concatenate(
        [
            np.linspace(scratch.SATURATED, 60.0, 200_001),
            scratch.SATURATED + rng.exponential(100.0, 100_000),
            [1e300, np.inf],
        ]
    )
    x = np.concatenate([x, -x])
    assert all(math.tanh(v) == math.copysign(1.0, v) for v in x[::97])
    if not vecmath.SCALAR:
        out = np.empty_like(x)
        _vector_tanh(x, out)
        assert np.array_equal(out, np.sign(x))
    # Just below, it is not: the threshold is not arbitrary.
    assert math.tanh(18.0) != 1.0


def _batch(name: str, n: int, sharp: bool, scalar: bool):  # noqa: ANN202
    w = compile_scenario(builtin(name))
    ctrl = [w.controller("proposed")] * n
    eb = embedded.EmbeddedBatch([w] * n, ctrl, log=True, scalar_math=scalar, shortcut=sharp)
    eb.advance()
    return eb.results(raise_on_divergence=False)


@pytest.mark.parametrize("scalar", [False, True])
def test_batches_with_and_without_the_shortcut_are_bit_equal(scalar: bool) -> None:
    a = _batch("paper-short", vecmath.LANES, True, scalar)
    b = _batch("paper-short", vecmath.LANES, False, scalar)
    for ra, rb in zip(a, b, strict=True):
        assert np.array_equal(ra.log, rb.log, equal_nan=True)
        assert np.array_equal(ra.acc, rb.acc)


def test_the_shortcut_runs_and_is_undone_where_a_wheel_is_slow() -> None:
    v = plant_variant.variant(vecmath.LANES, vecmath.SCALAR, 4, 2)
    load_world, load_robot, advance = v.load_world, v.load_robot, v.advance
    start_sharp, restore_if_slow = v.start_sharp, v.restore_if_slow

    # The variant's functions are callable from compiled code only.
    @njit
    def load(s, b, across):  # noqa: ANN001, ANN202
        load_world(s, 0, across, b.arena)
        load_robot(s, 0, 0, across, b.state, b.robots, b.mem.tq_r, b.mem.tq_l, b.arena.gravity)

    @njit
    def period(s, b, sharp, across):  # noqa: ANN001, ANN202
        tm = b.timing
        advance(s, 0, across, False, sharp, 0.0, tm.dt, 0, tm.n_sub, False, 0, b.dist)

    @njit
    def try_sharp(s):  # noqa: ANN001, ANN202
        return start_sharp(s)

    @njit
    def undo(s):  # noqa: ANN001, ANN202
        return restore_if_slow(s)

    w = compile_scenario(builtin("paper-short"))
    eb = embedded.EmbeddedBatch([w] * vecmath.LANES, [w.controller("proposed")] * vecmath.LANES)
    eb.advance(200)  # cruising at about 2 m/s
    b = eb.batch
    lay = scratch.layout(vecmath.LANES, 4, 2)
    rows = slice(lay["X"], lay["OMEGA"] + vecmath.LANES)
    s = np.zeros(v.nscratch)
    load(s, b, 0)
    start = s[rows].copy()
    smooth = s.copy()
    period(smooth, b, False, 0)
    assert try_sharp(s)
    period(s, b, True, 0)
    assert not undo(s)  # every tanh was ±1: the sharp period stands …
    assert np.array_equal(s[rows], smooth[rows])  # … with the same bits
    assert not np.array_equal(s[rows], start)
    # One world at rest: not tried; forced anyway, flagged and undone.
    s2 = np.zeros(v.nscratch)
    load(s2, b, 0)
    s2[lay["V"] + 3] = 0.0
    s2[lay["OMEGA"] + 3] = 0.0
    assert not try_sharp(s2)
    s2[lay["X_START"] : lay["X_START"] + 5 * vecmath.LANES] = s2[rows]
    before = s2[rows].copy()
    period(s2, b, True, 0)
    flags = s2[lay["SLOW_WHEEL"] : lay["SLOW_WHEEL"] + vecmath.LANES]
    assert flags[3] == 1.0 and flags.sum() == 1.0
    assert undo(s2)
    assert np.array_equal(s2[rows], before)


_MATH_CALLS = """
import json, re, sys
import numpy as np
from numba import njit
from platoonlab.engine import plant_variant
lanes, scalar = int(sys.argv[1]), sys.argv[2] == "1"
v = plant_variant.variant(lanes, scalar, 4, 2)
step = v.advance.py_func.__globals__["step"]
call = njit(lambda s, near, sharp: step(s, 0.001, near, sharp))
call(np.zeros(v.nscratch), False, False)
ir = next(iter(step.overloads.values())).library.get_llvm_str()
names = re.findall(r"call [^\\n]*@([\\w.]+)\\(", ir)
count = {f: sum(1 for n in names if re.search(rf"(^|_|\\.){f}(\\.|$)", n)) for f in ("sin", "tanh")}
print(json.dumps(count))
"""


def _math_calls(lanes: int, scalar: bool, cache: Path) -> dict[str, int]:
    """Calls to sin and tanh (libmvec or LLVM intrinsic) in a plant variant's compiled step.

    Compiled in a fresh process on an empty cache: a step loaded from numba's disk cache
    has no LLVM IR to read.
    """
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    out = subprocess.run(
        [sys.executable, "-c", _MATH_CALLS, str(lanes), "1" if scalar else "0"],
        env=env,
        capture_output=True,
        text=True,
        check=True,
        timeout=300,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("scalar", [False, True])
def test_the_period_without_tanh_calls_no_tanh(scalar: bool, tmp_path: Path) -> None:
    """Of the step's three copies of the world loop only two evaluate tanh.

    Each copy takes one sin per RK4 stage, the two with tanh one tanh per wheel (two) and
    stage: 3·tanh = 4·sin. On the vector path the calls go to libmvec, whose declarations
    must say that they are pure, or the unused tanh of the third copy stays in it.
    """
    if not scalar and vecmath.SCALAR:
        pytest.skip("no vector math on this machine")
    calls = _math_calls(vecmath.LANES, scalar, tmp_path / "numba")
    assert calls["sin"] > 0
    assert 3 * calls["tanh"] == 4 * calls["sin"], calls

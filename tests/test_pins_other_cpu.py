"""The pins hold where glibc picks other math kernels, as it does on another x86-64 CPU.

glibc chooses its libm (and MuJoCo's) sin, cos, exp … by the CPU's features at load time;
an Intel and an AMD machine of one instruction set can take different ones, which round
differently in the last bit. ``GLIBC_TUNABLES=glibc.cpu.hwcaps=-FMA,-AVX2,-AVX512F`` makes
this machine take the kernels of a CPU without FMA, AVX2 and AVX-512: measured, that moves
the paper's fingerprints by 1e-12 to 1e-11 relative, about what an Intel Xeon and an AMD
EPYC differ by. The measured tolerances (docs/model.md §12.5) must absorb it, for a
well-conditioned pin and for an ensemble pin alike.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent

SCRIPT = """
import json, sys
sys.path.insert(0, {tests!r})
import pin_builtins as pb
import test_builtin_pins as t
out = {{}}
for engine, key in {keys!r}:
    name, ctrl = key.split("/")
    want = t.PINS[engine][key]
    world = t._world(engine, name)
    if want["mode"] == "exact":
        got = pb.fingerprint(*pb.run(world, ctrl, engine))
        out[engine + "/" + key] = pb.relative_change(got, want, engine)
    t.check(engine, key)
print(json.dumps(out))
"""


def _keys() -> list[tuple[str, str]]:
    keys = [("embedded", "paper/standard"), ("embedded", "paper/proposed")]
    keys.append(("embedded", "paper-index/proposed"))  # an ensemble pin
    try:
        import mujoco  # noqa: F401

        keys += [("mujoco", "paper-short/standard"), ("mujoco", "paper-short/proposed")]
    except ImportError:
        pass
    return keys


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="GLIBC_TUNABLES is glibc's")
def test_pins_hold_with_another_cpus_math_kernels() -> None:
    env = dict(os.environ, GLIBC_TUNABLES="glibc.cpu.hwcaps=-FMA,-AVX2,-AVX512F")
    proc = subprocess.run(
        [sys.executable, "-c", SCRIPT.format(tests=str(TESTS), keys=_keys())],
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    moved = json.loads(proc.stdout.strip().splitlines()[-1])
    # The emulation does move the bits (else it would test nothing) …
    assert max(max(v.values()) for v in moved.values()) > 0.0, moved

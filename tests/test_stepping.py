"""The step API: a Python controller in the loop of the shared control step."""

from __future__ import annotations

import math

import numpy as np
import pytest

from platoonlab.engine import embedded
from platoonlab.engine.stepping import StepBatch
from platoonlab.errors import SimulationDiverged
from platoonlab.metrics import summarize
from platoonlab.scenario import builtin
from platoonlab.scenario.compile import compile_scenario


def _leaves(x: object, pre: str = ""):  # noqa: ANN202
    if isinstance(x, dict):
        for k, v in x.items():
            yield from _leaves(v, f"{pre}.{k}")
    elif isinstance(x, list):
        for i, v in enumerate(x):
            yield from _leaves(v, f"{pre}[{i}]")
    elif isinstance(x, int | float) and not isinstance(x, bool):
        yield pre, float(x)


def worst_relative(a: dict, b: dict) -> tuple[float, str]:
    """The largest relative difference between two metric trees (same keys)."""
    la, lb = dict(_leaves(a)), dict(_leaves(b))
    assert la.keys() == lb.keys()
    out = (0.0, "")
    for k, x in la.items():
        y = lb[k]
        if (math.isnan(x) and math.isnan(y)) or x == y:
            continue
        out = max(out, (abs(x - y) / max(abs(x), abs(y)), k))
    return out


class PythonStandardASMC:
    """The standard ASMC (docs/model.md §7.6) in numpy, for every world and robot at once."""

    def __init__(self, p: np.ndarray, z0: np.ndarray, shape: tuple[int, int], dt: float) -> None:
        self.p, self.dt = p, dt
        self.z = np.tile(z0, (*shape, 1))

    def __call__(self, inp: np.ndarray) -> tuple[np.ndarray, ...]:
        p, z, dt = self.p, self.z, self.dt
        ev, ew = inp[..., 0], inp[..., 1]
        sv, sw = ev + p[0] * z[..., 0], ew + p[1] * z[..., 1]
        f = -p[2] * sv - z[..., 2] * np.clip(sv / p[4], -1.0, 1.0)
        tau = -p[3] * sw - z[..., 3] * np.clip(sw / p[5], -1.0, 1.0)
        diag = np.stack([sv, sw, z[..., 2], z[..., 3]], -1)
        used = z.copy()

        def adapt(k: np.ndarray, drive: np.ndarray, alpha: float) -> np.ndarray:
            d = math.exp(-alpha * dt)
            return np.maximum(p[9], k * d + drive / alpha * (1.0 - d))

        z[..., 2] = adapt(z[..., 2], np.abs(sv), p[6])
        z[..., 3] = adapt(z[..., 3], np.abs(sw), p[7])
        z[..., 0] += ev * dt
        z[..., 1] += ew * dt
        return f, tau, diag, used


@pytest.fixture(scope="module")
def world():  # noqa: ANN201
    return compile_scenario(builtin("paper-short"))


def test_python_standard_asmc_matches_the_compiled_law(world) -> None:  # noqa: ANN001
    c = world.controller("standard")
    ref = embedded.run(world, c, log=True)
    sb = StepBatch([world], name="standard", state_names=c.state_names, log=True)
    law = PythonStandardASMC(c.params, c.state0, (1, world.n_robots), sb.period)
    while not sb.done:
        f, tau, diag, used = law(sb.inp)
        sb.step(f, tau, diag=diag, state=used)
    res = sb.results()[0]
    err, where = worst_relative(summarize(ref), summarize(res))
    assert err <= 1e-9, where
    np.testing.assert_allclose(res.log, ref.log, rtol=1e-9, atol=1e-12)
    # The check can fail: a slightly different gain moves the metrics well beyond 1e-9.
    sb2 = StepBatch([world], name="standard", log=False)
    p = c.params.copy()
    p[2] *= 1.001
    law2 = PythonStandardASMC(p, c.state0, (1, world.n_robots), sb2.period)
    while not sb2.done:
        f, tau, _, _ = law2(sb2.inp)
        sb2.step(f, tau)
    assert worst_relative(summarize(ref), summarize(sb2.results()[0]))[0] > 1e-6


def test_batch_of_worlds_equals_single_worlds_and_wheel_torques(world) -> None:  # noqa: ANN001
    """Two worlds in one StepBatch give each world's own run; wheel torques are held as given."""
    sb = StepBatch([world, world], log=False)
    sb1 = StepBatch([world], log=False)
    R = world.n_robots
    rng = np.random.default_rng(3)
    for _ in range(50):
        u = rng.uniform(-0.05, 0.05, (2, R, 2))
        sb.step(u[..., 0], u[..., 1], wheels=True)
        sb1.step(u[:1, :, 0], u[:1, :, 1], wheels=True)
    np.testing.assert_array_equal(sb.obs[0], sb1.obs[0])
    assert not np.array_equal(sb.obs[0], sb.obs[1])
    assert np.array_equal(sb.batch.mem.tq_r[:, 0], u[0, :, 0])
    big = np.full((1, R), 1e6)
    sb1.step(big, -big, wheels=True)
    assert np.array_equal(sb1.batch.mem.tq_r[:, 0], sb1.batch.robots.torque_limit[:, 0])
    sb1.reset()
    assert sb1.k == 0 and sb1.alive.all()


def test_divergence_stops_a_world(world) -> None:  # noqa: ANN001
    sb = StepBatch([world], log=False)
    R = world.n_robots
    lim = np.full((1, R), 1e3)
    while sb.alive[0] and not sb.done:
        sb.step(lim, lim, wheels=True)  # full torque forward: leaves the path
    assert not sb.alive[0]
    with pytest.raises(SimulationDiverged):
        sb.results()
    res = sb.results(raise_on_divergence=False)[0]
    cause, robot, sample = res.extra["diverged"]
    assert sample == sb.k and cause > 0  # observed diverged at the instant after the last step


def test_the_engine_starts_without_pandas() -> None:
    """Stepping a batch needs numpy and numba only: pandas (0.3–0.4 s) loads with the first table."""
    import subprocess
    import sys

    code = (
        "import sys; import platoonlab.engine.embedded, platoonlab.engine.stepping, "
        "platoonlab.scenario.compile; print(sorted(m for m in ('pandas', 'pyarrow', 'matplotlib') "
        "if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"

"""A law whose output is not finite stops its run with that cause, on both engines.

A plugin law that returns NaN (or an infinite force) was clipped to the torque limit and
ran until a robot passed the speed limit, so the divergence record blamed a runaway
robot. The control step now checks the law's output (F, τ and its diagnostics) at the
instant the law returns it (docs/model.md §9.10): the record names the controller's
output, the robot and t_k, and the series kept (t < t_k) are finite.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import scenario_dict, world_from
from numba import njit

from platoonlab.control.base import DynamicController
from platoonlab.engine.outcome import divergence_record, run_keeping_divergence

#: The bad law returns its bad value from this control sample on.
BAD_FROM = 12


@njit(cache=False)
def _bad_after(p, z, inp, dt, out):  # noqa: ANN001, ANN202
    """A PD law on (e_v, e_ω) until sample BAD_FROM of the robot p[2], then p[3] as F."""
    out[0] = -p[0] * inp[0]
    out[1] = -p[1] * inp[1]
    out[2] = inp[0]
    out[3] = inp[1]
    out[4] = 0.0
    out[5] = 0.0
    if z[0] >= p[2]:
        out[int(p[4])] = p[3]
    z[0] += 1.0


def _controller(bad: float, slot: int = 0) -> DynamicController:
    return DynamicController(
        name="bad",
        kind="bad_law",
        law=_bad_after,
        params=np.array([20.0, 2.0, float(BAD_FROM), bad, float(slot)]),
        state0=np.zeros(1),
        state_names=("samples",),
    )


@pytest.fixture(scope="module")
def world():  # noqa: ANN201
    return world_from(scenario_dict("paper-short", timing__duration=0.5, timing__steady_after=0.1))


@pytest.mark.parametrize(
    ("bad", "slot", "words"),
    [
        (math.nan, 0, "the controller's torque output is not finite (NaN)"),
        (math.nan, 1, "the controller's torque output is not finite (NaN)"),
        (-math.inf, 0, "the controller's torque output is not finite (infinite)"),
        (math.inf, 4, "the controller's diagnostics (s_v, s_ω, ρ_v, ρ_ω) are not finite"),
    ],
)
def test_a_law_returning_nan_is_the_cause(world, bad: float, slot: int, words: str) -> None:  # noqa: ANN001
    res, err = run_keeping_divergence(world, _controller(bad, slot))
    assert err is not None
    rec = divergence_record(err)
    Tc = world.scenario.timing.control_period
    # The leader's law is the first to run at t_k: it is the robot named, at t_k itself.
    assert rec["status"] == "diverged" and rec["robot"] == world.names[0]
    assert rec["time_s"] == pytest.approx(BAD_FROM * Tc)
    assert rec["cause"] == words, rec
    assert "runaway" not in rec["message"]
    # The samples before t_k are kept, every value of them finite.
    assert res.log.shape[1] == BAD_FROM
    assert np.isfinite(res.log).all()


def test_the_mujoco_engine_reports_the_same(world) -> None:  # noqa: ANN001
    pytest.importorskip("mujoco")
    res, err = run_keeping_divergence(world, _controller(math.nan), engine="mujoco")
    rec = divergence_record(err)
    Tc = world.scenario.timing.control_period
    assert rec["cause"] == "the controller's torque output is not finite (NaN)", rec
    assert rec["robot"] == world.names[0] and rec["time_s"] == pytest.approx(BAD_FROM * Tc)
    assert res.log.shape[1] == BAD_FROM and np.isfinite(res.log).all()


def test_a_python_policy_returning_nan_is_the_cause(world) -> None:  # noqa: ANN001
    """The step API (Python policies, the Gymnasium env) checks the actuation it is given."""
    import platoonlab as pl
    from platoonlab.engine.embedded import diverged_error
    from platoonlab.engine.layout import STATUS_SAMPLE

    def policy(x):  # noqa: ANN001, ANN202
        f = -20.0 * x["e_v"]
        return (np.full_like(f, np.nan) if x.k >= BAD_FROM else f), -2.0 * x["e_omega"]

    res = pl.run_policy(world, policy)
    status = res.extra["diverged"]
    err = diverged_error(world, status, world.scenario.timing.control_period)
    assert err.cause == "the controller's torque output is not finite (NaN)"
    assert int(status[STATUS_SAMPLE]) == BAD_FROM and err.robot == world.names[0]

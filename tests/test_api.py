"""The top-level API: ``import platoonlab as pl``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import platoonlab as pl
from platoonlab.engine.batch import NOBS
from platoonlab.errors import ScenarioError


@pytest.fixture(scope="module")
def short():  # noqa: ANN201
    d = pl.load_scenario("paper-short").scenario.model_dump(mode="json", exclude_none=True)
    d["timing"].update(duration=1.0, steady_after=0.5)
    return pl.load_scenario(d)


def test_run_names_and_python_policy_agree(short, tmp_path: Path) -> None:  # noqa: ANN001
    """The compiled constant law and the same constant as a Python policy give one result."""
    d = short.scenario.model_dump(mode="json", exclude_none=True)
    d["controllers"]["const"] = {"type": "constant", "force": 0.4, "torque": 0.01}
    world = pl.load_scenario(d)
    R = world.n_robots
    res = pl.run(world, controllers={"const": "const", "py": lambda x: (np.full(R, 0.4), np.full(R, 0.01))})
    m = res.metrics["controllers"]
    assert m["const"]["robots"] == m["py"]["robots"]
    assert set(res.frame["controller"]) == {"const", "py"} and len(res.frame) == 2 * R * 101
    assert list(res.tables["table1_tracking"].columns)
    out = res.write(tmp_path / "run", figures=False)
    back = pl.load_run(out)
    assert back.kind == "run" and back.metrics["controllers"]["py"]["robots"] == m["py"]["robots"]
    assert back.frame is not None and len(back.frame) == len(res.frame)
    assert back.scenario is not None and "table1_tracking" in back.tables


def test_policy_sees_named_observations(short) -> None:  # noqa: ANN001
    seen = []

    def pol(x: pl.PolicyInput) -> tuple[np.ndarray, np.ndarray]:
        seen.append((x.k, x["gap_error"].copy(), x["e_v"].copy()))
        return -10.0 * x["e_v"], -2.0 * x["e_omega"]

    pl.run(short, controllers=pol)
    assert [k for k, *_ in seen] == list(range(101))
    assert seen[0][1][0] == 0.0 and np.all(np.isfinite(np.array([g for _, g, _ in seen])))
    with pytest.raises(KeyError, match="friction|accepted"):
        pl.PolicyInput(0, 0.0, 0.01, np.zeros((1, 8)), np.zeros((1, NOBS)))["mu"]


def test_load_run_refuses_a_plain_folder(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="no platoonlab output"):
        pl.load_run(tmp_path)
    with pytest.raises(ScenarioError, match="not a folder"):
        pl.load_run(tmp_path / "nope")


def test_a_diverging_policy_is_reported_not_raised(short) -> None:  # noqa: ANN001
    from platoonlab.errors import DivergedWarning

    R = short.n_robots
    full = {"full": lambda x: {"tau_r": np.full(R, 1e3), "tau_l": np.full(R, 1e3)}}
    with pytest.warns(DivergedWarning, match="full: .*cover t <"):
        res = pl.run(short, controllers=full)
    assert res.metrics["status"] == "diverged" and res.metrics["runs"]["full"]["status"] == "diverged"
    assert "full" in res.diverged and len(res.runs["full"].t) < 101

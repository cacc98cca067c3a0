"""A scenario fuzzer: valid but extreme overrides through ``platoonlab run``, in-process.

Each example draws, within what the schema accepts (:mod:`platoonlab.scenario.schema`),
robot overrides (mass, inertia, wheel radius, half track, payload), the initial adaptive
gains K̂(0), the sliding laws' ε, φ, Λ and α, the friction μ and c of the ground and
its zones, on a run of a few control periods. Every example must end with exit 0 or 3
(2 only for a scenario the loader refuses), one clean message and no traceback; a
completed run (exit 0) holds only finite values in its time series, and a diverged
one (exit 3) names robot, time and cause in ``metrics.json`` and keeps its samples
(docs/model.md §9.10). The budget is fixed and the search derandomized, so CI runs the
same examples every time; the regression tests below pin the cases it found.
"""

from __future__ import annotations

import json
import math
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest
import tomli_w
from hostile import invoke, tiny_scenario
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

#: The largest finite float: what a positive field of the schema accepts at most.
FMAX = sys.float_info.max
#: Sliding-law fields drawn per controller type (K̂(0) is drawn for every gain).
SLIDING = ("phi_v", "phi_w", "lambda_v", "lambda_w", "eps_v", "eps_w")
ALPHAS = {
    "proposed": ("alpha_v0", "alpha_v1", "alpha_w2", "alpha_w0", "alpha_w1", "alpha_v2"),
    "standard": ("alpha_v", "alpha_w"),
}
ROBOT_FIELDS = ("mass", "inertia", "wheel_radius", "half_track", "payload")
#: Columns that are NaN for the leader by definition.
LEADER_NAN = ("gap_error", "gap_error_line")

#: A positive float anywhere in the accepted range, with the edges drawn often: the
#: smallest subnormal, values whose sum or product with an error of order 1 overflows
#: (above FMAX / 2), and ordinary ones.
positive = st.one_of(
    st.sampled_from([5e-324, 1e-300, 1e-12, 1e-3, 1.0, 1e3, 1e12, 1e300, FMAX / 2, FMAX]),
    st.floats(min_value=1e-300, max_value=FMAX),
    st.floats(min_value=FMAX / 4, max_value=FMAX),
    st.floats(min_value=1e-3, max_value=1e3),
)
non_negative = st.one_of(st.just(0.0), positive)
friction = st.one_of(st.sampled_from([0.0, 1e-300, 2.0]), st.floats(0.0, 2.0))


def _set(doc: dict[str, Any], dotted: str, value: Any) -> None:
    *parents, leaf = dotted.split(".")
    node: Any = doc
    for part in parents:
        node = node[int(part)] if isinstance(node, list) else node[part]
    node[leaf] = value


@st.composite
def extreme_changes(draw: Any) -> dict[str, Any]:
    """A few extreme, schema-valid values as ``{dotted path: value}`` (see the module).

    ``controller`` picks the one controller run and ``timing.duration`` the run's length;
    a failing example prints only these changes to ``tiny_scenario``.
    """
    base = tiny_scenario()
    name = draw(st.sampled_from(["proposed", "standard"]))
    out: dict[str, Any] = {"controller": name, "timing.duration": draw(st.sampled_from([0.05, 0.1, 0.2]))}
    ctrl = f"controllers.{name}"
    where = draw(st.sets(st.sampled_from(["robot", "gains", "sliding", "alpha", "friction"]), min_size=1))
    if "robot" in where:
        fields = draw(st.sets(st.sampled_from(ROBOT_FIELDS), min_size=1, max_size=3))
        override: dict[str, Any] = {"index": draw(st.integers(0, 2))}
        for f in sorted(fields):
            override[f] = draw(non_negative if f == "payload" else positive)
        out["platoon.overrides"] = [override]
    if "gains" in where:
        gains = sorted(base["controllers"][name]["initial_gains"])
        for k in sorted(draw(st.sets(st.sampled_from(gains), min_size=1))):
            out[f"{ctrl}.initial_gains.{k}"] = draw(positive)
    for group, keys in (("sliding", SLIDING), ("alpha", ALPHAS[name])):
        if group in where:
            for k in sorted(draw(st.sets(st.sampled_from(keys), min_size=1, max_size=3))):
                out[f"{ctrl}.{k}"] = draw(positive)
    if "friction" in where:
        surfaces = ["arena.default", *(f"arena.zones.{i}" for i in range(len(base["arena"]["zones"])))]
        for where_ in sorted(draw(st.sets(st.sampled_from(surfaces), min_size=1, max_size=2))):
            out[f"{where_}.mu"] = draw(friction)
            out[f"{where_}.c"] = draw(non_negative)
    return out


def scenario_with(changes: dict[str, Any]) -> dict[str, Any]:
    """``tiny_scenario`` with one controller and the drawn changes applied."""
    changes = dict(changes)
    name = changes.pop("controller", "proposed")
    doc = tiny_scenario(duration=changes.pop("timing.duration", 0.1), steady_after=0.02)
    doc["controllers"] = {name: doc["controllers"][name]}
    for dotted, value in changes.items():
        _set(doc, dotted, value)
    return doc


class _Quiet:
    """A capsys stand-in for hypothesis examples: :func:`_invoke` captures the output."""

    def readouterr(self) -> tuple[str, str]:
        return "", ""


def _invoke(args: list[Any]) -> tuple[int, str, str]:
    """``platoonlab ARGS`` in this process: (exit code, stdout, stderr)."""
    import contextlib
    import io

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc, _, _ = invoke(args, _Quiet())
    return rc, out.getvalue(), err.getvalue()


def _run(doc: dict[str, Any]) -> tuple[int, dict[str, Any]]:
    """Run ``doc`` through ``platoonlab run`` in this process and check the outcome."""
    with tempfile.TemporaryDirectory() as d:
        root = Path(d)
        (root / "s.toml").write_text(tomli_w.dumps(doc))
        rc, out, err = _invoke(["run", root / "s.toml", "--out", root / "o", "--no-figures"])
        assert "Traceback" not in out + err, err[-3000:]
        assert rc in (0, 2, 3), (rc, err[-3000:])
        errors = [ln for ln in err.splitlines() if ln.startswith("error:")]
        if rc == 2:
            assert len(errors) == 1 and not (root / "o").exists(), err[-3000:]
            return rc, {}
        metrics = json.loads((root / "o" / "metrics.json").read_text())
        frame = pd.read_parquet(root / "o" / "timeseries.parquet")
        runs = metrics["runs"]
        if rc == 0:
            assert all(r["status"] == "completed" for r in runs.values()) and not errors, (runs, errors)
            numbers = frame.select_dtypes("number").copy()
            # The leader has no predecessor: its gap errors are NaN by definition (columns.py).
            numbers.loc[frame["robot"] == frame["robot"].iloc[0], list(LEADER_NAN)] = 0.0
            bad = [c for c in numbers.columns if not np.isfinite(numbers[c]).all()]
            assert not bad, f"exit 0 with non-finite values in {bad}\n{err[-3000:]}"
        else:
            stopped = [r for r in runs.values() if r["status"] == "diverged"]
            assert stopped and all(r["cause"] and r["robot"] and math.isfinite(r["time_s"]) for r in stopped)
            assert len(errors) == 1 and errors[0].startswith("error: simulation diverged:"), err[-3000:]
        return rc, metrics


@settings(
    max_examples=50,
    derandomize=True,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(extreme_changes())
def test_extreme_scenarios_end_cleanly(changes: dict[str, Any]) -> None:
    _run(scenario_with(changes))


# ----------------------------------------------------------- the cases the fuzzer found


@pytest.mark.parametrize(
    "override",
    [{"index": 1, "mass": 1e-300}, {"index": 0, "payload": 1e300}, {"index": 2, "inertia": 1e-300}],
)
def test_a_robot_that_runs_away_at_once_is_measured(override: dict[str, Any]) -> None:
    """Found by the fuzzer: a run that diverges at its second sample keeps one sample, and
    the sliding-mode metrics' derivative of v_c (np.gradient) raised on it."""
    rc, metrics = _run(scenario_with({"platoon.overrides": [override]}))
    assert rc == 3
    rec = metrics["runs"]["proposed"]
    assert rec["status"] == "diverged" and rec["time_s"] == pytest.approx(0.01)
    sliding = metrics["controllers"]["proposed"]["sliding"]["robots"]
    # One sample: no derivative, so no reaching fraction; the boundary layer's is measured.
    assert all(r["reaching_v"] is None or math.isnan(r["reaching_v"]) for r in sliding)
    assert all(0.0 <= r["in_layer_v"] <= 1.0 for r in sliding)


def test_an_initial_gain_that_overflows_rho_diverges() -> None:
    """Found by the fuzzer: K̂_v0 = K̂_v1 = K̂_ω2 near the float maximum make ρ_v infinite
    at t = 0; the force was clipped to the torque limit and the run exited 0 with an
    infinite ρ_v in its series. It is now the controller's output that is not finite."""
    gains = "controllers.proposed.initial_gains"
    rc, metrics = _run(scenario_with({f"{gains}.K_v0": FMAX, f"{gains}.K_v1": FMAX, f"{gains}.K_w2": FMAX}))
    assert rc == 3
    rec = metrics["runs"]["proposed"]
    assert rec["time_s"] == 0.0 and rec["robot"] == "robot1"
    assert rec["cause"].startswith("the controller's torque output is not finite"), rec


def test_check_bounds_on_a_run_of_one_sample_is_one_line() -> None:
    """The same one-sample run through ``check-bounds``: its derivatives (np.gradient) raised
    a traceback; it is now one line naming the controller, exit 2, and nothing written."""
    with tempfile.TemporaryDirectory() as d:
        root = Path(d)
        (root / "s.toml").write_text(
            tomli_w.dumps(scenario_with({"platoon.overrides": [{"index": 1, "mass": 1e-300}]}))
        )
        assert _invoke(["run", root / "s.toml", "--out", root / "o", "--no-figures"])[0] == 3
        before = {p.name for p in (root / "o").iterdir()}
        rc, out, err = _invoke(["check-bounds", root / "o"])
        assert rc == 2 and "Traceback" not in out + err, err[-3000:]
        lines = [ln for ln in err.splitlines() if ln.startswith("error:")]
        assert len(lines) == 1, err
        assert lines[0].startswith("error: controller: the 'proposed' run kept 1 control sample(s)"), lines
        assert {p.name for p in (root / "o").iterdir()} == before

"""Every number an experiment writes, recomputed from its time series alone.

One short run on the paper's arena (docs/model.md §11) goes end to end through
:func:`platoonlab.pipeline.run_experiment` and :func:`~platoonlab.pipeline.write_outputs`;
the tests read back ``timeseries.parquet``, ``scenario.toml``, ``metrics.json`` and the
CSV tables, and recompute each value with plain numpy and pandas from the definitions of
docs/model.md §9 (sampling, steady window, tracking and gap errors, regions, effort,
chattering, sliding-mode fractions, string stability), without any platoonlab metric
function. The laws of docs/model.md §7 are checked sample by sample against the logged
inputs, gains and wheel torques (§2.4), and called directly on known inputs.

Every pair of parameters that could be confused is distinct: ε_v ≠ ε_ω, φ_v ≠ φ_ω,
Λ_v ≠ Λ_ω, all six α and all six K̂(0) of the proposed law, α_v ≠ α_ω and K̂_v(0) ≠ K̂_ω(0)
of the standard law. The run starts at s = 50 m so that every robot crosses both bumps
(§11) and the leader passes the path's closing point (the arc-length wrap of §9.4); it
has a constant and a sinusoidal disturbance (§5.1) so that ε_true holds every term of
§7.8; the last robot carries a payload and has weak motors (a per-robot override), so
its wheel torques saturate (§2.4) and a robot's own mass enters its ε_true. With these
gains the printed law (``proposed``) loses that robot: its run diverges and is cut
(§9.10), which the recomputation covers as well.

Tolerances: the parquet holds the very samples the engine summed, so sums agree to
rounding (rtol 1e-9: the kernel adds sequentially, numpy pairwise). The law's outputs are
recomputed from logged doubles with the same operations in another order (rtol 1e-9).
"""

from __future__ import annotations

import json
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest
from conftest import scenario_dict, world_from

from platoonlab import __version__
from platoonlab.control.asmc import proposed_asmc_law, standard_asmc_law
from platoonlab.control.base import (
    ProposedASMCConfig,
    ProposedGains,
    StandardASMCConfig,
    StandardGains,
    build_controller,
)
from platoonlab.pipeline import run_experiment, write_outputs
from platoonlab.scenario import validate

RTOL = 1e-9
#: The ``paper`` robot preset (docs/model.md §2.5) and the wheel torque limit (§2.4).
PAPER_ROBOT = {
    "mass": 1.64,
    "inertia": 0.024,
    "wheel_radius": 0.033,
    "half_track": 0.1435,
    "torque_limit": 10.5,
}
#: The last robot: +0.3 kg, wheel torques clipped at 0.12 N·m.
OVERRIDE = {"index": 2, "payload": 0.3, "torque_limit": 0.12}
#: Just above sample 400: the steady window starts at ⌈t_s/T_c⌉ = 401 (docs/model.md §9.2)
#: only if the ceiling is taken as written (a floor, a round or a rounding tolerance
#: wider than 10⁻⁹ samples all give 400).
STEADY_AFTER = 4.000000005

STANDARD = {
    "type": "standard_asmc",
    "phi_v": 0.55,
    "phi_w": 0.12,
    "lambda_v": 3.2,
    "lambda_w": 1.7,
    "eps_v": 0.07,
    "eps_w": 0.03,
    "alpha_v": 2.3,
    "alpha_w": 4.7,
    "initial_gains": {"K_v": 0.02, "K_w": 0.6},
}
PROPOSED = {
    "type": "proposed_asmc",
    "phi_v": 0.45,
    "phi_w": 0.13,
    "lambda_v": 3.1,
    "lambda_w": 1.9,
    "eps_v": 0.04,
    "eps_w": 0.05,
    "alpha_v0": 2.4,
    "alpha_v1": 2.6,
    "alpha_w2": 3.1,
    "alpha_w0": 4.9,
    "alpha_w1": 5.2,
    "alpha_v2": 1.4,
    "initial_gains": {
        "K_v0": 0.011,
        "K_v1": 0.013,
        "K_w2": 0.017,
        "K_w0": 0.019,
        "K_w1": 0.023,
        "K_v2": 0.029,
    },
}
#: The adaptive gains of each law, as the time series names them.
STANDARD_GAINS = ("K_v", "K_w")
PROPOSED_GAINS = ("K_v0", "K_v1", "K_w2", "K_w0", "K_w1", "K_v2")


@dataclass
class Output:
    """What one experiment wrote, read back without platoonlab."""

    folder: Path
    frame: pd.DataFrame
    metrics: dict[str, Any]
    config: dict[str, Any]
    path_length: float


@pytest.fixture(scope="module")
def out(tmp_path_factory: pytest.TempPathFactory) -> Output:
    data = scenario_dict(
        "paper-short", timing__duration=13.0, timing__steady_after=STEADY_AFTER, platoon__start_s=50.0
    )
    data["disturbance"] = {
        "force": 0.05,
        "torque": -0.004,
        "force_amplitude": 0.1,
        "torque_amplitude": 0.01,
        "frequency": 0.7,
    }
    data["platoon"]["overrides"] = [OVERRIDE]
    data["controllers"] = {
        "standard": STANDARD,
        "proposed": PROPOSED,
        "lyapunov": PROPOSED | {"cross_adaptation": "lyapunov"},
    }
    world = world_from(data)
    folder = write_outputs(run_experiment(world), tmp_path_factory.mktemp("recompute") / "out", figures=False)
    return Output(
        folder,
        pd.read_parquet(folder / "timeseries.parquet"),
        json.loads((folder / "metrics.json").read_text()),
        tomllib.loads((folder / "scenario.toml").read_text()),
        float(world.path.length),
    )


# ------------------------------------------------------------------ recomputation


def _robot(cfg: dict[str, Any], r: int) -> dict[str, float]:
    """Robot r's parameters: the preset, the platoon robot's values, then r's overrides in
    order, the payload added to the mass (docs/model.md §2.5)."""
    pl = cfg["platoon"]
    assert pl["robot"]["preset"] == "paper"
    vals, payload = dict(PAPER_ROBOT), pl["robot"].get("payload", 0.0)
    for o in [pl["robot"], *(o for o in pl["overrides"] if o["index"] == r)]:
        vals |= {k: o[k] for k in PAPER_ROBOT if o.get(k) is not None}
        payload = o.get("payload", payload)
    return vals | {"mass": vals["mass"] + payload}


def _series(out: Output, controller: str) -> tuple[list[str], dict[str, np.ndarray]]:
    """Robot names (leader first) and every numeric column as an (R, K) array."""
    df = out.frame[out.frame["controller"] == controller]
    robots = list(pd.unique(df["robot"]))
    cols = [c for c in df.columns if c not in ("controller", "robot", "zone_name")]
    ch = {c: np.stack([df.loc[df["robot"] == r, c].to_numpy(dtype=float) for r in robots]) for c in cols}
    return robots, ch


def _rms(a: np.ndarray) -> float | None:
    """√(mean of the squares) (docs/model.md §9.1); None (JSON null) over no sample."""
    return float(np.sqrt(np.mean(np.square(a)))) if a.size else None


def _wrap(d: np.ndarray, length: float) -> np.ndarray:
    """Arc-length difference wrapped to (−ℓ/2, ℓ/2] (docs/model.md §9.4)."""
    return d - length * np.ceil((d - length / 2) / length)


def _zone_of(x: np.ndarray, y: np.ndarray, zones: list[dict[str, Any]]) -> np.ndarray:
    """First half-open zone rectangle holding each point, len(zones) outside all (§3.3)."""
    idx = np.full(x.shape, len(zones))
    for z in reversed(range(len(zones))):
        (x0, x1), (y0, y1) = zones[z]["x"], zones[z]["y"]
        idx = np.where((x0 <= x) & (x < x1) & (y0 <= y) & (y < y1), z, idx)
    return idx


def _bump_frame(b: dict[str, Any]) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    c = np.array(b["center"], float)
    a = np.array(b["axis"], float) / math.hypot(*b["axis"])
    return c, a, np.array([-a[1], a[0]]), b["length"] / 2


def _near_bump(x: np.ndarray, y: np.ndarray, b: dict[str, Any], window: float) -> np.ndarray:
    """Within ``window`` of the bump's axis segment (docs/model.md §9.5)."""
    c, a, _, half = _bump_frame(b)
    dx, dy = x - c[0], y - c[1]
    along = np.clip(dx * a[0] + dy * a[1], -half, half)
    return np.hypot(dx - along * a[0], dy - along * a[1]) <= window


def _terrain_gradient(x: np.ndarray, y: np.ndarray, bumps: list[dict[str, Any]]) -> tuple[np.ndarray, ...]:
    """∇h of the bumps (docs/model.md §4.2): (∂h/∂d) n where the cylinder stands above the road."""
    gx, gy = np.zeros_like(x), np.zeros_like(x)
    for b in bumps:
        c, a, n, half = _bump_frame(b)
        dx, dy = x - c[0], y - c[1]
        along, d = dx * a[0] + dy * a[1], dx * n[0] + dy * n[1]
        r, hb = b["radius"], b["height"]
        root = np.sqrt(np.maximum(r * r - d * d, 0.0))
        on = (np.abs(along) <= half) & (root - (r - hb) > 0)
        dh = np.where(on, -d / np.where(on, root, 1.0), 0.0)
        gx, gy = gx + dh * n[0], gy + dh * n[1]
    return gx, gy


def _lumped_uncertainty(
    ch: dict[str, np.ndarray], r: int, cfg: dict[str, Any], ctrl: dict[str, Any]
) -> tuple[np.ndarray, np.ndarray]:
    """ε_v, ε_ω of docs/model.md §7.8 for robot r from its logged states and the true plant.

    Friction per wheel at its contact point (§2.2, §3.1–§3.3), the bumps' normal force and
    gravity along the heading (§4.1, §4.2), the disturbance at t_k (§5.1); v̇_c, ω̇_c as
    central differences of the logged commands (one-sided at the ends).
    """
    arena, rob = cfg["arena"], _robot(cfg, r)
    L, m, J = rob["half_track"], rob["mass"], rob["inertia"]
    x, y, th, v, w = (ch[k][r] for k in ("x", "y", "theta", "v", "omega"))
    half_mg = m * arena["gravity"] / 2
    f, g = [], []
    for xw, yw, vw in (
        (x + L * np.sin(th), y - L * np.cos(th), v + w * L),
        (x - L * np.sin(th), y + L * np.cos(th), v - w * L),
    ):
        zones = arena["zones"]
        z = _zone_of(xw, yw, zones)
        surf = [*zones, arena["default"]]
        mu = np.array([surf[i]["mu"] for i in z])
        c = np.array([surf[i]["c"] for i in z])
        gx, gy = _terrain_gradient(xw, yw, arena["bumps"])
        cos_b = 1 / np.sqrt(1 + gx * gx + gy * gy)
        f.append(mu * half_mg * cos_b * np.tanh(vw / arena["friction_smoothing"]) + c * vw)
        g.append(half_mg * (gx * np.cos(th) + gy * np.sin(th)) * cos_b)
    f_v, f_w, g_v, g_w = f[0] + f[1], (f[0] - f[1]) * L, g[0] + g[1], (g[0] - g[1]) * L
    dist, t = cfg["disturbance"], ch["t"][r]
    wave = np.sin(2 * np.pi * dist["frequency"] * t)
    d_v = dist["force"] + dist["force_amplitude"] * wave
    d_w = dist["torque"] + dist["torque_amplitude"] * wave
    T = cfg["timing"]["control_period"]

    def rate(u: np.ndarray) -> np.ndarray:
        du = np.empty_like(u)
        du[1:-1] = (u[2:] - u[:-2]) / (2 * T)
        du[0], du[-1] = (u[1] - u[0]) / T, (u[-1] - u[-2]) / T
        return du

    eps_v = -(d_v + g_v + m * rate(ch["v_c"][r]) + f_v - m * ctrl["phi_v"] * ch["e_v"][r])
    eps_w = -(d_w + g_w + J * rate(ch["omega_c"][r]) + f_w - J * ctrl["phi_w"] * ch["e_omega"][r])
    return eps_v, eps_w


def _pool(block: list[dict[str, Any]], key: str) -> float:
    """RMS pooled by sample count, √(Σ n rms² / Σ n)."""
    n = sum(b["n"] for b in block)
    return math.sqrt(sum(b["n"] * b[key] ** 2 for b in block if b["n"]) / n) if n else math.nan


def expected_controller(out: Output, controller: str) -> tuple[dict[str, Any], dict[str, Any]]:
    """The ``controllers[c]`` and ``string_stability[c]`` blocks of metrics.json, recomputed."""
    cfg = out.config
    ctrl = cfg["controllers"][controller]
    robots, ch = _series(out, controller)
    R, K = ch["x"].shape
    T_c, gap = cfg["timing"]["control_period"], cfg["platoon"]["gap"]
    k = np.rint(ch["t"][0] / T_c).astype(int)
    # §9.1: k = 0 … K; a diverged run holds the samples before its divergence (§9.10)
    assert (k == np.arange(K)).all()
    status = out.metrics["runs"][controller]
    if K == round(cfg["timing"]["duration"] / T_c) + 1:
        assert status == {"status": "completed"}
    else:
        assert status["status"] == "diverged" and status["robot"] in robots
        assert math.isclose(status["time_s"], K * T_c, rel_tol=1e-12)
    steady = k >= math.ceil(cfg["timing"]["steady_after"] / T_c)  # §9.2
    T = (K - 1) * T_c  # §9.7: T, the run's duration (the span of its samples)
    ex, ey = ch["x_ref"] - ch["x"], ch["y_ref"] - ch["y"]
    tv = {
        key: np.abs(np.diff(ch[name], axis=1)).sum(1) / T
        for key, name in (("tv_F", "F"), ("tv_tau", "tau"), ("tv_tau_r", "tau_r"), ("tv_tau_l", "tau_l"))
    }
    rob = [
        {
            "name": robots[r],
            "rms_x": _rms(ex[r]),
            "rms_y": _rms(ey[r]),
            "rms_x_steady": _rms(ex[r, steady]),
            "rms_y_steady": _rms(ey[r, steady]),
            "max_pos": float(np.hypot(ex[r], ey[r]).max()),
            "effort": _rms(np.sqrt((ch["tau_r"][r] ** 2 + ch["tau_l"][r] ** 2) / 2)),
            "chattering": float(tv["tv_tau_r"][r] + tv["tv_tau_l"][r]),
        }
        for r in range(R)
    ]
    along = gap - _wrap(ch["s_path"][:-1] - ch["s_path"][1:], out.path_length)  # §9.4
    line = gap - np.hypot(ch["x"][:-1] - ch["x"][1:], ch["y"][:-1] - ch["y"][1:])
    np.testing.assert_allclose(ch["gap_error"][1:], along, rtol=RTOL, atol=1e-12)
    np.testing.assert_allclose(ch["gap_error_line"][1:], line, rtol=RTOL, atol=1e-12)
    names = [f"{robots[i - 1]}-{robots[i]}" for i in range(1, R)]
    pairs = [
        {
            "name": names[i],
            "rms_gap": _rms(along[i]),
            "rms_gap_euclid": _rms(line[i]),
            "max_gap": float(np.abs(along[i]).max()),
            "rms_gap_steady": _rms(along[i, steady]),
            "rms_gap_euclid_steady": _rms(line[i, steady]),
            "max_gap_euclid": float(np.abs(line[i]).max()),
        }
        for i in range(R - 1)
    ]

    def region(mask: np.ndarray) -> dict[str, Any]:
        # a pair's sample is in the region of its follower (the row that sums its gap)
        return {
            "robots": [
                {
                    "name": robots[r],
                    "n": int(mask[r].sum()),
                    "rms_x": _rms(ex[r, mask[r]]),
                    "rms_y": _rms(ey[r, mask[r]]),
                }
                for r in range(R)
            ],
            "pairs": [
                {"name": names[i], "n": int(mask[i + 1].sum()), "rms_gap": _rms(along[i, mask[i + 1]])}
                for i in range(R - 1)
            ],
        }

    arena = cfg["arena"]
    zone = _zone_of(ch["x"], ch["y"], arena["zones"])
    assert (ch["zone"] == zone).all()  # the parquet's zone column: the default surface is len(zones)
    zone_names = [z["name"] for z in arena["zones"]] + ["default"]
    df = out.frame[out.frame["controller"] == controller]
    assert list(df["zone_name"].astype(str)) == [zone_names[i] for i in zone.reshape(-1)]
    zones = {nm: region(zone == i) for i, nm in enumerate(zone_names)}
    bumps = {
        f"bump{b + 1}": region(_near_bump(ch["x"], ch["y"], bump, arena["bump_window"]))
        for b, bump in enumerate(arena["bumps"])
    }

    sliding_rows = []
    for r in range(R):
        row: dict[str, Any] = {"name": robots[r]}
        eps_true = _lumped_uncertainty(ch, r, cfg, ctrl)
        for j, chn in enumerate(("v", "w")):  # §9.8, each channel with its own ε
            s, rho = ch[f"s_{chn}"][r], ch[f"rho_{chn}"][r]
            inside, reach = np.abs(s) <= ctrl[f"eps_{chn}"], rho >= np.abs(eps_true[j])
            row |= {
                f"in_layer_{chn}": inside.mean(),
                f"reaching_{chn}": reach.mean(),
                f"in_layer_{chn}_steady": inside[steady].mean(),
                f"reaching_{chn}_steady": reach[steady].mean(),
            }
        sliding_rows.append(row | {key: float(val[r]) for key, val in tv.items()})

    # §9.9: gains of pair i+1 over pair i; the ℓ2 norm is √Σe², not the RMS
    def gains(e: np.ndarray, norm: Any) -> list[float]:
        return [norm(e[i]) / norm(e[i - 1]) for i in range(1, len(e))]

    l2 = gains(along, lambda a: math.sqrt(float(np.sum(a * a))))
    l2_s = gains(along[:, steady], lambda a: math.sqrt(float(np.sum(a * a))))
    linf = gains(along, lambda a: float(np.abs(a).max()))
    worst = max(range(len(l2)), key=lambda i: l2[i])
    growth = pairs[-1]["rms_gap"] / pairs[0]["rms_gap"]
    verdict = (
        "string stable"
        if max(l2) <= 1
        else "holds together"
        if max(l2) <= 1.05 and growth <= 2
        else "string unstable"
    )
    ss = {
        "rms_gap": [p["rms_gap"] for p in pairs],
        "rms_gap_steady": [p["rms_gap_steady"] for p in pairs],
        "max_gap": [p["max_gap"] for p in pairs],
        "followers": [
            {
                "name": robots[i + 1],
                "position": i + 1,
                "l2_gain": l2[i - 1],
                "l2_gain_steady": l2_s[i - 1],
                "linf_gain": linf[i - 1],
                "ratio": l2[i - 1],
                "ratio_steady": l2_s[i - 1],
            }
            for i in range(1, R - 1)
        ],
        "worst_l2_gain": max(l2),
        "worst_ratio": max(l2),
        "worst_follower": robots[worst + 2],
        "worst_l2_gain_steady": max(l2_s),
        "worst_ratio_steady": max(l2_s),
        "worst_linf_gain": max(linf),
        "growth": growth,
        "verdict": verdict,
        "string_stable": max(l2) <= 1,
        "string_stable_steady": max(l2_s) <= 1,
    }
    summary = {
        "robots": rob,
        "pairs": pairs,
        "zones": zones,
        "bumps": bumps,
        "sliding": {"robots": sliding_rows},
    }
    return summary, ss


def assert_same(actual: Any, expected: Any, where: str = "") -> None:
    """Same structure and keys; numbers within RTOL; None (JSON null: no sample) where expected."""
    if isinstance(expected, dict):
        assert isinstance(actual, dict) and set(actual) == set(expected), (where, set(actual) ^ set(expected))
        for key in expected:
            assert_same(actual[key], expected[key], f"{where}.{key}")
    elif isinstance(expected, list):
        assert isinstance(actual, list) and len(actual) == len(expected), where
        for i, (a, e) in enumerate(zip(actual, expected, strict=True)):
            assert_same(a, e, f"{where}[{i}]")
    elif isinstance(expected, bool | str) or expected is None:
        assert actual == expected, (where, actual, expected)
    else:
        assert isinstance(actual, int | float) and not isinstance(actual, bool), (where, actual)
        if math.isnan(expected) or math.isnan(actual):
            assert math.isnan(expected) and math.isnan(actual), (where, actual, expected)
        else:
            assert math.isclose(actual, expected, rel_tol=RTOL, abs_tol=1e-15), (where, actual, expected)


@pytest.fixture(scope="module")
def expected(out: Output) -> dict[str, tuple[dict[str, Any], dict[str, Any]]]:
    return {c: expected_controller(out, c) for c in out.config["controllers"]}


# ------------------------------------------------------------------ metrics.json


def test_the_run_covers_bumps_zones_saturation_and_the_paths_closing_point(out: Output, expected) -> None:
    """What the recomputation checks is not empty (so a wrong split or a wrong limit shows)."""
    assert out.metrics["runs"]["standard"] == out.metrics["runs"]["lyapunov"] == {"status": "completed"}
    limit = _robot(out.config, 2)["torque_limit"]
    for c, (m, _) in expected.items():
        _, ch = _series(out, c)
        # a diverged run (the printed law loses robot3 after the steady window starts) is
        # required to show its leader crossing the bumps only
        assert ch["t"][0, -1] > STEADY_AFTER
        crossed = m["bumps"]["bump1"]["robots"] + m["bumps"]["bump2"]["robots"]
        done = out.metrics["runs"][c]["status"] == "completed"
        assert all(r["n"] > 50 for r in (crossed if done else crossed[::3])), c
        assert all(
            sum(r["n"] for r in m["zones"][z]["robots"]) > 0 for z in ("Q1", "Q2", "Q4")[1 - done :]
        ), c
        assert (np.abs(ch["tau_r"][2]) == limit).sum() > 50, c
        assert 0.0 < m["sliding"]["robots"][0]["in_layer_v"] < 1.0
    _, ch = _series(out, "standard")
    assert ch["s_path"][0, 0] == 50.0 and ch["s_path"][0, -1] < 5.0  # the leader wrapped


def test_metrics_json_is_the_recomputation(out: Output, expected) -> None:
    m = out.metrics
    completed = all(r == {"status": "completed"} for r in m["runs"].values())
    assert (m["scenario"], m["engine"], m["platoonlab"], m["status"]) == (
        "paper-short",
        "embedded",
        __version__,
        "completed" if completed else "diverged",
    )
    assert m["duration_s"] == out.config["timing"]["duration"]
    assert set(m) == {
        "scenario",
        "engine",
        "platoonlab",
        "status",
        "duration_s",
        "runs",
        "controllers",
        "string_stability",
        "claims",
        "ensemble",
        "sensitivity",
    }
    assert list(m["controllers"]) == list(out.config["controllers"])
    for c, (summary, ss) in expected.items():
        got = dict(m["controllers"][c])
        got["sliding"] = dict(got["sliding"])
        labels = got["sliding"].pop("labels")
        assert set(labels) == {f"{a}_{chn}" for a in ("in_layer", "reaching") for chn in ("v", "w")} | {
            "tv_F",
            "tv_tau",
            "tv_tau_r",
            "tv_tau_l",
        }
        assert_same(got, summary, c)
        assert_same(m["string_stability"][c], ss, f"string_stability.{c}")


def test_claims_are_the_recomputation(out: Output) -> None:
    """One replica per law: each claim is the sign of proposed − standard (docs/model.md §12.4),
    or does not hold where only the proposed law diverged."""
    m = out.metrics
    assert m["ensemble"]["size"] == 1 and m["ensemble"]["compared"] == ["proposed", "standard"]
    prop_lost = m["runs"]["proposed"]["status"] != "completed"
    assert prop_lost and m["runs"]["standard"]["status"] == "completed"  # the case this scenario sets up
    keys = {(c["claim"], c["window"]) for c in m["claims"]}
    assert {("tracking", "whole"), ("gap", "steady"), ("growth", "whole"), ("chattering", "whole")} <= keys
    for c in m["claims"]:
        assert c["verdict"] == "does not hold" and c["n"] == 0 and c["proposed_diverged"] == 1, c
        assert "the proposed law diverged in 1 of 1" in c["note"]
    assert set(m["sensitivity"]) == set(out.config["controllers"])
    for c, sens in m["sensitivity"].items():
        assert sens["delta_m"] == 1e-9 and sens["twins"] == 2 and isinstance(sens["sensitive"], bool), c


# ------------------------------------------------------------------ tables


def _keyed(df: pd.DataFrame, keys: list[str]) -> dict[tuple[Any, ...], dict[str, Any]]:
    rows = {}
    for rec in df.to_dict("records"):
        key = tuple("" if isinstance(rec[k], float) and math.isnan(rec[k]) else rec[k] for k in keys)
        assert key not in rows, key
        rows[key] = {k: v for k, v in rec.items() if k not in keys}
    return rows


def _stopped(run: dict[str, Any]) -> str:
    """What a table says of a diverged run's rows (docs/model.md §9.10)."""
    return f"diverged at {run['time_s']:.2f} s ({run['robot']}): values cover t < {run['time_s']:.2f} s"


def _check_stopped(out: Output, stem: str, got: pd.DataFrame) -> pd.DataFrame:
    """The ``stopped`` columns say which run diverged, when and where; ``got`` without them."""
    diverged = {c: r for c, r in out.metrics["runs"].items() if r["status"] != "completed"}
    cols = [c for c in got.columns if c.startswith("stopped")]
    for col in cols:
        if col == "stopped":
            want = [_stopped(diverged[c]) if c in diverged else "" for c in got["controller"]]
            assert list(got[col].fillna("")) == want, (stem, col)
        else:
            assert (got[col] == _stopped(diverged[col[len("stopped ") :]])).all(), (stem, col)
    named = {c[len("stopped ") :] for c in cols if c != "stopped"}
    assert named <= set(diverged) and (bool(cols) == bool(diverged)), (stem, cols)
    return got.drop(columns=cols)


def assert_table(out: Output, stem: str, rows: list[dict[str, Any]], keys: list[str]) -> None:
    """The CSV holds exactly ``rows`` (any row and column order), numbers within RTOL."""
    got = _check_stopped(out, stem, pd.read_csv(out.folder / f"{stem}.csv"))
    want = pd.DataFrame(rows)
    assert set(got.columns) == set(want.columns), (stem, set(got.columns) ^ set(want.columns))
    g, w = _keyed(got, keys), _keyed(want[list(got.columns)], keys)
    assert set(g) == set(w), (stem, set(g) ^ set(w))
    for key, row in w.items():
        for col, val in row.items():
            a = g[key][col]
            if val is None or (isinstance(val, float) and math.isnan(val)):
                assert a is None or (isinstance(a, float) and math.isnan(a)), (stem, key, col, a)
            else:
                assert math.isclose(a, val, rel_tol=RTOL, abs_tol=1e-15), (stem, key, col, a, val)


def _nan(v: float | None) -> float:
    return math.nan if v is None else float(v)


def test_table1_and_table2_are_the_recomputation(out: Output, expected) -> None:
    ctrls = list(expected)
    rows = []
    for r, rb in enumerate(expected[ctrls[0]][0]["robots"]):
        for axis in ("x", "y"):
            row: dict[str, Any] = {"robot": rb["name"], "position": axis}
            for c in ctrls:
                row[c] = expected[c][0]["robots"][r][f"rms_{axis}"]
                row[f"{c} steady"] = expected[c][0]["robots"][r][f"rms_{axis}_steady"]
            rows.append(row)
    for row in rows:
        row["proposed/standard"] = row["proposed"] / row["standard"]
        row["proposed/standard steady"] = row["proposed steady"] / row["standard steady"]
    assert_table(out, "table1_tracking", rows, ["robot", "position"])
    rows = []
    for i, p in enumerate(expected[ctrls[0]][0]["pairs"]):
        row = {"pair": p["name"]}
        for c in ctrls:
            q = expected[c][0]["pairs"][i]
            row |= {
                c: q["rms_gap"],
                f"{c} steady": q["rms_gap_steady"],
                f"{c} (line)": q["rms_gap_euclid"],
                f"{c} (line) steady": q["rms_gap_euclid_steady"],
            }
        rows.append(row)
    # the last row: each column's growth from the first pair to the last, its ratios ratios of growths
    rows.append(
        {"pair": f"{rows[-1]['pair']} / {rows[0]['pair']}"}
        | {k: rows[-1][k] / rows[0][k] for k in rows[0] if k != "pair"}
    )
    for row in rows:
        row["proposed/standard"] = row["proposed"] / row["standard"]
        row["proposed/standard steady"] = row["proposed steady"] / row["standard steady"]
    assert_table(out, "table2_gap", rows, ["pair"])


def test_summary_and_sliding_tables_are_the_recomputation(out: Output, expected) -> None:
    rows = [{"controller": c} | r for c, (m, _) in expected.items() for r in m["robots"]]
    assert_table(out, "summary", rows, ["controller", "name"])
    rows = [
        {"controller": c, "robot": r["name"]} | {k: v for k, v in r.items() if k != "name"}
        for c, (m, _) in expected.items()
        for r in m["sliding"]["robots"]
    ]
    assert_table(out, "sliding", rows, ["controller", "robot"])


@pytest.mark.parametrize("kind", ["zones", "bumps"])
def test_region_tables_are_the_recomputation(out: Output, expected, kind: str) -> None:
    rows = []
    for c, (m, _) in expected.items():
        for reg, block in m[kind].items():
            rows += [
                {
                    "controller": c,
                    "region": reg,
                    "robot": r["name"],
                    "pair": None,
                    "samples": r["n"],
                    "rms_x": _nan(r["rms_x"]),
                    "rms_y": _nan(r["rms_y"]),
                    "rms_gap": math.nan,
                }
                for r in block["robots"]
            ]
            rows += [
                {
                    "controller": c,
                    "region": reg,
                    "robot": None,
                    "pair": p["name"],
                    "samples": p["n"],
                    "rms_x": math.nan,
                    "rms_y": math.nan,
                    "rms_gap": _nan(p["rms_gap"]),
                }
                for p in block["pairs"]
            ]
    assert_table(out, kind, rows, ["controller", "region", "robot", "pair"])
    rows = []
    first = next(iter(expected.values()))[0]
    for reg in first[kind]:
        n = max(sum(r["n"] for r in m[kind][reg]["robots"]) for m, _ in expected.values())
        if not n:
            continue  # a region no robot entered has no row
        row: dict[str, Any] = {"region": reg, "robot-samples": n}
        for c, (m, _) in expected.items():
            block = m[kind][reg]
            row |= {
                f"rms_x {c}": _pool(block["robots"], "rms_x"),
                f"rms_y {c}": _pool(block["robots"], "rms_y"),
                f"rms_gap {c}": _pool(block["pairs"], "rms_gap"),
            }
        rows.append(row)
    assert len(rows) >= 2
    assert_table(out, f"{kind}_summary", rows, ["region"])


# ------------------------------------------------------------------ the laws along the run


@pytest.mark.parametrize("controller", ["standard", "proposed", "lyapunov"])
def test_the_logged_laws_follow_docs_model_7(out: Output, controller: str) -> None:
    """Sample by sample: e, s, ρ, the law's (F, τ), the clipped wheel torques, the gains' ZOH step.

    docs/model.md §6.3 (e_v = v − v_c), §7.1–§7.6, §2.4; the gains logged at k are the
    ones the law used at t_k, so K(0) is the configured K̂(0) and K(k+1) is one step of
    §7.5 from K(k) with the drive of sample k.
    """
    ctrl = out.config["controllers"][controller]
    _, ch = _series(out, controller)
    T = out.config["timing"]["control_period"]
    ev, ew, iv, iw = ch["e_v"], ch["e_omega"], ch["int_ev"], ch["int_ew"]
    np.testing.assert_array_equal(ev, ch["v"] - ch["v_c"])
    np.testing.assert_array_equal(ew, ch["omega"] - ch["omega_c"])
    assert (iv[:, 0] == 0).all() and (iw[:, 0] == 0).all()
    np.testing.assert_allclose(iv[:, 1:], iv[:, :-1] + ev[:, :-1] * T, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(iw[:, 1:], iw[:, :-1] + ew[:, :-1] * T, rtol=1e-12, atol=1e-15)
    sv, sw = ev + ctrl["phi_v"] * iv, ew + ctrl["phi_w"] * iw
    np.testing.assert_allclose(ch["s_v"], sv, rtol=RTOL, atol=1e-15)
    np.testing.assert_allclose(ch["s_w"], sw, rtol=RTOL, atol=1e-15)
    xi_v, xi_w = np.hypot(ev, iv), np.hypot(ew, iw)
    g0 = ctrl["initial_gains"]
    if ctrl["type"] == "standard_asmc":
        names, K = STANDARD_GAINS, {n: ch[n] for n in STANDARD_GAINS}
        rho_v, rho_w = K["K_v"], K["K_w"]
        drive = {"K_v": (np.abs(sv), ctrl["alpha_v"]), "K_w": (np.abs(sw), ctrl["alpha_w"])}
    else:
        names, K = PROPOSED_GAINS, {n: ch[n] for n in PROPOSED_GAINS}
        rho_v = K["K_v0"] + K["K_v1"] * xi_v + K["K_w2"] * xi_w
        rho_w = K["K_w0"] + K["K_w1"] * xi_w + K["K_v2"] * xi_v
        lyap = ctrl["cross_adaptation"] == "lyapunov"
        drive = {
            "K_v0": (np.abs(sv), ctrl["alpha_v0"]),
            "K_v1": (np.abs(sv) * xi_v, ctrl["alpha_v1"]),
            "K_w2": (np.abs(sv if lyap else sw) * xi_w, ctrl["alpha_w2"]),
            "K_w0": (np.abs(sw), ctrl["alpha_w0"]),
            "K_w1": (np.abs(sw) * xi_w, ctrl["alpha_w1"]),
            "K_v2": (np.abs(sw if lyap else sv) * xi_v, ctrl["alpha_v2"]),
        }
    for n in names:
        assert (K[n][:, 0] == g0[n]).all(), n
        u, a = drive[n]
        decay = math.exp(-a * T)
        step = np.maximum(ctrl["gain_floor"], K[n][:, :-1] * decay + u[:, :-1] / a * (1 - decay))
        np.testing.assert_allclose(K[n][:, 1:], step, rtol=RTOL, atol=1e-15, err_msg=n)
    np.testing.assert_allclose(ch["rho_v"], rho_v, rtol=RTOL, atol=1e-15)
    np.testing.assert_allclose(ch["rho_w"], rho_w, rtol=RTOL, atol=1e-15)
    F = -ctrl["lambda_v"] * sv - rho_v * np.clip(sv / ctrl["eps_v"], -1, 1)
    tau = -ctrl["lambda_w"] * sw - rho_w * np.clip(sw / ctrl["eps_w"], -1, 1)
    for r in range(F.shape[0]):
        rob = _robot(out.config, r)
        R, L, lim = rob["wheel_radius"], rob["half_track"], rob["torque_limit"]
        tq_r = np.clip(R / 2 * (F[r] + tau[r] / L), -lim, lim)
        tq_l = np.clip(R / 2 * (F[r] - tau[r] / L), -lim, lim)
        np.testing.assert_allclose(ch["tau_r"][r], tq_r, rtol=RTOL, atol=1e-12)
        np.testing.assert_allclose(ch["tau_l"][r], tq_l, rtol=RTOL, atol=1e-12)
        # the logged F and τ are what the clipped wheels applied, not what the law asked (§2.4)
        np.testing.assert_allclose(ch["F"][r], (tq_r + tq_l) / R, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(ch["tau"][r], (tq_r - tq_l) * L / R, rtol=1e-12, atol=1e-12)


def test_the_references_and_the_kinematic_law(out: Output) -> None:
    """The leader's reference s_0 + v_d t (docs/model.md §8.2); a follower's exactly d behind
    its predecessor's projection at the same instant (§8.3, §8.4: ``predecessor_position``,
    ``interpolated``, no sensing noise), both wrapped to [0, ℓ); and v_c = v_d cos e3 + k1 e1
    with the posture error of §6.1, §6.2."""
    kin, pl = out.config["kinematic"], out.config["platoon"]
    vd, ell = pl["speed"], out.path_length
    for c in out.config["controllers"]:
        _, ch = _series(out, c)
        np.testing.assert_allclose(ch["s_ref"][0], np.mod(pl["start_s"] + vd * ch["t"][0], ell), rtol=1e-12)
        np.testing.assert_allclose(ch["s_ref"][1:], np.mod(ch["s_path"][:-1] - pl["gap"], ell), rtol=1e-12)
        dx, dy, th = ch["x_ref"] - ch["x"], ch["y_ref"] - ch["y"], ch["theta"]
        e1 = np.cos(th) * dx + np.sin(th) * dy
        e3 = np.angle(np.exp(1j * (ch["theta_ref"] - th)))
        np.testing.assert_allclose(ch["v_c"], vd * np.cos(e3) + kin["k1"] * e1, rtol=1e-9, atol=1e-12)


# ------------------------------------------------------------------ the laws on known inputs


def _sat(u: float) -> float:
    return max(-1.0, min(1.0, u))


def test_standard_law_uses_each_channels_own_parameters_and_initial_gain() -> None:
    """docs/model.md §7.6 by hand, every parameter distinct; |s_ω| lies between ε_v and ε_ω."""
    cfg = StandardASMCConfig(
        phi_v=0.7,
        phi_w=0.2,
        lambda_v=3.5,
        lambda_w=1.5,
        eps_v=0.02,
        eps_w=0.08,
        alpha_v=2.0,
        alpha_w=6.0,
        initial_gains=StandardGains(K_v=0.3, K_w=0.9),
    )
    c = build_controller("s", cfg)
    assert list(c.state0) == [0.0, 0.0, 0.3, 0.9]
    z = c.state0.copy()
    z[:2] = (0.01, -0.1)
    ev, ew, T = 0.005, 0.07, 0.01
    out = np.zeros(6)
    standard_asmc_law(c.params, z, np.array([ev, ew, 1, 2, 3, 4, 5, 6.0]), T, out)
    sv, sw = ev + 0.7 * 0.01, ew + 0.2 * -0.1  # 0.012 (inside ε_v), 0.05 (inside ε_ω only)
    F = -3.5 * sv - 0.3 * _sat(sv / 0.02)
    tau = -1.5 * sw - 0.9 * _sat(sw / 0.08)
    assert out == pytest.approx([F, tau, sv, sw, 0.3, 0.9], rel=1e-13)
    k_v = 0.3 * math.exp(-2.0 * T) + abs(sv) / 2.0 * (1 - math.exp(-2.0 * T))
    k_w = 0.9 * math.exp(-6.0 * T) + abs(sw) / 6.0 * (1 - math.exp(-6.0 * T))
    assert list(z) == pytest.approx([0.01 + ev * T, -0.1 + ew * T, k_v, k_w], rel=1e-13)


@pytest.mark.parametrize("cross", ["paper", "lyapunov"])
def test_proposed_law_uses_each_channels_own_parameters_and_initial_gains(cross: str) -> None:
    """docs/model.md §7.1–§7.5 by hand, every parameter and K̂(0) distinct."""
    g0 = {"K_v0": 0.11, "K_v1": 0.22, "K_w2": 0.33, "K_w0": 0.44, "K_w1": 0.55, "K_v2": 0.66}
    al = {"K_v0": 1.1, "K_v1": 2.2, "K_w2": 3.3, "K_w0": 4.4, "K_w1": 5.5, "K_v2": 6.6}
    cfg = ProposedASMCConfig(
        phi_v=0.7,
        phi_w=0.2,
        lambda_v=3.5,
        lambda_w=1.5,
        eps_v=0.02,
        eps_w=0.08,
        cross_adaptation=cross,
        initial_gains=ProposedGains(**g0),
        **{f"alpha_{k[2:]}": a for k, a in al.items()},
    )
    c = build_controller("p", cfg)
    assert list(c.state0) == [0.0, 0.0, *g0.values()]
    z = c.state0.copy()
    z[:2] = (0.01, -0.1)
    ev, ew, T = 0.005, 0.07, 0.01
    out = np.zeros(6)
    proposed_asmc_law(c.params, z, np.array([ev, ew, 1, 2, 3, 4, 5, 6.0]), T, out)
    sv, sw = ev + 0.7 * 0.01, ew + 0.2 * -0.1
    xv, xw = math.hypot(ev, 0.01), math.hypot(ew, -0.1)
    rho_v = g0["K_v0"] + g0["K_v1"] * xv + g0["K_w2"] * xw
    rho_w = g0["K_w0"] + g0["K_w1"] * xw + g0["K_v2"] * xv
    F = -3.5 * sv - rho_v * _sat(sv / 0.02)
    tau = -1.5 * sw - rho_w * _sat(sw / 0.08)
    assert out == pytest.approx([F, tau, sv, sw, rho_v, rho_w], rel=1e-13)
    cw2, cv2 = (abs(sw), abs(sv)) if cross == "paper" else (abs(sv), abs(sw))
    drive = {
        "K_v0": abs(sv),
        "K_v1": abs(sv) * xv,
        "K_w2": cw2 * xw,
        "K_w0": abs(sw),
        "K_w1": abs(sw) * xw,
        "K_v2": cv2 * xv,
    }
    want = [g0[k] * math.exp(-al[k] * T) + drive[k] / al[k] * (1 - math.exp(-al[k] * T)) for k in g0]
    assert list(z) == pytest.approx([0.01 + ev * T, -0.1 + ew * T, *want], rel=1e-13)


# ------------------------------------------------------------------ the verdict on known gains


@pytest.mark.parametrize(
    ("gain", "pairs", "verdict"),
    [
        (1.0, 3, "string stable"),
        (1.049, 15, "holds together"),  # growth 1.049^14 = 1.96
        (1.049, 16, "string unstable"),  # every gain ≤ 1.05 but growth 1.049^15 = 2.05 > 2
        (1.06, 2, "string unstable"),
        (1.2, 2, "string unstable"),
    ],
)
def test_string_stability_verdict_follows_docs_model_9_9(gain: float, pairs: int, verdict: str) -> None:
    """Every ℓ2 gain ≤ 1: string stable; ≤ 1.05 with the last pair's RMS gap error at most
    twice the first's: holds together (the arena criterion); otherwise string unstable."""
    from platoonlab.metrics.string_stability import string_stability

    rms = [0.01 * gain**i for i in range(pairs)]
    summary = {
        "pairs": [
            {"name": f"robot{i + 1}-robot{i + 2}", "rms_gap": v, "rms_gap_steady": v / 2, "max_gap": 3 * v}
            for i, v in enumerate(rms)
        ]
    }
    ss = string_stability(summary)
    assert ss["verdict"] == verdict
    assert ss["worst_l2_gain"] == pytest.approx(gain, rel=1e-12)
    assert ss["growth"] == pytest.approx(gain ** (pairs - 1), rel=1e-12)


# ------------------------------------------------------------------ the scenario written


def test_scenario_toml_reproduces_every_robot(out: Output) -> None:
    """scenario.toml validates to the robots of the run: an override that leaves out the
    payload keeps the platoon robot's (docs/model.md §2.5), also after a dump and reload."""
    from platoonlab.scenario.compile import compile_scenario
    from platoonlab.scenario.load import to_toml

    data = scenario_dict("paper-short")
    data["platoon"]["robot"]["payload"] = 0.4
    data["platoon"]["overrides"] = [{"index": 1, "torque_limit": 0.2}, {"index": 2, "payload": 0.0}]
    sc = validate(data)
    for again in (validate(tomllib.loads(to_toml(sc))), validate(sc.model_dump(mode="json")), sc):
        robots = compile_scenario(again).robots
        assert [r.mass for r in robots] == pytest.approx([2.04, 2.04, 1.64], rel=1e-12)  # payload added
        assert [r.torque_limit for r in robots] == [10.5, 0.2, 10.5]
    assert [_robot(out.config, r)["mass"] for r in range(3)] == pytest.approx([1.64, 1.64, 1.94])


# ------------------------------------------------------------------ the scenario's tolerances


def test_timing_multiples_are_checked_to_a_part_in_a_million() -> None:
    """control_period/dt and duration/control_period must be whole to 10⁻⁶ relative: a
    part in 10⁵ off is rejected, rounding (10⁻¹²) is not (docs/model.md §1)."""
    from platoonlab.errors import ScenarioError

    def valid(**timing: float) -> bool:
        data = scenario_dict("paper-short")
        data["timing"] |= timing
        try:
            validate(data)
        except (ScenarioError, ValueError):
            return False
        return True

    period = 0.01 * (1 + 1e-5)  # 10.0001 physics steps, with a duration of 1000 such periods
    assert valid(control_period=0.01 * (1 + 1e-12), duration=10.0 * (1 + 1e-12))
    assert valid(dt=period / 10, control_period=period, duration=1000 * period)
    assert not valid(control_period=period, duration=1000 * period)
    assert not valid(duration=10.0 * (1 + 1e-5))

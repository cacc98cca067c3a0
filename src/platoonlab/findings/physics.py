"""The paper's scenario on contact physics (MuJoCo, docs/model.md §10.5).

- :func:`mujoco` runs ``platoonlab paper --engine mujoco`` (it diverges: which robot,
  when, why) and reads from its series and the embedded runs' what explains it: the
  traction limit, the torques commanded, wheel slip, wind-up; then the same start with
  lower torque limits, a shorter ramp, and the slow built-in ``paper-slow``;
- :func:`soft_start` calls ``compare-engines soft-start``
  (:func:`platoonlab.cli.mujoco_cmds.compare_engines`) and keeps its tables.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Any

import numpy as np

from platoonlab.engine.outcome import run_keeping_divergence
from platoonlab.engine.result import RunResult
from platoonlab.findings.context import COMPARE_ENSEMBLE, QUICK_ENSEMBLE, Context, clean, divergence, source
from platoonlab.scenario.compile import CompiledScenario
from platoonlab.scenario.load import to_toml, validate

#: Instants (s) at which the start is described: the wind-up at 0.2 s, the leader's lag at 0.5 s.
T_TORQUE, T_LAG = 0.2, 0.5
#: Variants of the step start on MuJoCo: (key, built-in, overrides).
VARIANTS = (
    ("dt_quarter", "paper", {"timing.dt": 0.00025}),
    ("torque_limit_0.03", "paper", {"platoon.robot.torque_limit": 0.03}),
    ("torque_limit_0.05", "paper", {"platoon.robot.torque_limit": 0.05}),
    ("ramp_up_4.1", "soft-start", {"platoon.ramp_up": 4.1}),
    ("paper_slow", "paper-slow", {}),
)


def _at(t: np.ndarray, when: float) -> int:
    return min(int(np.searchsorted(t, when - 1e-9)), t.size - 1)


def _start(mj: RunResult, emb: RunResult, world: CompiledScenario) -> dict[str, Any]:
    """What the leader's first second says on both engines (docs/model.md §2.4, §10.5)."""
    rp = world.robots[0]
    t = np.asarray(mj.t)
    tau = np.maximum(np.abs(mj.channel("tau_r")), np.abs(mj.channel("tau_l")))
    slip = np.maximum(np.abs(mj.extra["wheel_slip_r"]), np.abs(mj.extra["wheel_slip_l"]))
    lag = np.hypot(mj.channel("x_ref") - mj.channel("x"), mj.channel("y_ref") - mj.channel("y"))
    k2, k5 = _at(t, T_TORQUE), _at(t, T_LAG)
    period = float(t[1] - t[0])
    g = world.scenario.arena.gravity
    # The grip the embedded trajectory needs: |acceleration| / g in its first second.
    te = np.asarray(emb.t)
    v, w = emb.channel("v"), emb.channel("omega")
    need = np.hypot(np.gradient(v, te, axis=1), v * w) / g
    return {
        "wheel_torque_at_0.2s": float(tau[0, k2]),
        "wheel_slip_at_0.2s": float(slip[0, k2]),
        "wheel_slip_max": float(slip.max()),
        "lag_at_0.5s": float(lag[0, k5]),
        "v_c_max": float(mj.channel("v_c")[0].max()),
        "at_torque_limit": float(np.mean(tau[0] >= rp.torque_limit * (1 - 1e-9))),
        "first_tau_r": float(mj.channel("tau_r")[0, 0]),
        "first_accel_mujoco": float((mj.channel("v")[0, 1] - mj.channel("v")[0, 0]) / period),
        "first_accel_embedded": float((v[0, 1] - v[0, 0]) / period),
        "grip_needed_first_1s": [float(need[i, te < 1.0].max()) for i in range(need.shape[0])],
    }


def mujoco(ctx: Context) -> dict[str, Any]:
    """``platoonlab paper --engine mujoco`` and variants of its start (docs/model.md §10.5).

    Parameters
    ----------
    ctx : Context
        The findings run; uses the paper's embedded runs of
        :func:`platoonlab.findings.paper.paper` when it ran.
    """
    world = ctx.world("paper")
    exp = ctx.shared.get("paper")
    rp = world.robots[0]
    mu = world.scenario.arena.default.mu
    g = world.scenario.arena.gravity
    sec = source("platoonlab paper --engine mujoco", "paper", duration_s=world.scenario.timing.duration)
    sec.update(
        {
            "max_tracking_error_m": world.scenario.limits.max_tracking_error,
            "mu": mu,
            "traction_limit_Nm": mu * rp.mass * g / 2 * rp.wheel_radius,
            "accel_limit": mu * g,
            "torque_limit_Nm": rp.torque_limit,
            "speed_mps": world.scenario.platoon.speed,
            "soft_start_ramp_s": ctx.world("soft-start").scenario.platoon.ramp_up,
            "controllers": {},
            "variants": {},
        }
    )
    for c in world.scenario.controllers:
        ctx.say(f"paper on MuJoCo: running {c}")
        mj, err = run_keeping_divergence(world, world.controller(c), "mujoco")
        emb = exp.results[c] if exp is not None else run_keeping_divergence(world, world.controller(c))[0]
        sec["controllers"][c] = {**divergence(err), **_start(mj, emb, world)}
    for key, name, ov in VARIANTS:
        w = ctx.world(name, ov)
        var = {
            **source(
                f"platoonlab run {name} --engine mujoco",
                name,
                ov,
                duration_s=w.scenario.timing.duration,
                speed_mps=w.scenario.platoon.speed,
            ),
            "controllers": {},
        }
        for c in w.scenario.controllers:
            ctx.say(f"{name} {ov or ''} on MuJoCo: running {c}")
            var["controllers"][c] = divergence(run_keeping_divergence(w, w.controller(c), "mujoco")[1])
        sec["variants"][key] = var
    return clean(sec)


@contextlib.contextmanager
def _quiet() -> Iterator[None]:
    """Silence the command's console while a CLI function prints its own tables."""
    from platoonlab.cli.common import console

    was = console.quiet
    console.quiet = True
    try:
        yield
    finally:
        console.quiet = was


def soft_start(ctx: Context) -> dict[str, Any]:
    """``platoonlab compare-engines soft-start``: RMS errors, gap growth and slip on both engines.

    Parameters
    ----------
    ctx : Context
        The findings run; the comparison's report is written under ``ctx.work``.
    """
    from platoonlab.cli.mujoco_cmds import compare_engines

    spec = "soft-start"
    if ctx.quick:  # a cut scenario goes in as a file
        path = ctx.work / "soft-start.toml"
        path.write_text(to_toml(validate(ctx.scenario_data("soft-start"))))
        spec = str(path)
    n = QUICK_ENSEMBLE if ctx.quick else COMPARE_ENSEMBLE
    ctx.say(f"compare-engines soft-start --ensemble {n}: both controllers on both engines (MuJoCo is slow)")
    with _quiet():
        report = compare_engines(
            spec, None, ctx.work / "soft-start-compare", ensemble=n, engines="embedded,mujoco"
        )
    cmd = f"platoonlab compare-engines soft-start --engines embedded,mujoco --ensemble {n}"
    sec = source(cmd, "soft-start", duration_s=validate(ctx.scenario_data("soft-start")).timing.duration)
    sec["ensemble"] = {
        eng: {
            "size": a["ensemble"]["size"],
            "start_offset_m": a["ensemble"]["start_offset"],
            "runs": a["ensemble"]["runs"],
            "sensitive": {c: v["sensitive"] for c, v in a["sensitivity"].items()},
        }
        for eng, a in report["answers"].items()
    }
    sec["runs"] = [
        {k: r[k] for k in ("engine", "controller", "diverged", "simulated_s")} for r in report["runs"]
    ]
    sec["metrics"] = {}
    for key, s in report["metrics"].items():
        pairs = s["pairs"]
        sec["metrics"][key] = {
            "robots": [{k: r[k] for k in ("name", "rms_x", "rms_y")} for r in s["robots"]],
            "pairs": [{"name": p["name"], "rms_gap": p["rms_gap"]} for p in pairs],
            "growth": pairs[-1]["rms_gap"] / pairs[0]["rms_gap"] if len(pairs) >= 2 else None,
            "proposed_vs_standard": None,
        }
    for eng in ("embedded", "mujoco"):
        p, s = sec["metrics"].get(f"{eng}/proposed"), sec["metrics"].get(f"{eng}/standard")
        if p and s:
            p["proposed_vs_standard"] = [
                {"name": a["name"], "x": a["rms_x"] / b["rms_x"], "y": a["rms_y"] / b["rms_y"]}
                for a, b in zip(p["robots"], s["robots"], strict=True)
            ]
    sec["contact"] = [
        {k: r[k] for k in ("controller", "robot", "lateral_slip_rms", "lateral_slip_max")}
        for r in report["contact"]
    ]
    return clean(sec)

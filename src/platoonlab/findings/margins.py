"""The margins of both laws on the paper scenario, the mechanism at the edge, the fixes.

``platoonlab margins paper --axis platoon.robot.payload:0:1 --axis
arena.zones.Q3.mu:0.05:0.6`` (docs/model.md §13), and two checks of the mechanism it
reports: the sampled loops of the nominal runs (§13.3) and the payload margin of the
proposed law without a torque limit (is the saturation a cause or a consequence?).
"""

from __future__ import annotations

from typing import Any

from platoonlab.findings.context import Context, clean, source
from platoonlab.margins.axes import parse_axis
from platoonlab.margins.judge import LawVariant
from platoonlab.margins.loops import sampled_loops
from platoonlab.margins.run import margins_study, prepare
from platoonlab.margins.search import k_section
from platoonlab.scenario.load import validate

#: The axes of the experiment (the command's ``--axis`` texts).
AXES = (
    "platoon.robot.payload:0:1",
    "arena.zones.Q3.mu:0.05:0.6",
    "actuation.delay:0:5",
    "sensing.rate:10:100",
)
#: τ_max of the check without a torque limit (N·m): never reached.
NO_LIMIT = 1000.0


def _loops(setup: Any, law: LawVariant) -> dict[str, Any]:
    """The nominal run's sampled loops of the last robot, after the steady time."""
    ((world, res),) = setup.judge.run(law, [()], log=True)[0][:1]
    i = world.n_robots - 1
    rp, cfg = world.robots[i], world.scenario.controllers[law.controller]
    steady = world.scenario.timing.steady_after
    loops = sampled_loops(res, i, cfg, rp.mass, rp.inertia, steady, float(res.t[-1]) + 1.0)
    return {lp.channel: {"gain": lp.gain, "flip": lp.flip, "amplitude": lp.amplitude} for lp in loops}


def _edge(row: dict[str, Any], d: Any) -> dict[str, Any]:
    """A margin's edge as the findings keep it: the paragraph and its first events."""
    leaves = [e for e in d.events if e.kind == "leaves"] if d else []
    runaway = [e.what for e in d.events if e.kind == "runaway" and e.robot == d.robot] if d else []
    sat = [e for e in d.events if e.kind == "saturates"] if d else []
    return {
        "controller": row["controller"],
        "variant": row["variant"],
        "axis": row["axis"],
        "first_failure": row["first_failure"],
        "text": d.text if d else "",
        "first_leaves": leaves[0].what if leaves else None,
        "runaway_first": list(dict.fromkeys(runaway))[:2],
        "error_before_saturation": bool(leaves and sat and leaves[0].time < sat[0].time),
    }


def margins(ctx: Context) -> dict[str, Any]:
    """Both laws' margins on ``paper`` along payload and μ of Q3, with their fix candidates.

    Parameters
    ----------
    ctx : Context
        The findings run.
    """
    scenario = validate(ctx.scenario_data("paper"), source="findings margins")
    setup = prepare(scenario, None, list(AXES))
    ctx.say(f"margins paper: {len(setup.laws)} law variants × {len(AXES)} axes")
    plan = margins_study(setup)
    args = " ".join(f"--axis {a}" for a in AXES)
    sec = source(
        f"platoonlab margins paper {args}",
        "paper",
        duration_s=scenario.timing.duration,
        accuracy=plan.meta["accuracy"],
        resolution=plan.meta["resolution"],
        runs=plan.study.runs,
        elapsed_s=plan.study.elapsed,
    )
    sec["rows"] = plan.study.rows
    sec["mechanisms"] = [_edge(r, d) for r, d in plan.diagnoses]
    lyap = LawVariant("proposed", "lyapunov", {"controllers.proposed.cross_adaptation": "lyapunov"})
    sec["loops"] = {
        "standard": _loops(setup, LawVariant("standard")),
        "proposed": _loops(setup, LawVariant("proposed")),
        "lyapunov": _loops(setup, lyap),
    }
    free = LawVariant("proposed", "no torque limit", {"platoon.robot.torque_limit": NO_LIMIT})
    payload = parse_axis(AXES[0], scenario.model_dump(mode="json"))
    m = k_section(
        lambda v: setup.judge.along(free, payload, v),
        payload.nominal,
        payload.hi,
        0.01 * (payload.hi - payload.nominal),
    )
    sec["no_torque_limit"] = {
        "torque_limit": NO_LIMIT,
        "status": m.status,
        "margin": m.margin,
        "first_failure": m.first_failure,
        "failure": m.failure.reason if m.failure else "",
    }
    return clean(sec)

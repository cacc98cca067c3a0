"""The ablation of the proposed law and the string stability of long platoons.

- :func:`ablation`: ``platoonlab ablate paper``
  (:func:`platoonlab.analysis.ablation.run_ablation`): chattering (docs/model.md §9.7)
  and accuracy with each cross adaptation, and which variants diverge;
- :func:`platoons`: the ℓ2 gains of every follower (docs/model.md §9.9) of 10- and
  50-robot platoons in the paper's scheme, in ``predecessor_target`` mode and in the
  built-ins' predecessor-and-leader blend (§8.5).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from platoonlab.analysis import ablation as _ablation
from platoonlab.engine.outcome import run_keeping_divergence
from platoonlab.findings.context import Context, clean, divergence, source
from platoonlab.metrics import summarize
from platoonlab.metrics.string_stability import string_stability


def ablation(ctx: Context) -> dict[str, Any]:
    """``platoonlab ablate paper``: one row per variant of the proposed ASMC.

    Parameters
    ----------
    ctx : Context
        The findings run.
    """
    world = ctx.world("paper")
    name = _ablation.default_controller(world)
    ctx.say(f"ablate paper: {len(_ablation.variants(world, name))} variants of {name}")
    table = _ablation.run_ablation(world, name)
    sec = source(
        "platoonlab ablate paper", "paper", controller=name, duration_s=world.scenario.timing.duration
    )
    sec["rows"] = table.to_dict(orient="records")
    return clean(sec)


#: The long platoons: (key, built-in, overrides, scheme in words).
PLATOONS = (
    ("paper_10", "long-platoon-paper", {"platoon.n_robots": 10}, "the paper's scheme (predecessor position)"),
    ("paper_50", "long-platoon-paper", {}, "the paper's scheme (predecessor position)"),
    ("target_50", "long-platoon-target", {}, "predecessor target"),
    ("blend_10", "platoon-10", {}, "predecessor position blended with the leader's"),
    ("blend_50", "long-platoon", {}, "predecessor position blended with the leader's"),
)


#: Followers whose gains describe a platoon that diverges: robots 3, 4, 5 (each pair over the pair ahead).
FIRST_FOLLOWERS = 3


def _ahead(ss: dict[str, Any], err: Any) -> list[float]:
    """The ℓ2 gains of the first :data:`FIRST_FOLLOWERS` followers ahead of the robot that
    diverged (behind it the series stop making sense); all first ones when none did."""
    out = []
    for f in ss["followers"][:FIRST_FOLLOWERS]:
        if err is not None and f["name"] == err.robot:
            break
        out.append(f["l2_gain"])
    return out


def platoons(ctx: Context) -> dict[str, Any]:
    """String stability of long platoons: the ℓ2 gain of each follower, divergences.

    Parameters
    ----------
    ctx : Context
        The findings run.
    """
    names = ", ".join(dict.fromkeys(name for _, name, _, _ in PLATOONS))
    sec = source("platoonlab run NAME, for each long platoon", names)
    sec["platoons"] = {}
    for key, name, ov, scheme in PLATOONS:
        world = ctx.world(name, ov)
        entry = {
            **source(f"platoonlab run {name}", name, ov, duration_s=world.scenario.timing.duration),
            "n_robots": world.n_robots,
            "scheme": scheme,
            "controllers": {},
        }
        for c in world.scenario.controllers:
            ctx.say(f"{name} ({world.n_robots} robots): running {c}")
            res, err = run_keeping_divergence(world, world.controller(c))
            ss = string_stability(summarize(res))
            gains = [f["l2_gain"] for f in ss["followers"]]
            entry["controllers"][c] = {
                **divergence(err),
                "l2_gains": gains,
                "ahead": _ahead(ss, err),
                "median_l2_gain": float(np.median(gains)),
                "worst_l2_gain": ss["worst_l2_gain"],
                "growth": ss["growth"],
                "verdict": ss["verdict"],
            }
        sec["platoons"][key] = entry
    return clean(sec)

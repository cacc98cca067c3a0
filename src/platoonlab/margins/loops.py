"""How close each channel's sampled loop is to its stability limit (docs/model.md §13.3)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from platoonlab.engine.result import RunResult

_CHANNEL_WORDS = {"e_v": "the speed error e_v", "e_omega": "the yaw-rate error e_ω"}


@dataclass(frozen=True)
class SampledLoop:
    """How close a channel's sampled loop is to its stability limit (docs/model.md §13.3).

    Inside the boundary layer the law acts on s like a gain k = Λ + ρ/ε; held over T_c
    on a body of inertia M (m for the force channel, J for the yaw channel), the error
    is multiplied by 1 − g per period with g = T_c k / M (friction's damping left out).
    Beyond g = 2 a sampled first-order loop stops converging: the error flips sign
    every period, a limit cycle at the control rate that the switching term bounds.

    Attributes
    ----------
    channel : str
        ``"e_v"`` or ``"e_omega"``.
    gain : float
        Median of g over the window.
    flip : float
        Fraction of periods in which the error's increment changes sign (1: a period-2
        cycle).
    amplitude : float
        Half the mean |increment| of the error per period (its unit).
    """

    channel: str
    gain: float
    flip: float
    amplitude: float


def sampled_loops(
    result: RunResult, i: int, law: Any, mass: float, inertia: float, t0: float, t1: float
) -> list[SampledLoop]:
    """The sampled loops of both channels of robot ``i`` over [t0, t1).

    Parameters
    ----------
    result : RunResult
        A logged run.
    i : int
        The robot's row.
    law : pydantic model
        The controller's config (its Λ and ε; an ASMC with ``switching = "sat"``).
    mass, inertia : float
        The robot's m (kg, payload included) and J (kg·m²).
    t0, t1 : float
        The window (s).
    """
    t = result.t
    dt = float(t[1] - t[0]) if t.size > 1 else 0.0
    keep = (t >= t0) & (t < t1)
    out = []
    for ch, rho, lam, eps, inert in (
        ("e_v", "rho_v", law.lambda_v, law.eps_v, mass),
        ("e_omega", "rho_w", law.lambda_w, law.eps_w, inertia),
    ):
        if keep.sum() < 3:
            continue
        g = dt * (lam + result.channel(rho)[i][keep] / eps) / inert
        d = np.diff(result.channel(ch)[i][keep])
        out.append(
            SampledLoop(
                ch, float(np.median(g)), float(np.mean(d[1:] * d[:-1] < 0)), float(np.mean(np.abs(d)) / 2)
            )
        )
    return out


def loops_sentence(nominal: list[SampledLoop], edge: list[SampledLoop], robot: str) -> str:
    """The sampled loops in words: the nominal's, and the edge's before the error leaves.

    Parameters
    ----------
    nominal : list of SampledLoop
        The nominal run's loops (after the steady time).
    edge : list of SampledLoop
        The failing run's loops in the second before its first channel leaves.
    robot : str
        The robot.
    """
    words = []
    for n, e in zip(nominal, edge, strict=False):
        name = "yaw" if n.channel == "e_omega" else "force"
        state = "a limit cycle at the control rate" if n.flip > 0.9 and n.gain > 2 else "converging"
        words.append(
            f"{name} loop g = {n.gain:.2g} nominal ({state}; {_CHANNEL_WORDS[n.channel]} flips sign in "
            f"{100 * n.flip:.0f} % of periods, amplitude {n.amplitude:.2g}), g = {e.gain:.2g} "
            "at the edge"
        )
    if not words:
        return ""
    return (
        f"Sampled loops of {robot} (g = T_c(Λ + ρ/ε)/M; above 2 a sampled loop stops converging): "
        + "; ".join(words)
        + "."
    )

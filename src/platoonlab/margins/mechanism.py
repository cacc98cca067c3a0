"""What happens first at the edge of a margin: the diagnosis the logs allow.

The first failing run of a margin is compared with the nominal run of the same law
(docs/model.md §13.3). For every robot:

- a *channel leaves its envelope* when |e_v| or |e_ω| first exceeds
  :data:`ENVELOPE` × its largest value in the nominal run;
- an adaptive gain *runs away* when it first exceeds :data:`RUNAWAY` × its largest
  nominal value, and has *decayed* when it ends below 1/:data:`RUNAWAY` of its smallest
  nominal value after the first second;
- the *torque limit* is hit when a wheel torque first reaches 99.9 % of ±τ_max, and
  the fraction of the last :data:`TAIL_S` seconds spent there is kept.

The events are ordered in time and told as one paragraph. The embedded engine has no
traction limit (its wheels roll without slip, docs/model.md §2.4), which the paragraph
says.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from platoonlab.engine.result import RunResult
from platoonlab.margins.loops import loops_sentence, sampled_loops

#: A channel leaves its envelope beyond this multiple of its nominal maximum.
ENVELOPE = 1.5
#: A gain runs away beyond this multiple of its nominal maximum.
RUNAWAY = 3.0
#: Seconds before the end over which torque saturation is measured.
TAIL_S = 2.0
#: The speed-error channels examined, as the logs name them.
CHANNELS = ("e_v", "e_omega")


@dataclass(frozen=True)
class Event:
    """One event of the diagnosis.

    Attributes
    ----------
    time : float
        When it happened (s).
    robot : str
        The robot.
    kind : str
        ``"leaves"`` (a channel leaves its envelope), ``"runaway"`` (a gain),
        ``"saturates"`` (a wheel torque at its limit) or ``"end"`` (the failure).
    what : str
        The channel or gain, or the failure's text.
    ratio : float
        How far beyond the nominal (value over nominal maximum; the saturated fraction
        of the tail for ``"saturates"``).
    """

    time: float
    robot: str
    kind: str
    what: str
    ratio: float = float("nan")


def _first(t: np.ndarray, mask: np.ndarray) -> float | None:
    idx = np.flatnonzero(mask)
    return float(t[idx[0]]) if idx.size else None


def _gain_names(result: RunResult) -> list[str]:
    return [n for n in result.state_names if n.startswith("K_")]


def events(failing: RunResult, nominal: RunResult, torque_limits: np.ndarray) -> list[Event]:
    """The diagnosis' events of every robot, in time order.

    Parameters
    ----------
    failing : RunResult
        The first failing run, logged (cut at its divergence if it diverged).
    nominal : RunResult
        The nominal run of the same law, logged.
    torque_limits : ndarray, shape (R,)
        Each robot's τ_max (N·m).
    """
    t = failing.t
    out: list[Event] = []
    for i, robot in enumerate(failing.robots):
        for ch in CHANNELS:
            ref = float(np.nanmax(np.abs(nominal.channel(ch)[i])))
            x = np.abs(failing.channel(ch)[i])
            when = _first(t, x > ENVELOPE * ref)
            if when is not None:
                out.append(Event(when, robot, "leaves", ch, float(np.nanmax(x)) / ref))
        for g in _gain_names(failing):
            nom = nominal.channel(g)[i]
            x = failing.channel(g)[i]
            when = _first(t, x > RUNAWAY * float(np.nanmax(nom)))
            if when is not None:
                out.append(Event(when, robot, "runaway", g, float(np.nanmax(x)) / float(np.nanmax(nom))))
        tau = np.maximum(np.abs(failing.channel("tau_r")[i]), np.abs(failing.channel("tau_l")[i]))
        at_limit = tau >= 0.999 * torque_limits[i]
        when = _first(t, at_limit)
        if when is not None:
            tail = t >= t[-1] - TAIL_S
            out.append(Event(when, robot, "saturates", "wheel torque", float(np.mean(at_limit[tail]))))
    return sorted(out, key=lambda e: (e.time, e.robot))


def decayed_gains(failing: RunResult, nominal: RunResult) -> list[tuple[str, str]]:
    """(robot, gain) pairs that end below 1/RUNAWAY of their smallest nominal value after 1 s.

    Parameters
    ----------
    failing : RunResult
        The failing run, logged.
    nominal : RunResult
        The nominal run, logged.
    """
    out = []
    late = nominal.t >= 1.0
    for i, robot in enumerate(failing.robots):
        for g in _gain_names(failing):
            nom = nominal.channel(g)[i][late]
            if nom.size and failing.channel(g)[i][-1] < float(np.nanmin(nom)) / RUNAWAY:
                out.append((robot, g))
    return out


_CHANNEL_WORDS = {"e_v": "the speed error e_v", "e_omega": "the yaw-rate error e_ω"}


def paragraph(
    what: str,
    failure: dict[str, Any],
    evs: list[Event],
    decayed: list[tuple[str, str]],
    engine: str = "embedded",
    loops: str = "",
) -> str:
    """The diagnosis told in one paragraph.

    Parameters
    ----------
    what : str
        The margin: law, variant, axis and the first failing value.
    failure : dict
        The failing verdict's detail (``kind``, ``robot``, ``time_s``, ``cause`` …).
    evs : list of Event
        :func:`events`.
    decayed : list of (str, str)
        :func:`decayed_gains`.
    engine : str
        The engine the runs used.
    loops : str
        :func:`loops_sentence`, appended when not empty.
    """
    if failure.get("kind") == "diverged":
        head = f"{what}: {failure['robot']} is lost at t = {failure['time_s']:.2f} s ({failure['cause']})."
    else:
        head = (
            f"{what}: the run completes but {failure.get('robot')}'s RMS position error is "
            f"{failure.get('worst_rms_pos', float('nan')):.3f} m."
        )
    leaves = [e for e in evs if e.kind == "leaves"]
    parts = [head]
    if leaves:
        e = leaves[0]
        parts.append(
            f"First out of its nominal envelope: {_CHANNEL_WORDS.get(e.what, e.what)} of "
            f"{e.robot} at t = {e.time:.2f} s (it reaches {e.ratio:.1f}× its nominal maximum)."
        )
        others = sorted({(x.robot, x.what) for x in leaves[1:4]})
        if others:
            parts.append("Then " + ", ".join(f"{_CHANNEL_WORDS.get(w, w)} of {r}" for r, w in others) + ".")
    else:
        parts.append("No speed-error channel leaves its nominal envelope: the failure grows slowly.")
    sat = [e for e in evs if e.kind == "saturates"]
    if sat:
        e = sat[0]
        parts.append(
            f"The wheel torques of {e.robot} first reach ±τ_max at t = {e.time:.2f} s; over the "
            f"last {TAIL_S:g} s they sit there {100 * e.ratio:.0f} % of the time."
        )
    else:
        parts.append("No wheel torque reaches its limit.")
    runaway = [e for e in evs if e.kind == "runaway"]
    if runaway:
        firsts = runaway[:3]
        parts.append(
            "Adaptive gains that run away (beyond "
            + f"{RUNAWAY:g}× their nominal maximum): "
            + "; ".join(
                f"{e.what} of {e.robot} from t = {e.time:.2f} s (up to {e.ratio:.0f}×)" for e in firsts
            )
            + (f", and {len(runaway) - 3} more" if len(runaway) > 3 else "")
            + "."
        )
        if leaves and sat:
            order = sorted(
                [
                    ("the error", leaves[0].time),
                    ("the torque limit", sat[0].time),
                    ("the gains", runaway[0].time),
                ],
                key=lambda p: p[1],
            )
            parts.append("Order: " + " → ".join(f"{n} ({tm:.2f} s)" for n, tm in order) + ".")
    else:
        parts.append("No adaptive gain runs away.")
    if decayed:
        parts.append("Gains that decayed: " + ", ".join(f"{g} of {r}" for r, g in decayed[:4]) + ".")
    if loops:
        parts.append(loops)
    if engine == "embedded":
        parts.append("The embedded engine's wheels do not slip, so no traction limit is involved.")
    return " ".join(parts)


@dataclass
class Diagnosis:
    """The mechanism at the edge of one margin.

    Attributes
    ----------
    text : str
        :func:`paragraph`.
    events : list of Event
        :func:`events`.
    robot : str
        The robot whose traces tell it (the first to leave its envelope, else the failing one).
    failing, nominal : RunResult
        The logged first failing run and nominal run.
    torque_limit : float
        That robot's τ_max (N·m).
    """

    text: str
    events: list[Event]
    robot: str
    failing: RunResult
    nominal: RunResult
    torque_limit: float


def diagnose(judge: Any, law: Any, axis: Any, value: float, failure: dict[str, Any], what: str) -> Diagnosis:
    """Rerun the first failing point and the nominal with their logs, and tell what happened.

    Parameters
    ----------
    judge : platoonlab.margins.judge.Judge
        The judge of the study (its scenario and accuracy).
    law : platoonlab.margins.judge.LawVariant
        The law variant.
    axis : platoonlab.margins.axes.Axis
        The axis.
    value : float
        The first failing value.
    failure : dict
        The failing verdict's detail.
    what : str
        The margin in words, the paragraph's opening.
    """
    from platoonlab.engine.layout import STATUS_SAMPLE

    ((world, failing),) = judge.run(law, [((axis, value),)], log=True)[0][:1]
    ((_, nominal),) = judge.run(law, [()], log=True)[0][:1]
    div = failing.extra.pop("diverged", None)
    if div is not None:
        failing = failing.head(int(div[STATUS_SAMPLE]))
    limits = np.array([r.torque_limit for r in world.robots], float)
    evs = events(failing, nominal, limits)
    leaves = [e for e in evs if e.kind == "leaves"]
    robot = leaves[0].robot if leaves else str(failure.get("robot", failing.robots[0]))
    i = failing.robots.index(robot)
    cfg = world.scenario.controllers[law.controller]
    loops = ""
    if getattr(cfg, "switching", "") == "sat":
        rp = world.robots[i]
        leave = leaves[0].time if leaves else float(failing.t[-1])
        steady = world.scenario.timing.steady_after
        nom = sampled_loops(nominal, i, cfg, rp.mass, rp.inertia, steady, float(nominal.t[-1]) + 1.0)
        edge = sampled_loops(failing, i, cfg, rp.mass, rp.inertia, leave - 1.0, leave)
        loops = loops_sentence(nom, edge, robot)
    text = paragraph(what, failure, evs, decayed_gains(failing, nominal), loops=loops)
    return Diagnosis(text, evs, robot, failing, nominal, float(limits[i]))

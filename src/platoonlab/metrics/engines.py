"""Sim-to-sim metrics: the paper's tables per engine and what only contact physics shows.

The bump region is the one of every other metric: within ``arena.bump_window`` of a
bump's axis segment (docs/model.md §9.5). A run that diverged stops there (docs/model.md
§9.10), so its metrics cover fewer seconds than the others' (:func:`run_status`); a robot
of a contact engine (MuJoCo, DART: docs/model.md §10.5, §10.6) whose contact values pass
:data:`CONTACT_LIMITS` has left the road (:func:`robot_flags`). Any two or more engines of
:data:`ENGINES` are compared; the tables' columns follow the order the runs were made in.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from platoonlab.engine.result import RunResult
from platoonlab.metrics.tracking import summarize
from platoonlab.platoon.geometry import near_any_bump
from platoonlab.scenario.compile import CompiledScenario

#: The engines compare-engines knows, in their default column order.
ENGINES = ("embedded", "mujoco", "dart")
#: The engines with contact physics (wheel slip, pitch, lift in the run's ``extra``).
CONTACT_ENGINES = ("mujoco", "dart")
#: How tables, titles and captions name each engine.
ENGINE_LABELS = {"embedded": "embedded", "mujoco": "MuJoCo", "dart": "DART"}


def engines_of(results: dict[tuple[str, str], Any]) -> list[str]:
    """The engines of ``(engine, controller)``-keyed runs or metrics, in the order first seen.

    Parameters
    ----------
    results : dict of (str, str) to Any
        ``(engine, controller)`` -> a run, its metrics or its info.
    """
    return list(dict.fromkeys(e for e, _ in results))


def engine_words(engines: list[str] | tuple[str, ...], sep: str = " vs ") -> str:
    """The engines' labels joined: ``"embedded vs MuJoCo vs DART"``.

    Parameters
    ----------
    engines : sequence of str
        Engine names (:data:`ENGINE_LABELS`).
    sep : str
        What goes between two labels.
    """
    return sep.join(ENGINE_LABELS.get(e, e) for e in engines)


@dataclass(frozen=True)
class ContactLimits:
    """Contact values no robot on the road can show: past them it flipped or was lost.

    On MuJoCo a wheel torque beyond the grip spins the wheel up and, at slip speeds of
    tens of m/s, the soft contacts throw the robot off the road (docs/model.md §10.5);
    its metrics after that describe the contact model's artefact, not a platoon. The
    same limits flag DART's robots (docs/model.md §10.6).

    Attributes
    ----------
    slip_speed_factor : float
        A robot is *lost* once a wheel's slip (rim speed − ground speed, m/s) exceeds
        this many times the reference speed v_d (``platoon.speed``, docs/model.md §8.2).
    max_pitch_deg : float
        A robot has *flipped* once its chassis pitch exceeds this, in absolute value
        (deg).
    """

    slip_speed_factor: float = 10.0
    max_pitch_deg: float = 45.0


#: The limits every compare-engines table and page flags robots by.
CONTACT_LIMITS = ContactLimits()


def run_status(diverged_at: float | None, simulated_s: float) -> str:
    """A run's status cell: ``"diverged at 7.90 s"`` or ``"completed (75.00 s)"``.

    Parameters
    ----------
    diverged_at : float or None
        Time (s) of the control sample where the run diverged (docs/model.md §9.10);
        None: it completed.
    simulated_s : float
        The last sample's time (s).
    """
    if diverged_at is None:
        return f"completed ({simulated_s:.2f} s)"
    return f"diverged at {diverged_at:.2f} s"


def _first_time(t: np.ndarray, hit: np.ndarray) -> float:
    return float(t[int(np.argmax(hit))]) if hit.any() else float("nan")


def robot_flags(
    res: RunResult, world: CompiledScenario, limits: ContactLimits = CONTACT_LIMITS
) -> list[dict[str, Any]]:
    """Per robot of a contact engine's run: when it was first lost (slip) and flipped (pitch).

    Parameters
    ----------
    res : RunResult
        A MuJoCo or DART run (its ``extra`` holds ``wheel_slip_r/l`` in m/s and ``pitch`` in deg).
    world : CompiledScenario
        The compiled scenario of the run (its ``platoon.speed`` scales the slip limit).
    limits : ContactLimits
        The thresholds (default :data:`CONTACT_LIMITS`).

    Returns
    -------
    list of dict
        Per robot: ``lost_at_s`` and ``flipped_at_s`` (s, NaN when never) and ``contact``,
        ``"ok"`` or e.g. ``"flipped at 3.40 s (pitch 88°)"``, ``"lost at 2.10 s (wheel slip
        796 m/s > 20 m/s)"``, earliest first.
    """
    slip_limit = limits.slip_speed_factor * world.scenario.platoon.speed
    out = []
    for i in range(len(res.robots)):
        ws = np.maximum(np.abs(res.extra["wheel_slip_r"][i]), np.abs(res.extra["wheel_slip_l"][i]))
        pitch = np.abs(res.extra["pitch"][i])
        lost, flipped = ws > slip_limit, pitch > limits.max_pitch_deg
        t_lost, t_flip = _first_time(res.t, lost), _first_time(res.t, flipped)
        events = []
        if lost.any():
            events.append(
                (t_lost, f"lost at {t_lost:.2f} s (wheel slip {ws.max():.3g} m/s > {slip_limit:.3g} m/s)")
            )
        if flipped.any():
            events.append(
                (
                    t_flip,
                    f"flipped at {t_flip:.2f} s (pitch {pitch.max():.0f}° > {limits.max_pitch_deg:.0f}°)",
                )
            )
        out.append(
            {
                "lost_at_s": t_lost,
                "flipped_at_s": t_flip,
                "contact": ", ".join(text for _, text in sorted(events)) or "ok",
            }
        )
    return out


def bump_region(x: np.ndarray, y: np.ndarray, world: CompiledScenario) -> np.ndarray:
    """Samples within the arena's bump window of any bump (the metrics' bump region).

    Parameters
    ----------
    x, y : numpy.ndarray
        Positions (m), any matching shapes.
    world : CompiledScenario
        The compiled scenario (bumps and ``arena.bump_window``).

    Returns
    -------
    numpy.ndarray of bool
    """
    return near_any_bump(x, y, world.bumps, world.scenario.arena.bump_window)


def comparison_tables(
    metrics: dict[tuple[str, str], dict[str, Any]], controllers: list[str]
) -> dict[str, pd.DataFrame]:
    """Table I and II with one column ``"<controller> <engine>"`` per pair.

    Per controller one column per engine, side by side, the engines in the order of
    ``metrics``' keys.

    Parameters
    ----------
    metrics : dict
        ``(engine, controller) -> summarize(result)``, for every engine and controller.
    controllers : list of str
        Controller labels, in column order.

    Returns
    -------
    dict of str to DataFrame
        ``table1_tracking`` (RMS x, y error per robot, m) and ``table2_gap`` (RMS gap
        error along the path per pair, m).
    """
    engines = engines_of(metrics)
    first = metrics[(engines[0], controllers[0])]
    t1, t2 = [], []
    for i, rb in enumerate(first["robots"]):
        for axis in ("x", "y"):
            row: dict[str, Any] = {"robot": rb["name"], "position": axis}
            for c in controllers:
                for e in engines:
                    row[f"{c} {e}"] = metrics[(e, c)]["robots"][i][f"rms_{axis}"]
            t1.append(row)
    for i, pr in enumerate(first["pairs"]):
        row = {"pair": pr["name"]}
        for c in controllers:
            for e in engines:
                row[f"{c} {e}"] = metrics[(e, c)]["pairs"][i]["rms_gap"]
        t2.append(row)
    return {"table1_tracking": pd.DataFrame(t1), "table2_gap": pd.DataFrame(t2)}


def contact_summary(res: RunResult, world: CompiledScenario) -> list[dict[str, Any]]:
    """What only contact physics shows, per robot: slip speeds, pitch and bump transients.

    Parameters
    ----------
    res : RunResult
        A MuJoCo or DART run (its ``extra`` holds ``lateral_slip``, ``wheel_slip_r/l``,
        ``pitch`` and ``z``, the axle's height above its rest height; without ``z`` the
        lift is NaN).
    world : CompiledScenario
        The compiled scenario of the run.

    Returns
    -------
    list of dict
        Per robot: RMS and max lateral and wheel slip (m/s), max pitch (deg), and in the
        bump region the largest |v − v_c| (m/s) and the largest lift of the axle
        (``bump_lift_max``, m), NaN when the robot never got there; then the
        :func:`robot_flags` (``contact``, ``lost_at_s``, ``flipped_at_s``).
    """
    out = []
    flags = robot_flags(res, world)
    v = res.channel("v")
    near = bump_region(res.channel("x"), res.channel("y"), world)
    for i, name in enumerate(res.robots):
        lat = res.extra["lateral_slip"][i]
        ws = np.maximum(np.abs(res.extra["wheel_slip_r"][i]), np.abs(res.extra["wheel_slip_l"][i]))
        vc = res.channel("v_c")[i]
        rec = {
            "robot": name,
            "lateral_slip_rms": float(np.sqrt(np.mean(lat**2))),
            "lateral_slip_max": float(np.abs(lat).max()),
            "wheel_slip_rms": float(np.sqrt(np.mean(ws**2))),
            "wheel_slip_max": float(ws.max()),
            "pitch_max_deg": float(np.abs(res.extra["pitch"][i]).max()),
        }
        at_bump = near[i].any()
        rec["bump_speed_transient"] = float(np.abs(v[i] - vc)[near[i]].max()) if at_bump else float("nan")
        z = res.extra.get("z")
        rec["bump_lift_max"] = float(z[i][near[i]].max()) if at_bump and z is not None else float("nan")
        out.append(rec | flags[i])
    return out


def _stop_time(info: dict[str, Any]) -> float | None:
    """When a run of :func:`build_comparison`'s ``info`` diverged (s); None if it completed."""
    if not info.get("diverged"):
        return None
    at = info.get("diverged_at_s")
    return float(info["simulated_s"] if at is None else at)


def build_comparison(
    world: CompiledScenario,
    names: list[str],
    results: dict[tuple[str, str], RunResult],
    info: dict[tuple[str, str], dict[str, Any]],
) -> dict[str, Any]:
    """The tables, flags and warnings of the sim-to-sim report, from runs already made.

    A run that diverged stopped early (docs/model.md §9.10): its columns of Tables I and
    II are flagged with the time it stopped and a warning says its values cover fewer
    seconds; a robot of a contact engine (:data:`CONTACT_ENGINES`) past
    :data:`CONTACT_LIMITS` is flagged as lost or flipped in the contact table and the
    warnings.

    Parameters
    ----------
    world : CompiledScenario
        The scenario of the runs.
    names : list of str
        Controller labels, in column order.
    results, info
        As returned by :func:`platoonlab.cli.engine_runs.run_engines`: ``(engine, controller)``
        -> the run, and -> its ``simulated_s`` and ``diverged`` (message or None), with
        ``diverged_at_s`` (s) where known (else the run's last sample's time is used).

    Returns
    -------
    dict
        ``metrics`` (``(engine, controller)`` -> :func:`platoonlab.metrics.summarize`),
        ``tables`` (Tables I and II, :func:`comparison_tables`),
        ``contact`` (DataFrame, one row per contact engine, controller and robot, keyed by
        ``engine``, with the run's ``status`` and the robot's ``contact`` flag), ``runs`` (DataFrame, one
        row per engine and controller with its ``status``), ``status`` (``(engine,
        controller)`` -> :func:`run_status`), ``flags`` (column of Tables I
        and II -> status of a run that stopped early), ``stopped`` (one line per run that
        stopped early), ``robots`` (one line per contact-engine run with robots lost or
        flipped),
        ``warnings`` (``stopped`` then ``robots``) and ``headline`` (one line counting both,
        empty when there is nothing to flag).
    """
    metrics = {k: summarize(r) for k, r in results.items()}
    tables = comparison_tables(metrics, names)
    status = {k: run_status(_stop_time(v), v["simulated_s"]) for k, v in info.items()}
    touching = [e for e in engines_of(results) if e in CONTACT_ENGINES]
    contact = pd.DataFrame(
        [
            {"engine": e, "controller": c, "status": status[(e, c)], **row}
            for e in touching
            for c in names
            for row in contact_summary(results[(e, c)], world)
        ]
    )
    front = ["engine", "controller", "status", "robot", "contact"]
    contact = contact[front + [k for k in contact.columns if k not in front]]
    longest = max(v["simulated_s"] for v in info.values())
    flags: dict[str, str] = {}
    stopped, robots = [], []
    for (e, c), v in info.items():
        if v.get("diverged"):
            flags[f"{c} {e}"] = status[(e, c)]
            stopped.append(
                f"{c} on {e} diverged at {_stop_time(v):.2f} s ({v['diverged']}): its"
                f" values cover 0–{v['simulated_s']:.2f} s, the longest run's 0–{longest:.2f} s;"
                " its columns are not comparable with the others."
            )
    bad = contact[contact["contact"] != "ok"]
    for (e, c), sub in bad.groupby(["engine", "controller"], sort=False):
        robots.append(
            f"{c} on {e}: "
            + "; ".join(f"{r.robot} {r.contact}" for r in sub.itertuples())
            + ". Past these limits slip and pitch are the contact model's artefact"
            " (docs/model.md §10.5, §10.6), not a robot on the road."
        )
    parts = [f"{len(stopped)} of {len(info)} runs stopped early (diverged)"] if stopped else []
    if len(bad):
        on = engine_words(touching, " and ")
        parts.append(f"{len(bad)} of {len(contact)} {on} robots flipped or were lost")
    headline = "; ".join(parts) + (": see the flags in the tables and the notes." if parts else "")
    runs = pd.DataFrame(
        [dict(engine=e, controller=c, **v, status=status[(e, c)]) for (e, c), v in info.items()]
    )
    runs = runs[
        ["engine", "controller", "status"]
        + [k for k in runs.columns if k not in ("engine", "controller", "status")]
    ]
    return {
        "metrics": metrics,
        "tables": tables,
        "contact": contact,
        "runs": runs,
        "status": status,
        "flags": flags,
        "stopped": stopped,
        "robots": robots,
        "warnings": stopped + robots,
        "headline": headline,
    }

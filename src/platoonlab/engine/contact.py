"""What the contact-physics engines (MuJoCo, DART) share around the control step.

Both run the embedded engine's compiled control step on a one-world batch and supply
only the plant (docs/model.md §10.5, §10.6), through the one period loop of
:mod:`platoonlab.engine.contact_loop`: this module holds the scenario features they
refuse, the disturbance they apply held over a control period, the period split at the
robots' jitter steps (:func:`split_period`), and the
:class:`~platoonlab.engine.result.RunResult` they build from the recorded time series and
the control step's running metric sums, with the contact diagnostics of :data:`EXTRA`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from platoonlab.engine.contact_model import slope_covers_arena
from platoonlab.engine.features import hash_uniform
from platoonlab.engine.jitter import period_jitter
from platoonlab.engine.loop import Loop
from platoonlab.engine.result import RunResult
from platoonlab.model.disturbance import disturbance_law
from platoonlab.scenario.compile import PLAT, CompiledScenario

if TYPE_CHECKING:
    from platoonlab.engine.batch import Memory

#: Contact diagnostics kept in ``RunResult.extra``, each (R, K): body-frame lateral
#: velocity (m/s), rim speed minus the wheel centre's ground speed along the heading for
#: the right and left wheel (m/s), pitch (deg) and axle height above the road (m).
EXTRA = ("lateral_slip", "wheel_slip_r", "wheel_slip_l", "pitch", "z")


def unsupported_features(world: CompiledScenario) -> list[str]:
    """Scenario fields set to something the contact engines do not model (yet).

    One slope covering the whole floor runs, as tilted gravity (docs/model.md §10.5); more
    slopes, a slope with edges on the floor, ramps and rough road would need tilted geometry
    with edges, which the contact models do not build.

    Parameters
    ----------
    world : CompiledScenario
        The scenario.

    Returns
    -------
    list of str
        Dotted field names among ``arena.slopes`` (with why), ``arena.ramps``,
        ``arena.rough``, ``arena.wear``, ``arena.wet_patches`` and ``arena.friction_model``
        (anything but ``coulomb_viscous``); empty when MuJoCo and DART can run the scenario.
    """
    sc = world.scenario
    ar = sc.arena
    slopes = "arena.slopes (only one slope covering the whole arena: others need tilted geometry with edges)"
    found = {
        slopes: bool(ar.slopes) and not slope_covers_arena(world),
        "arena.ramps (tilted geometry with edges)": bool(ar.ramps),
        "arena.rough (tilted geometry with edges)": ar.rough is not None,
        "arena.wear": ar.wear is not None,
        "arena.wet_patches": bool(ar.wet_patches),
        "arena.friction_model": ar.friction_model != "coulomb_viscous",
    }
    return [k for k, v in found.items() if v]


def contact_result(
    world: CompiledScenario,
    controller_name: str,
    state_names: list[str],
    engine: str,
    log: np.ndarray,
    acc: np.ndarray,
    extra: dict[str, np.ndarray],
    n: int,
) -> RunResult:
    """The run's first ``n`` samples as a RunResult, with the control step's metric sums.

    Parameters
    ----------
    world : CompiledScenario
        The scenario.
    controller_name : str
        The controller's name.
    state_names : list of str
        Names of the controller's internal states.
    engine : str
        The engine's name (``"mujoco"``, ``"dart"``).
    log : ndarray, shape (R, K, channels)
        The one world's recorded time series.
    acc : ndarray, shape (R, n_acc)
        The one world's running metric sums, fed at each control instant by the shared
        control step (:func:`platoonlab.engine.recording.record`, docs/model.md §9), the
        accumulator the embedded engine reports; copied.
    extra : dict of str to ndarray
        The contact diagnostics, each (R, K).
    n : int
        Samples to keep (all of them, or those before a divergence).
    """
    Tc = world.scenario.timing.control_period
    return RunResult(
        scenario=world.scenario.name,
        controller=controller_name,
        engine=engine,
        robots=list(world.names),
        t=np.arange(n) * Tc,
        log=log[:, :n],
        acc=acc.copy(),
        zone_names=list(world.zone_names),
        n_bumps=world.bumps.shape[0],
        state_names=state_names,
        gap=float(world.plat_p[PLAT["gap"]]),
        duration=(n - 1) * Tc,
        extra={key: a[:, :n] for key, a in extra.items()},
    )


def disturbance_at(dp: np.ndarray, seed: np.uint64, r: int, k: int, t: float) -> tuple[float, float]:
    """(d_v, d_ω) of robot r at time t in control period k, held over the period.

    Constant + sinusoid + the embedded engine's counter-based noise of the period
    (docs/model.md §5.1):

        d_v = d_v0 + a_v sin(2π f t) + n_v · u(seed, 2r + 1, k)
        d_ω = d_ω0 + a_ω sin(2π f t) + n_ω · u(seed, 2r + 2, k)

    with u the counter-based uniform in [−1, 1)
    (:func:`platoonlab.engine.features.hash_uniform`). Unlike the embedded engine, which
    evaluates the sinusoid at each RK4 stage, the contact engines hold it over the period.

    Parameters
    ----------
    dp : ndarray, shape (7,)
        The robot's row of ``CompiledScenario.dist_p``: (d_v0 (N), d_ω0 (N·m),
        a_v (N), a_ω (N·m), f (Hz), n_v (N), n_ω (N·m)).
    seed : numpy.uint64
        The scenario's ``seed``.
    r : int
        Robot index (0: the leader).
    k : int
        Control period index (the noise is drawn once per period).
    t : float
        Time at which the sinusoid is evaluated (s); the engine passes t_k = k·T_c.

    Returns
    -------
    (float, float)
        d_v (N) and d_ω (N·m).
    """
    f, tq, fa, ta, freq, fn, tn = (float(v) for v in dp)
    sa = math.sin(2.0 * math.pi * freq * t)
    nv = nw = 0.0
    if fn > 0.0 or tn > 0.0:
        nv = fn * hash_uniform(seed, np.uint64(2 * r + 1), np.uint64(k))
        nw = tn * hash_uniform(seed, np.uint64(2 * r + 2), np.uint64(k))
    return disturbance_law.py_func(f, fa, sa, nv), disturbance_law.py_func(tq, ta, sa, nw)


def split_period(
    lp: Loop | None,
    k: int,
    n_sub: int,
    wheels: Callable[[int, float, float], None],
    step: Callable[[int], None],
    mem: Memory,
) -> None:
    """Advance control period k of a one-world batch, each robot's torques taking effect at its j (§5.6).

    The engine has set every robot's wheels to the period's torques (``mem``). Without
    jitter this is ``step(n_sub)``. With it, robot r's wheels get back the torques applied
    before (``lp.before``) for its first j_r = :func:`~platoonlab.engine.jitter.period_jitter`
    steps, the engine steps to each distinct j in turn, and the robots whose j it reached
    get the period's torques; the period's torques are then those applied before the next.

    Parameters
    ----------
    lp : Loop or None
        The batch's loop timing (``Batch.loop``); writes ``before`` and ``drawn`` of world 0.
    k : int
        The control period.
    n_sub : int
        Physics steps per period.
    wheels : callable
        ``wheels(r, tau_r, tau_l)`` sets robot r's wheel torques (N·m) on the engine.
    step : callable
        ``step(n)`` advances the engine n physics steps (n ≥ 1).
    mem : Memory
        The period's applied wheel torques ``tq_r``, ``tq_l``, (R, 1).
    """
    if lp is None or lp.jitter[0] == 0:
        step(n_sub)
        return
    n_r = mem.tq_r.shape[0]
    js = [period_jitter(lp, 0, r, k) for r in range(n_r)]
    for r, j in enumerate(js):
        lp.drawn[0, r] = j
        if j > 0:
            wheels(r, float(lp.before[0, r, 0]), float(lp.before[0, r, 1]))
    a = 0
    for e in sorted({j for j in js if j > 0}):
        step(e - a)
        a = e
        for r, j in enumerate(js):
            if j == e:
                wheels(r, float(mem.tq_r[r, 0]), float(mem.tq_l[r, 0]))
    step(n_sub - a)
    lp.before[0, :, 0] = mem.tq_r[:, 0]
    lp.before[0, :, 1] = mem.tq_l[:, 0]

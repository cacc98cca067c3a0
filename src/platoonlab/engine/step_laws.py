"""What a Python controller brings to the step API, and the built-in laws run from Python.

:func:`placeholder` is the controller record of a controller that runs in Python (its
law never runs in the kernel); :func:`apply_law` runs a compiled law on every robot of a
:class:`~platoonlab.engine.stepping.StepBatch` between its two phases, as the kernel does
(``docs/model.md`` §7.5), for Python code that drives a batch with a built-in law (the
Gymnasium env's baseline policies).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from platoonlab.control.base import DynamicController
from platoonlab.control.baselines import constant_law
from platoonlab.engine.jit import njit


def placeholder(name: str = "python", state_names: Sequence[str] = ()) -> DynamicController:
    """The controller record of a Python controller (its law never runs in the kernel).

    Parameters
    ----------
    name : str
        The controller label of the results.
    state_names : sequence of str
        Names of the controller state the caller logs (as z0…, at most 8); the record's
        initial state is that many zeros.

    Returns
    -------
    DynamicController
        Of type ``"python"``, carrying :func:`~platoonlab.control.baselines.constant_law`
        as a stand-in law.
    """
    n = len(state_names)
    return DynamicController(name, "python", constant_law, np.zeros(2), np.zeros(n), tuple(state_names))


@njit(cache=True)
def apply_law(
    law: Callable[..., None],
    params: np.ndarray,
    state: np.ndarray,
    inp: np.ndarray,
    period: float,
    out: np.ndarray,
    alive: np.ndarray,
) -> None:
    """A compiled law ``law(p, z, inp, dt, out)`` for every robot of every live world.

    What the kernel does between the two phases, for Python code that drives a
    :class:`StepBatch` with a built-in law (baseline policies). The law is sampled and
    held: it runs once per control period (docs/model.md §7.5).

    Parameters
    ----------
    law : callable
        A numba ``@njit`` law ``law(p, z, inp, dt, out)`` (see
        :mod:`platoonlab.control.asmc`).
    params : ndarray, shape (W, R, NP)
        Each robot's packed law parameters.
    state : ndarray, shape (W, R, ≥ n_state)
        Each robot's controller state, updated in place.
    inp : ndarray, shape (W, R, 8)
        Law inputs of the instant, in the order of ``LAW_INPUTS``:
        (e_v, e_ω, v, ω, v_c, ω_c, v̇_c, ω̇_c) in m/s, rad/s, m/s², rad/s²
        (:attr:`StepBatch.inp`).
    period : float
        Control period T_c (s).
    out : ndarray, shape (W, R, 6)
        Written with (F, τ, s_v, s_ω, ρ_v, ρ_ω): body force (N), torque (N·m) and the
        law's diagnostics.
    alive : ndarray of bool, shape (W,)
        Worlds to compute (:attr:`StepBatch.alive`); the others are left as they are.
    """
    for w in range(inp.shape[0]):
        if alive[w]:
            for r in range(inp.shape[1]):
                law(params[w, r], state[w, r], inp[w, r], period, out[w, r])

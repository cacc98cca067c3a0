"""The built-in dynamic laws behind one compiled switch, so that one loop serves them all.

Every built-in law (docs/model.md §7) has the signature ``law(p, z, inp, dt, out)``. The
engines' control step calls :func:`builtin_law` with the law's number of the world
(``batch.ctrl.law[w]``, from :func:`law_id`), which runs that law inlined: the run loop is
compiled once for all built-in laws instead of once per law, and a batch may mix them. A
user law (a plugin's, or one given to ``register_controller``) is not in the switch: its
loop is a copy compiled for it (:mod:`platoonlab.engine.kernel`).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from platoonlab.control.asmc import proposed_asmc_law, standard_asmc_law
from platoonlab.control.baselines import constant_law, pid_law
from platoonlab.engine.jit import copy_for, inner

#: The built-in laws and their numbers in ``batch.ctrl.law``.
BUILTIN_LAWS: dict[Callable[..., None], int] = {
    proposed_asmc_law: 0,
    standard_asmc_law: 1,
    pid_law: 2,
    constant_law: 3,
}
#: The law number of a world run by a user law.
USER_LAW = -1


def law_id(law: Callable[..., None]) -> int:
    """The number of ``law`` in :data:`BUILTIN_LAWS`, or :data:`USER_LAW`.

    Parameters
    ----------
    law : callable
        A controller's compiled law.
    """
    return BUILTIN_LAWS.get(law, USER_LAW)


# The step's copies of the laws (inlined, no wrappers; the ones Python calls keep theirs).
_proposed = copy_for(proposed_asmc_law, "in_step")
_standard = copy_for(standard_asmc_law, "in_step")
_pid = copy_for(pid_law, "in_step")
_constant = copy_for(constant_law, "in_step")


@inner(forceinline=True)
def builtin_law(law: int, p: np.ndarray, z: np.ndarray, inp: np.ndarray, dt: float, out: np.ndarray) -> None:
    """Run built-in law number ``law`` (:data:`BUILTIN_LAWS`) on one robot.

    Parameters
    ----------
    law : int
        The law's number (:func:`law_id`); any other number leaves ``out`` as it is.
    p, z, inp : ndarray
        The robot's law parameters, controller state (updated in place) and law inputs.
    dt : float
        The control period T_c (s).
    out : ndarray
        Written with (F, τ, s_v, s_ω, ρ_v, ρ_ω).
    """
    if law == 0:
        _proposed(p, z, inp, dt, out)
    elif law == 1:
        _standard(p, z, inp, dt, out)
    elif law == 2:
        _pid(p, z, inp, dt, out)
    elif law == 3:
        _constant(p, z, inp, dt, out)

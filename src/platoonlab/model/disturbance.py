"""The external disturbances d_v, d_ω of the force and torque dynamics (docs/model.md §5.1)."""

from __future__ import annotations

from platoonlab.engine.jit import njit


@njit(cache=True, forceinline=True)
def disturbance_law(constant: float, amplitude: float, sine: float, noise: float) -> float:
    """One disturbance, ``d = d_0 + a sin(2π f t) + n_k`` (docs/model.md §5.1), sine given.

    In this order of operations; every engine and analysis computes d_v and d_ω here (the
    compiled plants inline it, the contact engines and the analyses' numpy plant call its
    ``py_func``, on arrays in the latter).

    Parameters
    ----------
    constant : float
        The constant part d_0 (N or N·m).
    amplitude : float
        The sinusoid's amplitude a (N or N·m).
    sine : float
        sin(2π f t) at the time wanted (0 where no world has a sinusoid).
    noise : float
        The seeded noise n_k of the control period, held over it (N or N·m).
    """
    return constant + amplitude * sine + noise

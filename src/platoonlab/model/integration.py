"""The classical RK4 step of a robot's state, once for every plant (docs/model.md §10.1).

The embedded engine's two plants, the block plant that integrates 16 lanes at once and
the point-wise plant of the plant extensions, both advance (x, y, θ, v, ω) with
:func:`rk4_step` over their own right-hand side, so the method's stages and weights are
written here only.
"""

from __future__ import annotations

from collections.abc import Callable

from platoonlab.engine.jit import inner

#: The state (x, y, θ, v, ω) and its time derivative: five floats.
State = tuple[float, float, float, float, float]


@inner(inline="always", cache=False)
def _along(q: State, h: float, k: State) -> State:
    """``q + h·k``, component by component: the state a stage evaluates at."""
    return (q[0] + h * k[0], q[1] + h * k[1], q[2] + h * k[2], q[3] + h * k[3], q[4] + h * k[4])


@inner(inline="always", cache=False)
def rk4_step(
    f: Callable[..., tuple[State, bool]],
    q: State,
    dt: float,
    ctx: tuple,
    d_start: tuple,
    d_mid: tuple,
    d_end: tuple,
) -> tuple[State, bool]:
    """One classical RK4 step of ``q̇ = f(q, ctx, d)`` over ``dt`` (docs/model.md §10.1).

        k1 = f(q, d_start),             k2 = f(q + (dt/2) k1, d_mid),
        k3 = f(q + (dt/2) k2, d_mid),   k4 = f(q + dt k3, d_end),
        q ← q + (dt/6)(k1 + 2 k2 + 2 k3 + k4),

    in this order of operations. ``d`` is what the right-hand side holds per stage time
    (the disturbances at t, t + dt/2 and t + dt, §5.1); ``ctx`` what it holds over the
    step. Inlined in numba's IR into each caller (``f`` is a compiled function the caller
    passes), so it is compiled there only, not on its own and again inside the caller.

    Parameters
    ----------
    f : numba dispatcher
        The right-hand side ``f(q, ctx, d) -> (q̇, ok)``: the derivative of (x, y, θ, v, ω)
        and a flag the step ands over its four stages.
    q : tuple of float
        The state (x, y, θ, v, ω) at the start of the step (m, m, rad, m/s, rad/s).
    dt : float
        The step (s).
    ctx : tuple
        Passed to every stage as it is.
    d_start, d_mid, d_end : tuple
        Passed to the first, the two middle and the last stage.

    Returns
    -------
    tuple
        The state at the end of the step, and the ``and`` of the stages' flags.
    """
    h = 0.5 * dt
    k1, ok1 = f(q, ctx, d_start)
    k2, ok2 = f(_along(q, h, k1), ctx, d_mid)
    k3, ok3 = f(_along(q, h, k2), ctx, d_mid)
    k4, ok4 = f(_along(q, dt, k3), ctx, d_end)
    s6 = dt / 6.0
    out = (
        q[0] + s6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]),
        q[1] + s6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]),
        q[2] + s6 * (k1[2] + 2 * k2[2] + 2 * k3[2] + k4[2]),
        q[3] + s6 * (k1[3] + 2 * k2[3] + 2 * k3[3] + k4[3]),
        q[4] + s6 * (k1[4] + 2 * k2[4] + 2 * k3[4] + k4[4]),
    )
    return out, ok1 & ok2 & ok3 & ok4

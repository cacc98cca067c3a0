"""A user's law that fails inside a run: one line naming the law, what failed and where.

A built-in law cannot fail; a user's law (a plugin's, or one given to
``register_controller``) can, in three ways, each turned into :class:`LawFailed` (exit 2,
like any other bad input; docs/architecture.md):

- it raises while the run goes (an ``assert``, a ``raise``, a division by zero): the
  kernel's copy of the step that calls a user law notes the robot and the control
  sample before each call and clears them after it (``rec.status`` of the world, whose
  cause stays OK), so the message names the robot and the instant;
- it indexes past one of its arrays (``z[40]``): the kernel's copy of the law is
  bounds-checked and raises IndexError (the same path);
- it writes a state slot past its own state but inside the row of
  :data:`~platoonlab.control.base.MAX_STATE` slots (``z[5]`` of a law with 4): those slots
  start at 0 and nothing else writes them, so any other value after a run is the law's.

The built-in laws' kernels are compiled without any of it (docs/model.md §7 gives the
law's inputs and outputs).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator, Sequence

import numpy as np

from platoonlab.control.base import DynamicController
from platoonlab.engine.layout import OK, STATUS_CAUSE, STATUS_ROBOT, STATUS_SAMPLE
from platoonlab.errors import LawFailed, PlatoonlabError


def is_user_law(law: object) -> bool:
    """Whether ``law`` is a user's law (not one of the kernel's built-ins).

    Parameters
    ----------
    law : callable
        A controller's compiled law.
    """
    from platoonlab.engine.builtin_laws import BUILTIN_LAWS

    return law not in BUILTIN_LAWS


def law_name(c: DynamicController) -> str:
    """``controller 'NAME' (law TYPE)``: how the messages name a controller and its law.

    Parameters
    ----------
    c : DynamicController
        The controller.
    """
    return f"controller {c.name!r} (law {c.kind})"


def _compile_reason(exc: BaseException) -> str:
    """The line of a numba compile error that says what is wrong."""
    lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
    useful = [ln for ln in lines if not ln.startswith(("Failed in ", "During:", "File ", "- ", "^"))]
    return (useful or lines or [type(exc).__name__])[0][:200]


def failure(
    exc: BaseException,
    controllers: Sequence[DynamicController],
    names: Sequence[Sequence[str]],
    status: np.ndarray,
    period: float,
) -> LawFailed:
    """The one-line :class:`LawFailed` of an exception raised by running a user's law.

    Parameters
    ----------
    exc : BaseException
        What the kernel (or the compiler) raised.
    controllers : sequence of DynamicController
        The batch's controllers, one per world.
    names : sequence of sequence of str
        Each world's robot names.
    status : ndarray
        The batch's ``rec.status`` (W, NSTATUS): the world whose law was running when it
        raised has a positive sample (the sample + 1) and an OK cause.
    period : float
        The control period T_c (s).
    """
    from numba.core.errors import NumbaError

    if isinstance(exc, NumbaError):
        return LawFailed(
            f"{law_name(controllers[0])}: cannot be compiled into the engine: {_compile_reason(exc)}"
        )
    text = str(exc).strip().splitlines()
    what = f"{type(exc).__name__}: {text[0][:200]}" if text else type(exc).__name__
    if isinstance(exc, IndexError):
        c = controllers[0]
        what += (
            f" (an index past one of the law's arrays, of lengths z {c.state0.size}, p"
            f" {c.params.size}, inp 8, out 6)"
        )
    n = min(len(controllers), status.shape[0])
    running = [i for i in range(n) if status[i, STATUS_CAUSE] == OK and status[i, STATUS_SAMPLE] > 0]
    if not running:
        return LawFailed(f"{law_name(controllers[0])} raised {what}")
    i = running[0]
    robot = names[i][int(status[i, STATUS_ROBOT])]
    t = (int(status[i, STATUS_SAMPLE]) - 1) * period
    world = f", world {i}" if n > 1 else ""
    return LawFailed(f"{law_name(controllers[i])} raised {what} at {robot}, t = {t:.3f} s{world}")


@contextlib.contextmanager
def guarded(
    controllers: Sequence[DynamicController],
    names: Sequence[Sequence[str]],
    status: np.ndarray,
    period: float,
) -> Iterator[None]:
    """Turn what a user's law raises inside the ``with`` into :class:`LawFailed`.

    Nothing is caught for a built-in law, nor platoonlab's own errors.

    Parameters
    ----------
    controllers : sequence of DynamicController
        The batch's controllers, one per world.
    names : sequence of sequence of str
        Each world's robot names.
    status : ndarray
        The batch's ``rec.status`` (see :func:`failure`).
    period : float
        The control period T_c (s).
    """
    if not controllers or not is_user_law(controllers[0].law):
        yield
        return
    try:
        yield
    except PlatoonlabError:
        raise
    except Exception as exc:  # noqa: BLE001 - any failure of user code is one line
        raise failure(exc, controllers, names, status, period) from None


def check_state_slots(
    controllers: Sequence[DynamicController], names: Sequence[Sequence[str]], state: np.ndarray
) -> None:
    """Refuse a run whose user law wrote a state slot past its own state.

    Parameters
    ----------
    controllers : sequence of DynamicController
        The batch's controllers, one per world.
    names : sequence of sequence of str
        Each world's robot names.
    state : ndarray
        The batch's controller states (Wp, R, MAX_STATE); the slots of a world past its
        controller's ``state0.size`` started at 0.

    Raises
    ------
    LawFailed
        Naming the controller, the first slot written and the robot.
    """
    if not controllers or not is_user_law(controllers[0].law):
        return
    for i, c in enumerate(controllers[: state.shape[0]]):
        extra = state[i, :, c.state0.size :]
        hit = np.argwhere(extra != 0.0)
        if hit.size:
            r, q = (int(v) for v in hit[0])
            raise LawFailed(
                f"{law_name(c)} wrote z[{c.state0.size + q}] ({names[i][r]}), past its state"
                f" of length {c.state0.size}: its pack() must return a longer state"
            )

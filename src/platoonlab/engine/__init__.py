"""Engines: the embedded compiled engine (default), MuJoCo and DART contact physics.

Every engine exposes ``run(world, controller, *, log=True) -> RunResult``; the CLI
and the pipeline pick one by name through :func:`get_engine`.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable

from platoonlab.engine.result import RunResult
from platoonlab.errors import MissingExtra, ScenarioError

#: engine name -> (module, install hint when its extra is missing)
ENGINES: dict[str, tuple[str, str]] = {
    "embedded": ("platoonlab.engine.embedded", ""),
    "mujoco": ("platoonlab.engine.mujoco_engine", "pip install 'platoonlab[mujoco]'"),
    "dart": ("platoonlab.engine.dart_engine", "pip install 'platoonlab[dart]'"),
}


def get_engine(name: str) -> Callable[..., RunResult]:
    """The ``run`` function of the named engine, with a clear error if unavailable.

    Parameters
    ----------
    name : str
        An engine of :data:`ENGINES`: ``"embedded"``, ``"mujoco"`` or ``"dart"``.

    Returns
    -------
    callable
        ``run(world, controller, *, log=True) -> RunResult``.

    Raises
    ------
    ScenarioError
        For an unknown engine name.
    MissingExtra
        When the engine's optional dependency (``mujoco``, ``dartpy``) is not installed.
    """
    if name not in ENGINES:
        raise ScenarioError(f"engine: unknown {name!r}, accepted: {', '.join(ENGINES)}")
    module, _hint = ENGINES[name]
    try:
        mod = importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name and not exc.name.startswith("platoonlab"):
            raise MissingExtra(exc.name.split(".")[0]) from None
        raise ScenarioError(f"engine {name!r} is not available in this version") from None
    return mod.run


__all__ = ["ENGINES", "RunResult", "get_engine"]

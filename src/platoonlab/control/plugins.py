"""Compiled controller plugins: ``type = "package.module:Name"`` or an entry point.

A scenario's ``[controllers.NAME]`` may name, instead of a built-in type,

- ``type = "package.module:Name"``: the :class:`~platoonlab.control.base.ControllerPlugin`
  ``Name`` of an importable module (installed, on ``PYTHONPATH``, or in the current
  folder), or
- ``type = "name"``: an entry point ``name`` of the group ``platoonlab.controllers``
  (``[project.entry-points."platoonlab.controllers"]`` in the plugin's
  ``pyproject.toml``) whose value is such a ``package.module:Name``.

The plugin's law is compiled into the engines' control step like a built-in law
(``docs/model.md`` §7 gives the law's inputs and outputs), so it runs at kernel speed on
both engines, in sweeps and in ``tune``. A plugin that cannot be imported, is not a
``ControllerPlugin``, has a law of the wrong signature, a config that does not validate
or a law that fails on a first call is refused with one line naming the controller.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import inspect
import os
import re
import sys
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, ValidationError

from platoonlab.control.base import (
    CONTROLLER_TYPES,
    MAX_STATE,
    ControllerPlugin,
    ControllerType,
    DynamicController,
)
from platoonlab.validation import format_validation_error

#: The entry-point group that plugin packages register their controllers under.
ENTRY_POINT_GROUP = "platoonlab.controllers"
_DOTTED = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*")
_CHECKED: set[int] = set()


class PluginError(ValueError):
    """A controller type that cannot be used (the message is one line)."""


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0][:200]}" if text else type(exc).__name__


def _entry_point(kind: str) -> str | None:
    for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
        if ep.name == kind:
            return ep.value
    return None


def _accepted() -> str:
    builtin = sorted(k for k, v in CONTROLLER_TYPES.items() if not v.plugin)
    return (
        f"accepted: {builtin}, a plugin 'package.module:Name' or an entry point of the group"
        f" {ENTRY_POINT_GROUP}"
    )


def _import(module: str) -> Any:
    """Import ``module``, the current folder searched last."""
    here = os.getcwd()
    if here not in sys.path and "" not in sys.path:
        sys.path.append(here)
    try:
        return importlib.import_module(module)
    except Exception as exc:  # noqa: BLE001 - any failure of user code is one line
        raise PluginError(f"cannot import the module {module!r} ({_first_line(exc)})") from None


def resolve(kind: str) -> ControllerPlugin:
    """The :class:`ControllerPlugin` that a ``type`` value names (see the module).

    Parameters
    ----------
    kind : str
        ``"package.module:Name"`` or the name of an entry point.

    Raises
    ------
    PluginError
        Unknown type, import failure, not a plugin, or a law of the wrong signature.
    """
    spec = kind if ":" in kind else _entry_point(kind)
    if spec is None:
        raise PluginError(f"unknown {kind!r}, {_accepted()}")
    module, _, attr = spec.partition(":")
    if not (_DOTTED.fullmatch(module) and _DOTTED.fullmatch(attr)):
        raise PluginError(f"{kind!r} is not of the form 'package.module:Name'")
    obj: Any = _import(module)
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise PluginError(f"the module {module!r} has no attribute {attr!r}")
        obj = getattr(obj, part)
    if not isinstance(obj, ControllerPlugin):
        raise PluginError(f"{spec} is a {type(obj).__name__}, not a platoonlab ControllerPlugin")
    law = obj.law
    if not hasattr(law, "py_func"):
        raise PluginError(f"{spec}: the law must be a numba @njit function law(p, z, inp, dt, out)")
    n_args = len(inspect.signature(law.py_func).parameters)
    if n_args != 5:
        raise PluginError(f"{spec}: the law takes {n_args} arguments, expected law(p, z, inp, dt, out)")
    if not (isinstance(obj.config, type) and issubclass(obj.config, BaseModel)):
        raise PluginError(f"{spec}: config must be a pydantic model class")
    return obj


def typed_config(kind: str, base: type[BaseModel], *, extra: str | None = "forbid") -> type[BaseModel]:
    """``base`` with the scenario's ``type`` key added (``type: Literal[kind]``, default ``kind``).

    What a scenario's ``[controllers.NAME]`` table is validated by, and what
    :func:`~platoonlab.control.base.build_controller` reads ``type`` from: a subclass of
    ``base``, so that a builder receives an instance of its own model.

    Parameters
    ----------
    kind : str
        The registered type.
    base : type of pydantic.BaseModel
        The user's config, without a ``type`` field.
    extra : str or None
        pydantic's ``extra`` of the subclass (``"forbid"``: a misspelt key is refused);
        None keeps ``base``'s own setting, ``"forbid"`` if it has none.

    Returns
    -------
    type of pydantic.BaseModel
        The subclass, named and documented as ``base``; with ``extra`` None, ``base``
        itself when it declares a ``type`` field (which must then be ``Literal[kind]``).

    Raises
    ------
    ValueError
        ``base`` is not a pydantic model class.
    """
    if not (isinstance(base, type) and issubclass(base, BaseModel)):
        raise ValueError(f"controller type {kind!r}: config must be a pydantic model class")
    if extra is None and "type" in base.model_fields:
        return base
    policy = extra or base.model_config.get("extra") or "forbid"
    ns = {
        "__annotations__": {"type": Literal[kind]},  # type: ignore[valid-type]
        "type": kind,
        "model_config": ConfigDict(**{**base.model_config, "extra": policy}),
        "__module__": base.__module__,
        "__doc__": base.__doc__,
        "__qualname__": base.__qualname__,
    }
    return type(base.__name__, (base,), ns)


#: Filled past a law's state in its first call: a law that writes there writes past its state.
_CANARY = -7.25e-301


def first_call(kind: str, law: Any, params: np.ndarray, state0: np.ndarray) -> None:
    """Call ``law`` once on zero inputs; refuse it if it fails or writes past its state.

    The state is the head of a longer buffer filled with a canary value, so that a write
    a few dozen slots past it (``z[40]`` of a law with 4) is seen, not silently accepted
    (in a run, the kernel's bounds-checked copy of the law catches it too:
    :mod:`platoonlab.engine.law_guard`).

    Parameters
    ----------
    kind : str
        The controller type, named in the message.
    law : callable
        The compiled law ``law(p, z, inp, dt, out)``.
    params : ndarray
        Its packed parameters.
    state0 : ndarray
        Its initial state.

    Raises
    ------
    PluginError
        The law raises, or writes past its state.
    """
    buf = np.full(MAX_STATE + 64, _CANARY)
    buf[: state0.size] = state0
    out = np.zeros(6)
    try:
        law(params.copy(), buf[: state0.size], np.zeros(8), 0.01, out)
    except Exception as exc:  # noqa: BLE001 - typing errors, wrong arity, user bugs
        raise PluginError(f"{kind}: the law fails on a first call ({_first_line(exc)})") from None
    past = np.flatnonzero(buf[state0.size :] != _CANARY)
    if past.size:
        raise PluginError(
            f"{kind}: the law writes z[{state0.size + int(past[0])}], past its state of"
            f" length {state0.size} (make pack() return a longer state)"
        )


def _builder(kind: str, plugin: ControllerPlugin) -> Any:
    def build(name: str, config: Any) -> DynamicController:
        try:
            p, z = plugin.pack(config)
            params = np.ascontiguousarray(np.asarray(p, dtype=np.float64).reshape(-1))
            state0 = np.ascontiguousarray(np.asarray(z, dtype=np.float64).reshape(-1))
        except Exception as exc:  # noqa: BLE001
            raise PluginError(f"{kind}: pack(config) failed ({_first_line(exc)})") from None
        if state0.size > MAX_STATE:
            raise PluginError(f"{kind}: the state has {state0.size} entries, at most {MAX_STATE}")
        names = tuple(plugin.state_names) or tuple(f"z{i}" for i in range(state0.size))
        if len(names) != state0.size:
            raise PluginError(f"{kind}: {len(names)} state_names for a state of {state0.size}")
        if id(plugin.law) not in _CHECKED:
            first_call(kind, plugin.law, params, state0)
            _CHECKED.add(id(plugin.law))
        return DynamicController(name, kind, plugin.law, params, state0, names, tuple(plugin.adaptive))

    return build


def load_plugin(kind: str) -> ControllerType:
    """Resolve, check and register the plugin that ``kind`` names; return its type.

    Parameters
    ----------
    kind : str
        ``"package.module:Name"`` or the name of an entry point.
    """
    if not isinstance(kind, str):
        raise PluginError(f"unknown {kind!r}, {_accepted()}")
    plugin = resolve(kind)
    ctype = ControllerType(
        typed_config(kind, plugin.config),
        _builder(kind, plugin),
        plugin.description or f"plugin {kind}",
        plugin=True,
    )
    dict.__setitem__(CONTROLLER_TYPES, kind, ctype)
    return ctype


def validate_controller(name: str, kind: str, cfg: dict[str, Any]) -> BaseModel:
    """The validated config of a scenario's ``[controllers.NAME]`` (its type loaded on first use).

    A plugin's law is also checked by building it (:func:`first_call`).

    Parameters
    ----------
    name : str
        The controller's name.
    kind : str
        Its ``type``.
    cfg : dict
        Its table, ``type`` included.

    Raises
    ------
    ValueError
        One line naming ``controllers.NAME`` (or the key at fault) and what is wrong.
    """
    try:
        ctype = CONTROLLER_TYPES[kind]  # a plugin is loaded on first use
    except PluginError as exc:
        raise ValueError(f"controllers.{name}.type: {exc}") from None
    try:
        config = ctype.config.model_validate(cfg)
    except ValidationError as exc:
        raise ValueError(format_validation_error(exc, prefix=f"controllers.{name}")) from None
    if ctype.plugin:
        try:
            ctype.build(name, config)
        except PluginError as exc:
            raise ValueError(f"controllers.{name}: {exc}") from None
    return config

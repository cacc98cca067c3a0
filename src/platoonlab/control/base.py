"""One interface for every dynamic controller, and the registry the CLI reads.

A dynamic controller is a compiled *law* plus its packed parameters and initial
state (see :mod:`platoonlab.control.asmc` for the law signature). The embedded engine
compiles one kernel per law, the MuJoCo engine calls the same law from Python, and the
CLI and reports see only :class:`DynamicController`. The built-in laws' configuration
models are in :mod:`platoonlab.control.configs` (re-exported here).

To plug in your own controller, write a law with numba's ``@njit`` and the signature
``law(p, z, inp, dt, out)`` and a pydantic config model, and either call
:func:`register_controller` or expose a :class:`ControllerPlugin` that a scenario names
by ``type = "package.module:Name"`` (or an entry point of the group
``platoonlab.controllers``; see :mod:`platoonlab.control.plugins`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from pydantic import BaseModel

from platoonlab.control import asmc, baselines

# The built-ins' configuration tables live in platoonlab.control.configs; they stay importable from here.
from platoonlab.control.configs import ConstantConfig, PIDConfig, ProposedASMCConfig, StandardASMCConfig
from platoonlab.control.configs import ProposedGains as ProposedGains
from platoonlab.control.configs import StandardGains as StandardGains

#: Maximum controller state length and the diagnostics written by every law.
MAX_STATE = 8
DIAGNOSTICS = ("s_v", "s_w", "rho_v", "rho_w")


@dataclass(frozen=True)
class DynamicController:
    """A dynamic controller as every engine sees it.

    Attributes
    ----------
    name : str
        The label used in tables and files (the scenario's key, e.g. ``"proposed"``).
    kind : str
        The registered type (e.g. ``"proposed_asmc"``).
    law : callable
        Compiled law ``law(p, z, inp, dt, out)``.
    params : ndarray
        Packed parameters ``p``.
    state0 : ndarray
        Initial controller state ``z`` (length ≤ :data:`MAX_STATE`).
    state_names : tuple of str
        Names of the entries of ``z`` (for logs and plots).
    adaptive : tuple of int
        Indices into ``z`` that hold adaptive gains.
    """

    name: str
    kind: str
    law: Callable[..., None]
    params: np.ndarray
    state0: np.ndarray
    state_names: tuple[str, ...]
    adaptive: tuple[int, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        if self.state0.size > MAX_STATE:
            raise ValueError(f"controller {self.name}: state longer than {MAX_STATE}")


def _build_proposed(name: str, c: ProposedASMCConfig) -> DynamicController:
    sw = asmc.SWITCH_SIGN if c.switching == "sign" else asmc.SWITCH_SAT
    cross = asmc.CROSS_LYAPUNOV if c.cross_adaptation == "lyapunov" else asmc.CROSS_PAPER
    p = [
        c.phi_v,
        c.phi_w,
        c.lambda_v,
        c.lambda_w,
        c.eps_v,
        c.eps_w,
        c.alpha_v0,
        c.alpha_v1,
        c.alpha_w2,
        c.alpha_w0,
        c.alpha_w1,
        c.alpha_v2,
        sw,
        cross,
        c.gain_floor,
        c.ceiling,
    ]
    g = c.initial_gains
    z = [0.0, 0.0, g.K_v0, g.K_v1, g.K_w2, g.K_w0, g.K_w1, g.K_v2]
    return DynamicController(
        name,
        c.type,
        asmc.proposed_asmc_law,
        np.array(p, float),
        np.array(z, float),
        asmc.PROPOSED_STATE,
        adaptive=(2, 3, 4, 5, 6, 7),
    )


def _build_standard(name: str, c: StandardASMCConfig) -> DynamicController:
    sw = asmc.SWITCH_SIGN if c.switching == "sign" else asmc.SWITCH_SAT
    p = [
        c.phi_v,
        c.phi_w,
        c.lambda_v,
        c.lambda_w,
        c.eps_v,
        c.eps_w,
        c.alpha_v,
        c.alpha_w,
        sw,
        c.gain_floor,
        c.ceiling,
    ]
    z = [0.0, 0.0, c.initial_gains.K_v, c.initial_gains.K_w]
    return DynamicController(
        name,
        c.type,
        asmc.standard_asmc_law,
        np.array(p, float),
        np.array(z, float),
        asmc.STANDARD_STATE,
        adaptive=(2, 3),
    )


def _build_pid(name: str, c: PIDConfig) -> DynamicController:
    p = np.array([c.kp_v, c.ki_v, c.kp_w, c.ki_w], float)
    return DynamicController(name, c.type, baselines.pid_law, p, np.zeros(2), baselines.PID_STATE)


def _build_constant(name: str, c: ConstantConfig) -> DynamicController:
    p = np.array([c.force, c.torque], float)
    return DynamicController(name, c.type, baselines.constant_law, p, np.zeros(0), ())


@dataclass(frozen=True)
class ControllerPlugin:
    """A compiled user controller: what ``type = "package.module:Name"`` names.

    Parameters
    ----------
    law : callable
        A numba ``@njit`` law ``law(p, z, inp, dt, out)`` (the signature of
        :mod:`platoonlab.control.asmc`): ``inp`` holds
        ``(e_v, e_ω, v, ω, v_c, ω_c, v̇_c, ω̇_c)``, ``out`` receives
        ``(F, τ, s_v, s_ω, ρ_v, ρ_ω)`` (the last four are diagnostics, 0 if unused),
        ``z`` is the controller state (updated in place), ``dt`` the control period.
    config : type of pydantic.BaseModel
        The parameters of ``[controllers.NAME]`` (every key but ``type``).
    pack : callable
        ``pack(config) -> (params, state0)``: the float arrays ``p`` and ``z(0)``
        (``len(state0)`` ≤ :data:`MAX_STATE`).
    state_names : tuple of str
        Names of the entries of ``z`` (log channels).
    adaptive : tuple of int
        Indices into ``z`` that hold adaptive gains.
    description : str
        One line for listings.
    """

    law: Callable[..., None]
    config: type[BaseModel]
    pack: Callable[[Any], tuple[Any, Any]]
    state_names: tuple[str, ...] = ()
    adaptive: tuple[int, ...] = ()
    description: str = ""


@dataclass(frozen=True)
class ControllerType:
    """A registered controller type: its config schema and its builder.

    Parameters
    ----------
    config : type of pydantic.BaseModel
        The scenario's ``[controllers.NAME]`` schema, with a ``type`` literal.
    build : callable
        ``build(name, config) -> DynamicController``.
    description : str
        One line for listings.
    plugin : bool
        Loaded from a :class:`ControllerPlugin` (its build is checked when a scenario
        names it).
    """

    config: type[BaseModel]
    build: Callable[[str, Any], DynamicController]
    description: str
    plugin: bool = False


class _Registry(dict):
    """The controller types; a missing ``package.module:Name`` or entry-point name is
    loaded on first use (:func:`platoonlab.control.plugins.load_plugin`), so that worker
    processes find the plugins their scenarios name."""

    def __missing__(self, kind: str) -> ControllerType:
        from platoonlab.control.plugins import load_plugin

        return load_plugin(kind)


CONTROLLER_TYPES: dict[str, ControllerType] = _Registry(
    {
        "proposed_asmc": ControllerType(
            ProposedASMCConfig, _build_proposed, "the paper's ASMC with six adaptive gains"
        ),
        "standard_asmc": ControllerType(
            StandardASMCConfig, _build_standard, "standard ASMC, one adaptive gain per channel"
        ),
        "pid": ControllerType(PIDConfig, _build_pid, "PI on velocity errors (baseline)"),
        "constant": ControllerType(ConstantConfig, _build_constant, "open-loop constant F and tau"),
    }
)
BUILTIN_TYPES = frozenset(CONTROLLER_TYPES)  #: the package's own types (any other is a user's)


def register_controller(
    kind: str,
    config: type[BaseModel],
    build: Callable[[str, Any], DynamicController],
    description: str = "",
) -> None:
    """Register a user controller type under ``kind`` (the scenario's ``type`` value).

    ``config`` may be a plain pydantic model: the scenario's ``type`` key is added to it
    (:func:`platoonlab.control.plugins.typed_config`; docs/architecture.md).

    Parameters
    ----------
    kind : str
        The ``type`` value that selects it in a scenario; must be new.
    config : type of pydantic.BaseModel
        Its configuration schema.
    build : callable
        ``build(name, config) -> DynamicController``.
    description : str
        One line for listings.

    Raises
    ------
    ValueError
        ``kind`` is already registered, or ``config`` is not a pydantic model class.
    """
    from platoonlab.control.plugins import typed_config

    if kind in CONTROLLER_TYPES:
        raise ValueError(f"controller type {kind!r} is already registered")
    CONTROLLER_TYPES[kind] = ControllerType(typed_config(kind, config, extra=None), build, description)


def build_controller(name: str, config: BaseModel) -> DynamicController:
    """Turn a validated controller config into a :class:`DynamicController`.

    Parameters
    ----------
    name : str
        The controller's label (its key in the scenario).
    config : pydantic.BaseModel
        A validated configuration of a registered type.
    """
    if callable(getattr(config, "unavailable", None)):  # a RecordedConfig: its law is not here
        raise config.unavailable(name)
    kind = config.type
    return CONTROLLER_TYPES[kind].build(name, config)

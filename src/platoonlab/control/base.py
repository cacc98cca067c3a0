"""One interface for every dynamic controller, and the registry the CLI reads.

A dynamic controller is a compiled *law* plus its packed parameters and initial
state (see :mod:`platoonlab.control.asmc` for the law signature). The embedded engine
compiles one kernel per law, the MuJoCo engine calls the same law from Python, and the
CLI and reports see only :class:`DynamicController`.

To plug in your own controller, write a law with numba's ``@njit`` and the signature
``law(p, z, inp, dt, out)`` and a pydantic config model, and either call
:func:`register_controller` or expose a :class:`ControllerPlugin` that a scenario names
by ``type = "package.module:Name"`` (or an entry point of the group
``platoonlab.controllers``; see :mod:`platoonlab.control.plugins`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel

from platoonlab.control import asmc, baselines
from platoonlab.validation import FiniteFloat, NonNegFloat, PosFloat, StrictModel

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


# ----------------------------------------------------------------- configurations


class ProposedGains(StrictModel):
    """Initial adaptive gains K̂(0) of the proposed ASMC (all > 0, paper: 0.01).

    Parameters
    ----------
    K_v0, K_v1, K_w2 : float
        Force-channel gains (docs/model.md §7.3).
    K_w0, K_w1, K_v2 : float
        Torque-channel gains.
    """

    K_v0: PosFloat = 0.01
    K_v1: PosFloat = 0.01
    K_w2: PosFloat = 0.01
    K_w0: PosFloat = 0.01
    K_w1: PosFloat = 0.01
    K_v2: PosFloat = 0.01


class _SlidingCommon(StrictModel):
    phi_v: PosFloat = 0.5
    phi_w: PosFloat = 0.1
    lambda_v: PosFloat = 3.0
    lambda_w: PosFloat = 2.0
    eps_v: PosFloat = 0.05
    eps_w: PosFloat = 0.05
    switching: Literal["sat", "sign"] = "sat"
    gain_floor: PosFloat = 1e-6
    gain_ceiling: PosFloat | None = None

    @property
    def ceiling(self) -> float:
        """``gain_ceiling`` as the law reads it: ``inf`` when there is none."""
        return math.inf if self.gain_ceiling is None else float(self.gain_ceiling)


class ProposedASMCConfig(_SlidingCommon):
    """Proposed ASMC (paper eqs. force_law, torque_law); defaults are the paper's gains.

    See docs/model.md §7.1–§7.5.

    Parameters
    ----------
    type : "proposed_asmc"
        The registered type.
    phi_v, phi_w : float
        Integral weights φ_v, φ_ω of the sliding variables (1/s; paper 0.5, 0.1).
    lambda_v, lambda_w : float
        Linear gains Λ_v, Λ_ω (paper 3, 2).
    eps_v, eps_w : float
        Boundary layers ε_v (m/s), ε_ω (rad/s) of ``sat`` (0.05).
    switching : {"sat", "sign"}
        Switching function (docs/model.md §7.4).
    gain_floor : float
        Smallest value an adaptive gain may take after an update (10⁻⁶).
    gain_ceiling : float or None
        Largest value an adaptive gain may take after an update, a projection of the
        adaptive laws (docs/model.md §7.5); None (the paper's law): no ceiling.
    alpha_v0, alpha_v1, alpha_w2 : float
        Leakage rates of the force-channel gains (1/s; paper 2.5, 2.5, 3).
    alpha_w0, alpha_w1, alpha_v2 : float
        Leakage rates of the torque-channel gains (1/s; paper 5, 5, 1.5).
    cross_adaptation : {"paper", "lyapunov"}
        What drives the cross gains K̂_ω2, K̂_v2 (docs/model.md §7.3).
    initial_gains : ProposedGains
        K̂(0) of the six gains.
    """

    type: Literal["proposed_asmc"] = "proposed_asmc"
    alpha_v0: PosFloat = 2.5
    alpha_v1: PosFloat = 2.5
    alpha_w2: PosFloat = 3.0
    alpha_w0: PosFloat = 5.0
    alpha_w1: PosFloat = 5.0
    alpha_v2: PosFloat = 1.5
    cross_adaptation: Literal["paper", "lyapunov"] = "paper"
    initial_gains: ProposedGains = ProposedGains()


class StandardGains(StrictModel):
    """Initial adaptive gains of the standard ASMC (paper: 0.01).

    Parameters
    ----------
    K_v, K_w : float
        Switching gains of the force and torque channels.
    """

    K_v: PosFloat = 0.01
    K_w: PosFloat = 0.01


class StandardASMCConfig(_SlidingCommon):
    """Standard ASMC baseline (docs/model.md §7.6); defaults are the paper's gains.

    Parameters
    ----------
    type : "standard_asmc"
        The registered type.
    phi_v, phi_w : float
        Integral weights φ_v, φ_ω of the sliding variables (1/s; paper 0.5, 0.1).
    lambda_v, lambda_w : float
        Linear gains Λ_v, Λ_ω (paper 3, 2).
    eps_v, eps_w : float
        Boundary layers ε_v (m/s), ε_ω (rad/s) of ``sat`` (0.05).
    switching : {"sat", "sign"}
        Switching function (docs/model.md §7.4).
    gain_floor : float
        Smallest value an adaptive gain may take after an update (10⁻⁶).
    gain_ceiling : float or None
        Largest value an adaptive gain may take after an update, a projection of the
        adaptive laws (docs/model.md §7.5); None (the paper's law): no ceiling.
    alpha_v, alpha_w : float
        Leakage rates of the two switching gains (1/s; paper 2.5, 5).
    initial_gains : StandardGains
        K̂(0) of the two gains.
    """

    type: Literal["standard_asmc"] = "standard_asmc"
    alpha_v: PosFloat = 2.5
    alpha_w: PosFloat = 5.0
    initial_gains: StandardGains = StandardGains()


class PIDConfig(StrictModel):
    """PI control of the velocity errors (a model-free baseline, not in the paper).

    See docs/model.md §7.7.

    Parameters
    ----------
    type : "pid"
        The registered type.
    kp_v, ki_v : float
        Proportional (N·s/m) and integral (N/m) gains of the force channel.
    kp_w, ki_w : float
        Proportional (N·m·s/rad) and integral (N·m/rad) gains of the torque channel.
    """

    type: Literal["pid"] = "pid"
    kp_v: NonNegFloat = 10.0
    ki_v: NonNegFloat = 5.0
    kp_w: NonNegFloat = 2.0
    ki_w: NonNegFloat = 1.0


class ConstantConfig(StrictModel):
    """Open-loop constant body force and torque (identification, tests).

    Parameters
    ----------
    type : "constant"
        The registered type.
    force : float
        Body force F (N).
    torque : float
        Yaw torque τ (N·m).
    """

    type: Literal["constant"] = "constant"
    force: FiniteFloat = 0.0
    torque: FiniteFloat = 0.0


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

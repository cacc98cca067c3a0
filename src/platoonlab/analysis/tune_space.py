"""The search space of gain tuning: which gains may vary, over which ranges.

A space maps a controller-config field (nested fields dotted, ``initial_gains.K_v0``)
to a :data:`Range` ``(low, high, log)``. Each controller type has a default space
(:data:`DEFAULT_SPACES`; for a type without one, a decade either side of the current
values), which ``--param NAME=LOW:HIGH[:log]`` specs change or extend. A point of the
space becomes a controller config through :func:`with_params`, validated by the
type's schema. The study that searches it is :mod:`platoonlab.analysis.tune`'s.
"""

from __future__ import annotations

import math
from typing import Any

from pydantic import BaseModel, ValidationError

from platoonlab.analysis.variants import apply_overrides
from platoonlab.control.base import CONTROLLER_TYPES
from platoonlab.errors import ScenarioError
from platoonlab.validation import format_validation_error

#: A search range: (low, high, log), log True to sample on a logarithmic scale.
Range = tuple[float, float, bool]

_ALPHA = (0.1, 20.0, True)
#: Default search space per controller type (user-settable with ``--param``).
DEFAULT_SPACES: dict[str, dict[str, Range]] = {
    "proposed_asmc": {
        "phi_v": (0.05, 5.0, True),
        "phi_w": (0.01, 2.0, True),
        "lambda_v": (0.3, 30.0, True),
        "lambda_w": (0.1, 20.0, True),
        "alpha_v0": _ALPHA,
        "alpha_v1": _ALPHA,
        "alpha_w2": _ALPHA,
        "alpha_w0": _ALPHA,
        "alpha_w1": _ALPHA,
        "alpha_v2": _ALPHA,
    },
    "standard_asmc": {
        "phi_v": (0.05, 5.0, True),
        "phi_w": (0.01, 2.0, True),
        "lambda_v": (0.3, 30.0, True),
        "lambda_w": (0.1, 20.0, True),
        "alpha_v": _ALPHA,
        "alpha_w": _ALPHA,
    },
    "pid": {
        "kp_v": (0.1, 100.0, True),
        "ki_v": (0.01, 50.0, True),
        "kp_w": (0.01, 20.0, True),
        "ki_w": (0.01, 10.0, True),
    },
}
_EXCLUDED = {"gain_floor"}


def tunable_names(config_cls: type[BaseModel]) -> list[str]:
    """Numeric fields of a controller config that tuning may vary (nested as ``a.b``).

    Every ``float`` or ``int`` field, and those of nested config models, except
    ``gain_floor``.

    Parameters
    ----------
    config_cls : type of pydantic.BaseModel
        A controller type's config class (``CONTROLLER_TYPES[kind].config``).

    Returns
    -------
    list of str
        The field names, in declaration order.
    """
    out = []
    for name, info in config_cls.model_fields.items():
        ann = info.annotation
        if name in _EXCLUDED:
            continue
        if ann in (float, int):
            out.append(name)
        elif isinstance(ann, type) and issubclass(ann, BaseModel):
            out += [f"{name}.{n}" for n in tunable_names(ann)]
    return out


def config_value(config: dict[str, Any], name: str) -> Any:
    """The value of a (dotted) field of a controller config mapping.

    Parameters
    ----------
    config : dict
        A controller config in its JSON form.
    name : str
        The field, nested fields dotted (``initial_gains.K_v0``).
    """
    node: Any = config
    for part in name.split("."):
        node = node[part]
    return node


def default_space(kind: str, config: dict[str, Any]) -> dict[str, Range]:
    """The default space of a controller type; other types: ×/÷ 10 around the current values.

    Parameters
    ----------
    kind : str
        The registered controller type (``"proposed_asmc"``, …).
    config : dict
        The starting config in its JSON form; read only for a type without a default
        space, whose positive tunable values each get a log range (v/10, 10 v).

    Returns
    -------
    dict of str to Range
        A new mapping (field -> range); empty when nothing can be tuned.
    """
    if kind in DEFAULT_SPACES:
        return dict(DEFAULT_SPACES[kind])
    space = {}
    for n in tunable_names(CONTROLLER_TYPES[kind].config):
        v = float(config_value(config, n))
        if v > 0:
            space[n] = (v / 10, v * 10, True)
    return space


def parse_param(spec: str, accepted: list[str]) -> tuple[str, Range]:
    """Parse ``NAME=LOW:HIGH[:log]`` (raise :class:`ScenarioError` naming the parameter).

    Parameters
    ----------
    spec : str
        One ``--param`` value: a field name, finite LOW < HIGH, and an optional scale
        ``log`` (LOW > 0) or ``lin`` (the default).
    accepted : list of str
        The names allowed (:func:`tunable_names`), listed in the error message.

    Returns
    -------
    name : str
    range : Range

    Raises
    ------
    ScenarioError
        On a malformed spec, an unknown name or an empty or invalid range.
    """
    name, sep, rng = spec.partition("=")
    name = name.strip()
    hint = f"accepted: {', '.join(accepted)}"
    if not sep or not name:
        raise ScenarioError(f"--param: expected NAME=LOW:HIGH[:log], got {spec!r}; {hint}")
    if name not in accepted:
        raise ScenarioError(f"--param {name}: unknown parameter; {hint}")
    parts = rng.split(":")
    if len(parts) not in (2, 3) or (len(parts) == 3 and parts[2].strip().lower() not in ("log", "lin")):
        raise ScenarioError(f"--param {name}: expected LOW:HIGH or LOW:HIGH:log, got {rng!r}")
    try:
        low, high = float(parts[0]), float(parts[1])
    except ValueError:
        raise ScenarioError(f"--param {name}: LOW and HIGH must be numbers, got {rng!r}") from None
    log = len(parts) == 3 and parts[2].strip().lower() == "log"
    if not (math.isfinite(low) and math.isfinite(high) and low < high):
        raise ScenarioError(f"--param {name}: needs finite LOW < HIGH, got {low:g}:{high:g}")
    if log and low <= 0:
        raise ScenarioError(f"--param {name}: a log range needs LOW > 0, got {low:g}")
    return name, (low, high, log)


def build_space(kind: str, config: dict[str, Any], params: list[str] | None) -> dict[str, Range]:
    """Default space of ``kind`` with the user's ``--param`` ranges replacing or adding entries.

    Parameters
    ----------
    kind : str
        The registered controller type.
    config : dict
        The starting config in its JSON form (see :func:`default_space`).
    params : list of str or None
        ``--param`` specs (:func:`parse_param`), applied in order.

    Returns
    -------
    dict of str to Range
    """
    space = default_space(kind, config)
    accepted = tunable_names(CONTROLLER_TYPES[kind].config)
    for spec in params or []:
        name, rng = parse_param(spec, accepted)
        space[name] = rng
    return space


def with_params(kind: str, config: dict[str, Any], params: dict[str, float]) -> dict[str, Any]:
    """The config mapping with tuned values set (validated by the controller's schema).

    Parameters
    ----------
    kind : str
        The registered controller type, whose schema validates the result.
    config : dict
        The starting config in its JSON form; not modified.
    params : dict of str to float
        Field (dotted for nested fields) -> value, e.g. a trial's parameters.

    Returns
    -------
    dict
        The validated config in its JSON form.

    Raises
    ------
    ScenarioError
        When a value is refused by the schema.
    """
    cfg = apply_overrides(config, params, source="tune")
    try:
        return CONTROLLER_TYPES[kind].config.model_validate(cfg).model_dump(mode="json", exclude_none=True)
    except ValidationError as exc:
        raise ScenarioError(f"tune: {format_validation_error(exc, prefix='controller')}") from None


__all__ = [
    "DEFAULT_SPACES",
    "Range",
    "build_space",
    "config_value",
    "default_space",
    "parse_param",
    "tunable_names",
    "with_params",
]

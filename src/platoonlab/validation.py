"""Shared building blocks of the validated schemas (scenario and sweep files)."""

from __future__ import annotations

import re
from collections.abc import Iterable
from typing import Annotated, Any, get_args

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, ValidationError

#: A finite float > 0.
PosFloat = Annotated[float, Field(gt=0, allow_inf_nan=False)]
#: A finite float >= 0.
NonNegFloat = Annotated[float, Field(ge=0, allow_inf_nan=False)]
#: Any finite float.
FiniteFloat = Annotated[float, Field(allow_inf_nan=False)]
#: A Coulomb friction coefficient in [0, 2].
FrictionCoeff = Annotated[float, Field(ge=0, le=2, allow_inf_nan=False)]
#: A point or a direction ``[x, y]`` in the plane of the road (m): two finite floats.
Point = tuple[FiniteFloat, FiniteFloat]


#: Longest name (robot, controller, zone, wet patch, scenario, sweep).
NAME_MAX = 40
#: What a name may be: letters (any script), digits, ``-`` and ``_``, not starting with ``-``.
NAME_RE = re.compile(rf"\w[\w-]{{0,{NAME_MAX - 1}}}")
NAME_RULE = f"1 to {NAME_MAX} letters, digits, '-' or '_', not starting with '-'"
#: At most this many problems are listed in one error message ("… and N more").
MAX_ERRORS = 3
#: Values shown in error messages are cut to this many characters.
MAX_SHOWN = 60


def shorten(value: Any, limit: int = MAX_SHOWN) -> str:
    """``repr(value)`` cut to ``limit`` characters (with an ellipsis).

    Parameters
    ----------
    value : object
        What to show, typically a user's input quoted in an error message.
    limit : int
        Longest text returned (characters), the ellipsis included.
    """
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 1] + "…"


def check_name(value: str) -> str:
    """Accept a name usable as a file name and in labels (:data:`NAME_RULE`).

    Parameters
    ----------
    value : str
        The name to check.

    Returns
    -------
    str
        ``value`` unchanged.

    Raises
    ------
    ValueError
        When ``value`` breaks :data:`NAME_RULE`.
    """
    if not NAME_RE.fullmatch(value):
        raise ValueError(f"a name must be {NAME_RULE}")
    return value


#: A name that also makes a safe file name: see :data:`NAME_RULE`.
Name = Annotated[str, AfterValidator(check_name)]


def repeated(names: Iterable[str]) -> list[str]:
    """Names that occur more than once, sorted.

    Parameters
    ----------
    names : iterable of str
        The names to check (zones, robots, …).
    """
    seen: set[str] = set()
    dup: set[str] = set()
    for n in names:
        (dup if n in seen else seen).add(n)
    return sorted(dup)


def join_problems(lines: list[str], limit: int = MAX_ERRORS) -> str:
    """The first ``limit`` problems joined by ``; `` then ``and N more``.

    Parameters
    ----------
    lines : list of str
        One problem each; a line over 240 characters is cut (with an ellipsis).
    limit : int
        Most problems listed.
    """
    lines = [ln if len(ln) <= 240 else ln[:239] + "…" for ln in lines]
    if len(lines) <= limit:
        return "; ".join(lines)
    return "; ".join(lines[:limit]) + f"; and {len(lines) - limit} more"


class StrictModel(BaseModel):
    """A schema node that rejects unknown keys and checks assignments."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True, frozen=False)


def _accepted_keys(model: type[BaseModel] | None, loc: tuple[Any, ...]) -> list[str] | None:
    """Field names accepted at ``loc`` (the parent of an unknown key), if known."""
    node: Any = model
    for part in loc:
        if node is None or not (isinstance(node, type) and issubclass(node, BaseModel)):
            return None
        if isinstance(part, int):
            continue
        info = node.model_fields.get(part)
        if info is None:
            return None
        node = _model_in(info.annotation)
    if isinstance(node, type) and issubclass(node, BaseModel):
        return sorted(node.model_fields)
    return None


def _model_in(annotation: Any) -> Any:
    """The BaseModel class inside an annotation such as ``list[Zone]`` or ``X | None``."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in get_args(annotation):
        found = _model_in(arg)
        if found is not None:
            return found
    return None


def format_validation_error(
    exc: ValidationError, prefix: str = "", model: type[BaseModel] | None = None
) -> str:
    """Problems as ``field.path: what is wrong (got VALUE)``, at most :data:`MAX_ERRORS`.

    Unknown keys list the keys accepted at that place; long values are shortened.
    A validator's message that starts with its own ``field:`` is kept as it is.

    Parameters
    ----------
    exc : pydantic.ValidationError
        The error pydantic raised.
    prefix : str
        Dotted path put before every field path (e.g. ``controllers.proposed``); empty:
        the paths are the model's own.
    model : type of pydantic.BaseModel or None
        The model validated, used to list the accepted keys after an unknown one; None:
        no list.
    """
    lines = []
    for err in exc.errors(include_url=False):
        loc = tuple(err["loc"])
        path = ".".join(str(p) for p in ((prefix,) if prefix else ()) + loc)
        msg = str(err["msg"])
        if msg.startswith("Value error, "):
            msg = msg[len("Value error, ") :]
            # Validators that already name their field say so themselves.
            if ":" in msg.split(" ")[0] or not path:
                lines.append(msg)
                continue
        if err["type"] == "extra_forbidden":
            accepted = _accepted_keys(model, loc[:-1])
            hint = f"; accepted keys: {', '.join(accepted)}" if accepted else ""
            lines.append(f"{path}: unknown key{hint}")
            continue
        value = err.get("input")
        got = ""
        if not isinstance(value, dict | list) and value is not None:
            got = f" (got {shorten(value)})"
        lines.append(f"{path or '(top level)'}: {msg}{got}")
    return join_problems(lines)

"""Loading scenarios from TOML files or built-in names, and writing them back."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import tomli_w
from pydantic import ValidationError

from platoonlab.errors import ScenarioError
from platoonlab.io import read_toml
from platoonlab.scenario.builtins import BUILTINS
from platoonlab.scenario.schema import Scenario
from platoonlab.validation import format_validation_error


def validate(data: dict[str, Any], source: str = "scenario") -> Scenario:
    """Validate a scenario mapping; raise :class:`ScenarioError` naming every bad field."""
    try:
        return Scenario.model_validate(data)
    except ValidationError as exc:
        raise ScenarioError(f"{source}: {format_validation_error(exc, model=Scenario)}") from None


def builtin(name: str) -> Scenario:
    """A built-in scenario by name (``platoonlab scenario list``)."""
    if name not in BUILTINS:
        raise ScenarioError(f"unknown built-in scenario {name!r}; built-ins: {', '.join(BUILTINS)}")
    return validate(BUILTINS[name][0](), source=name)


def load_scenario(spec: str | Path) -> tuple[Scenario, Path | None]:
    """Load a scenario from a TOML file or a built-in name.

    Returns the scenario and the folder that relative paths in it (``path.file``) are
    resolved against (``None`` for built-ins).
    """
    p = Path(spec)
    if p.suffix.lower() == ".toml" or p.exists():
        return validate(read_toml(p, "scenario file"), source=p.name), p.resolve().parent
    if str(spec) in BUILTINS:
        return builtin(str(spec)), None
    raise ScenarioError(
        f"{spec!r} is neither a scenario file nor a built-in; built-ins: {', '.join(BUILTINS)}"
    )


# tomli_w writes every array one item a line; short arrays of numbers read better inline.
_SHORT_ARRAY = re.compile(r"\[\n((?:    [^\[\]\n{}]+,\n)+)\]")


def _inline_arrays(text: str) -> str:
    def join(m: re.Match[str]) -> str:
        items = [line.strip().rstrip(",") for line in m.group(1).splitlines()]
        return "[" + ", ".join(items) + "]"

    return _SHORT_ARRAY.sub(join, text)


def to_toml(scenario: Scenario) -> str:
    """The scenario as TOML a user can copy and edit (round-trips through :func:`validate`)."""
    return _inline_arrays(tomli_w.dumps(scenario.model_dump(mode="json", exclude_none=True)))

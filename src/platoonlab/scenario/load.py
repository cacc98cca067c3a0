"""Loading scenarios from TOML files or built-in names, and writing them back."""

from __future__ import annotations

import re
import warnings
from pathlib import Path
from typing import Any

import tomli_w
from pydantic import ValidationError

from platoonlab import budget
from platoonlab.control.recorded import OFFLINE, read_laws
from platoonlab.errors import PlatoonlabNote, ScenarioError
from platoonlab.input_files import check_depth, read_toml
from platoonlab.scenario.builtins import BUILTINS
from platoonlab.scenario.schema import Scenario
from platoonlab.validation import format_validation_error, shorten


def validate(
    data: dict[str, Any],
    source: str = "scenario",
    *,
    log: bool = True,
    recorded: dict[str, dict[str, Any]] | None = None,
) -> Scenario:
    """Validate a scenario mapping; raise :class:`ScenarioError` naming the bad fields.

    Also refuses scenarios over the resource budget (:mod:`platoonlab.budget`); ``log``
    says whether a run keeps its time series.

    Parameters
    ----------
    data : dict
        The scenario as parsed from TOML: a table per section (``timing``, ``path``,
        ``platoon``, …); see :class:`~platoonlab.scenario.schema.Scenario`.
    source : str
        What the data came from (a file name, a built-in's name), put before every
        error message.
    log : bool
        Whether the run keeps its time series: the memory budget counts them.
    recorded : dict, optional
        Reading a run folder: the records of its ``laws.json`` by controller ({} for none).
        A controller whose law cannot be loaded here is then kept as a
        :class:`~platoonlab.control.recorded.RecordedConfig` instead of refused.

    Returns
    -------
    Scenario
        The validated scenario.

    Raises
    ------
    ScenarioError
        When ``data`` is not a valid scenario or exceeds the budget; the message names
        the field and what it accepts.
    """
    if not isinstance(data, dict):
        raise ScenarioError(f"{source}: a scenario must be a table of sections, got {type(data).__name__}")
    check_depth(data, source)
    try:
        ctx = None if recorded is None else {OFFLINE: recorded}
        scenario = Scenario.model_validate(data, context=ctx)
    except ValidationError as exc:
        raise ScenarioError(f"{source}: {format_validation_error(exc, model=Scenario)}") from None
    except (RecursionError, OverflowError, TypeError) as exc:  # belt and braces: never a traceback
        raise ScenarioError(f"{source}: cannot be read as a scenario ({type(exc).__name__})") from None
    try:
        budget.check_scenario(scenario, log=log)
    except ScenarioError as exc:
        raise ScenarioError(f"{source}: {exc}") from None
    return scenario


def builtin(name: str) -> Scenario:
    """A built-in scenario by name (``platoonlab scenario list``).

    Parameters
    ----------
    name : str
        A key of :data:`~platoonlab.scenario.builtins.BUILTINS` (``paper``, ``circle``, …).

    Returns
    -------
    Scenario
        A fresh validated copy of the built-in.
    """
    if name not in BUILTINS:
        raise ScenarioError(f"unknown built-in scenario {name!r}; built-ins: {', '.join(BUILTINS)}")
    return validate(BUILTINS[name][0](), source=name)


def resolve_ref(spec: str | Path, what: str = "scenario") -> Path | None:
    """The file a scenario reference names, or None for a built-in.

    A built-in name is the built-in unless an existing *file* of that name is here (a
    folder never shadows a built-in); when both exist a :class:`PlatoonlabNote` says
    which was taken. Any other name must end in ``.toml`` or exist.

    Parameters
    ----------
    spec : str or pathlib.Path
        A built-in's name or the path of a scenario file.
    what : str
        What the reference is called in the note and the error (``scenario``, …).

    Returns
    -------
    pathlib.Path or None
        The file to read, or None for the built-in of that name.

    Raises
    ------
    ScenarioError
        When ``spec`` is neither a built-in's name nor a plausible scenario file.
    """
    p = Path(spec)
    name = str(spec)
    if name in BUILTINS:
        if p.is_file():
            warnings.warn(
                PlatoonlabNote(
                    f"{what} {name!r}: using the file ./{name}, not the built-in of that name"
                    f" (use ./{name}.toml or rename the file to run the built-in)"
                ),
                stacklevel=2,
            )
            return p
        if p.exists():
            warnings.warn(
                PlatoonlabNote(
                    f"{what} {name!r}: using the built-in; ./{name} is a folder, not a scenario file"
                ),
                stacklevel=2,
            )
        return None
    if p.suffix.lower() == ".toml" or p.exists():
        return p
    raise ScenarioError(
        f"{shorten(name)} is neither a scenario file nor a built-in; built-ins: {', '.join(BUILTINS)}"
    )


def load_scenario(
    spec: str | Path, *, log: bool = True, recorded: bool = False
) -> tuple[Scenario, Path | None]:
    """Load a scenario from a TOML file or a built-in name (see :func:`resolve_ref`).

    Parameters
    ----------
    spec : str or pathlib.Path
        A built-in's name or the path of a TOML scenario file.
    log : bool
        Whether the run keeps its time series (see :func:`validate`); a built-in is
        always checked as a logged run.
    recorded : bool
        The scenario of a run folder, read to look at the run, not to run it: its user
        laws may be missing here (:mod:`platoonlab.control.recorded`; the folder's
        ``laws.json`` is read beside the file).

    Returns
    -------
    (Scenario, pathlib.Path or None)
        The scenario and the folder that relative paths in it (``path.file``) are
        resolved against (``None`` for built-ins).
    """
    p = resolve_ref(spec)
    if p is None:
        return builtin(str(spec)), None
    laws = read_laws(p.parent) if recorded else None
    return validate(read_toml(p, "scenario file"), source=p.name, log=log, recorded=laws), p.resolve().parent


# tomli_w writes every array one item a line; short arrays of numbers read better inline.
_SHORT_ARRAY = re.compile(r"\[\n((?:    [^\[\]\n{}]+,\n)+)\]")


def _inline_arrays(text: str) -> str:
    def join(m: re.Match[str]) -> str:
        items = [line.strip().rstrip(",") for line in m.group(1).splitlines()]
        return "[" + ", ".join(items) + "]"

    return _SHORT_ARRAY.sub(join, text)


def to_toml(scenario: Scenario) -> str:
    """The scenario as TOML a user can copy and edit (round-trips through :func:`validate`).

    Fields whose value is None (absent optional tables) are left out; short arrays of
    numbers are written on one line.

    Parameters
    ----------
    scenario : Scenario
        A validated scenario.
    """
    return _inline_arrays(tomli_w.dumps(scenario.model_dump(mode="json", exclude_none=True)))

"""``--engines`` of ``compare-engines``: which engines to compare, checked before anything runs."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Annotated

import typer

from platoonlab.errors import MissingExtra, ScenarioError

if TYPE_CHECKING:
    pass

EnginesOpt = Annotated[
    str | None,
    typer.Option(
        "--engines",
        help="Engines to compare, comma-separated: embedded, mujoco, dart (default: embedded"
        " and every installed contact engine).",
    ),
]


def choose_engines(requested: str | Sequence[str] | None) -> tuple[list[str], list[str]]:
    """The engines to compare, checked before anything runs or is written.

    Parameters
    ----------
    requested : str, sequence of str or None
        ``--engines``: names of :data:`platoonlab.metrics.engines.ENGINES`, as a
        comma-separated string or a sequence, at least two, each once, in column order;
        None: the embedded engine and every installed contact engine.

    Returns
    -------
    engines : list of str
        The engines, in column order.
    skipped : list of str
        One line per defaulted contact engine left out because its extra is missing.

    Raises
    ------
    ScenarioError
        One line naming ``--engines``: an empty, unknown or repeated name, fewer than two
        engines, an engine asked for whose extra is missing, or no contact engine
        installed when defaulted.
    """
    from platoonlab.engine import get_engine
    from platoonlab.metrics.engines import CONTACT_ENGINES, ENGINES

    if requested is None:
        engines, skipped = ["embedded"], []
        for eng in CONTACT_ENGINES:
            try:
                get_engine(eng)
            except MissingExtra as exc:
                skipped.append(
                    f"{eng}: not installed ({exc.package!r} is missing: pip install"
                    f" 'platoonlab[{exc.extra}]'), left out of the comparison"
                )
            else:
                engines.append(eng)
        if len(engines) < 2:
            hints = " or ".join(f"'platoonlab[{e}]'" for e in CONTACT_ENGINES)
            raise ScenarioError(
                f"--engines: no contact engine is installed to compare with: pip install {hints}"
            )
        return engines, skipped
    names = [n.strip() for n in requested.split(",")] if isinstance(requested, str) else list(requested)
    for n in names:
        if not n:
            raise ScenarioError(f"--engines: an empty name in {requested!r}; give e.g. embedded,mujoco,dart")
        if n not in ENGINES:
            raise ScenarioError(f"--engines: unknown {n!r}, accepted: {', '.join(ENGINES)}")
        if names.count(n) > 1:
            raise ScenarioError(f"--engines: {n!r} given twice")
    if len(names) < 2:
        raise ScenarioError(f"--engines: give at least two engines to compare, got {','.join(names)!r}")
    for n in names:
        try:
            get_engine(n)
        except MissingExtra as exc:
            raise ScenarioError(
                f"--engines: {n} needs the package {exc.package!r}, which is not installed:"
                f" pip install 'platoonlab[{exc.extra}]'"
            ) from None
    return names, []

"""The ``platoonlab`` command line.

Commands live in small modules that each define ``register(app)``; this package
collects them. Bad input ends with a one-line message and exit code 2.
"""

from __future__ import annotations

import os
import sys
from typing import Annotated

import typer

from platoonlab import __version__
from platoonlab.cli import (
    analysis_cmds,
    compare_cmds,
    core,
    export_cmds,
    findings_cmds,
    margins_cmds,
    mujoco_cmds,
    sweep_cmds,
)
from platoonlab.cli.common import set_verbosity

app = typer.Typer(
    name="platoonlab",
    help="Simulate, control and evaluate platoons of differential-drive robots.",
    no_args_is_help=True,
    add_completion=True,
    pretty_exceptions_enable=False,
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"platoonlab {__version__}")
        raise typer.Exit(0)


@app.callback()
def _root(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version and exit.")
    ] = False,
    quiet: Annotated[
        bool, typer.Option("--quiet", "-q", help="Print only errors and warnings (on stderr).")
    ] = False,
    verbose: Annotated[
        int, typer.Option("--verbose", "-v", count=True, help="-v: progress lines, timed; -vv: tracebacks.")
    ] = 0,
    memory_budget: Annotated[
        str | None,
        typer.Option("--memory-budget", help="Largest estimated memory of a command (e.g. 8GiB)."),
    ] = None,
    max_runs: Annotated[
        int | None, typer.Option("--max-runs", min=1, help="Largest number of runs of a sweep.")
    ] = None,
) -> None:
    """Simulate, control and evaluate platoons of differential-drive robots."""
    from platoonlab import budget

    set_verbosity(quiet, verbose)
    if memory_budget is not None:
        budget.parse_bytes(memory_budget)
        os.environ[budget.MEMORY_ENV] = memory_budget
    if max_runs is not None:
        os.environ[budget.RUNS_ENV] = str(max_runs)


core.register(app)
compare_cmds.register(app)
mujoco_cmds.register(app)
analysis_cmds.register(app)
sweep_cmds.register(app)
export_cmds.register(app)
findings_cmds.register(app)
margins_cmds.register(app)


def main() -> None:
    """Console-script entry point."""
    from platoonlab.cli.common import run_app

    sys.exit(run_app(app))

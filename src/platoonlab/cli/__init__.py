"""The ``platoonlab`` command line.

Commands live in small modules that each define ``register(app)``; this package
collects them. Bad input ends with a one-line message and exit code 2.
"""

from __future__ import annotations

import sys

import typer

from platoonlab.cli import analysis_cmds, core, export_cmds, mujoco_cmds, sweep_cmds

app = typer.Typer(
    name="platoonlab",
    help="Simulate, control and evaluate platoons of differential-drive robots.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
core.register(app)
mujoco_cmds.register(app)
analysis_cmds.register(app)
sweep_cmds.register(app)
export_cmds.register(app)


def main() -> None:
    """Console-script entry point."""
    from platoonlab.cli.common import run_app

    sys.exit(run_app(app))

"""What every command shares: the console, error handling and scenario loading."""

from __future__ import annotations

import enum
import warnings
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.markup import escape

from platoonlab.errors import PlatoonlabError, PlatoonlabNote, ScenarioError, SimulationDiverged
from platoonlab.scenario.compile import CompiledScenario, compile_scenario
from platoonlab.scenario.load import load_scenario

#: Options several commands share.
OutOpt = Annotated[Path | None, typer.Option("--out", help="Output folder.")]
ForceOpt = Annotated[
    bool, typer.Option("--force", help="Replace an existing --out folder that platoonlab did not write.")
]
ControllersOpt = Annotated[
    list[str] | None, typer.Option("--controller", "-c", help="Controller(s) to run.")
]

#: Options of every command that writes figures (names shared by all of them).
class FigureFormat(enum.StrEnum):
    """File formats of the figures."""

    png = "png"
    svg = "svg"
    pdf = "pdf"


FigureFormatOpt = Annotated[
    FigureFormat, typer.Option("--figure-format", help="File format of the figures (a PDF gets a PNG"
                               " beside it for the HTML report).")
]  # fmt: skip
DpiOpt = Annotated[
    float | None,
    typer.Option("--dpi", min=20, max=1200, help="Raster resolution, dots per inch (default 150)."),
]

console = Console(highlight=False)
err_console = Console(stderr=True, highlight=False)

#: Optional packages and the extra that installs each.
OPTIONAL = {"mujoco": "mujoco", "imageio": "mujoco", "imageio_ffmpeg": "mujoco", "dask": "sweep",
            "distributed": "sweep", "optuna": "tune", "control": "bench"}  # fmt: skip

EXIT_BAD_INPUT = 2
EXIT_DIVERGED = 3
#: check-bounds: a hypothesis or the conclusion of the paper's theorem fails on the run.
EXIT_BOUNDS_VIOLATED = 4


def _show_note(message: Warning | str, category: type[Warning], filename: str, lineno: int,
               file: object = None, line: str | None = None) -> None:  # fmt: skip
    if issubclass(category, PlatoonlabNote):
        err_console.print(f"[yellow]note:[/] {escape(str(message))}", soft_wrap=True)
    else:
        _default_showwarning(message, category, filename, lineno, file, line)  # type: ignore[arg-type]


_default_showwarning = warnings.showwarning


def run_app(app: typer.Typer, args: list[str] | None = None) -> int:
    """Run the typer app, turning platoonlab errors into one line and an exit code.

    Exit codes: 0 success, 1 another failure (a busy output folder, violated bounds),
    2 bad input (nothing is written), 3 a run diverged, 130 interrupted.
    """
    warnings.filterwarnings("ignore", module="numba")
    warnings.simplefilter("always", PlatoonlabNote)
    warnings.showwarning = _show_note
    try:
        rc = app(args=args, standalone_mode=False)
    except ScenarioError as exc:
        _error(exc)
        return EXIT_BAD_INPUT
    except SimulationDiverged as exc:
        _error(exc)
        return EXIT_DIVERGED
    except PlatoonlabError as exc:
        _error(exc)
        return 1
    except typer.Exit as exc:
        return int(exc.exit_code)
    except typer.Abort:
        err_console.print("aborted")
        return 130
    except ModuleNotFoundError as exc:
        root = (exc.name or "").split(".")[0]
        if root not in OPTIONAL:
            raise
        _error(f"this command needs the package {root!r}, which is not installed: "
               f"pip install 'platoonlab[{OPTIONAL[root]}]'")  # fmt: skip
        return 1
    except KeyboardInterrupt:
        err_console.print("interrupted")
        return 130
    except Exception as exc:
        # Usage errors of typer's (vendored) click carry their own message and exit code.
        if hasattr(exc, "show") and hasattr(exc, "exit_code"):
            exc.show()
            return int(exc.exit_code)
        raise
    # Without standalone mode click returns the code of a typer.Exit instead of raising it.
    return rc if isinstance(rc, int) else 0


def _error(exc: Exception | str) -> None:
    """One line on stderr; the message is printed literally (no rich markup)."""
    err_console.print(f"[bold red]error:[/] {escape(str(exc))}", soft_wrap=True)


def load_world(spec: str) -> CompiledScenario:
    """Load and compile a scenario given as a TOML file or a built-in name."""
    scenario, base = load_scenario(spec)
    return compile_scenario(scenario, base)


def exit_if_diverged(diverged: int, total: int, what: str = "runs") -> None:
    """Say how many of ``total`` runs diverged; exit with :data:`EXIT_DIVERGED` if any did."""
    if diverged:
        err_console.print(f"[bold yellow]{diverged} of {total} {what} diverged[/]", soft_wrap=True)
        raise typer.Exit(EXIT_DIVERGED)


def out_dir(given: Path | None, default: str) -> Path:
    """The output folder: the user's, or ``results/<default>``."""
    return given if given is not None else Path("results") / default

"""What every command shares: the console, verbosity, progress, tables, errors, scenario loading."""

from __future__ import annotations

import contextlib
import enum
import math
import time
import traceback
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from platoonlab.errors import (
    EXTRAS,
    MissingExtra,
    PlatoonlabError,
    PlatoonlabNote,
    ScenarioError,
    SimulationDiverged,
)

if TYPE_CHECKING:
    import pandas as pd

    from platoonlab.scenario.compile import CompiledScenario

#: Options several commands share.
OutOpt = Annotated[Path | None, typer.Option("--out", help="Output folder.")]
ForceOpt = Annotated[
    bool, typer.Option("--force", help="Replace an existing --out folder that platoonlab did not write.")
]
ControllersOpt = Annotated[list[str] | None, typer.Option("--controller", "-c", help="Controller(s) to run.")]
EnsembleOpt = Annotated[
    int | None,
    typer.Option(
        "--ensemble",
        min=1,
        max=4096,
        help=(
            "Replicas N of the scenario (its ensemble table says what differs; default: starts moved "
            "by 5 mm, own noise seeds); tables as mean with a confidence interval, claims as paired "
            "comparisons. Default: the scenario's ensemble.size, 1 without one."
        ),
    ),
]


#: Options of every command that writes figures (names shared by all of them).
class FigureFormat(enum.StrEnum):
    """File formats of the figures (``--figure-format``): ``png``, ``svg`` or ``pdf``.

    Each member equals its name as a string. A PDF gets a PNG beside it, which the HTML
    report embeds.

    Parameters
    ----------
    value : str
        Looks a member up by its value: ``FigureFormat("svg")`` is ``FigureFormat.svg``;
        any other string raises ValueError.
    names, module, qualname, type, start, boundary
        Arguments of :class:`enum.Enum`'s functional API, which makes a new enum; not
        used with this class, which has its members.
    """

    png = "png"
    svg = "svg"
    pdf = "pdf"


FigureFormatOpt = Annotated[
    FigureFormat,
    typer.Option(
        "--figure-format", help="File format of the figures (a PDF gets a PNG beside it for the HTML report)."
    ),
]
DpiOpt = Annotated[
    float | None,
    typer.Option("--dpi", min=20, max=1200, help="Raster resolution, dots per inch (default 150)."),
]


class Engine(enum.StrEnum):
    """Physics engines (``--engine``): ``embedded`` (the model of docs/model.md), ``mujoco``, ``dart``.

    Each member equals its name as a string, the name :func:`platoonlab.engine.get_engine`
    takes.

    Parameters
    ----------
    value : str
        Looks a member up by its value: ``Engine("mujoco")`` is ``Engine.mujoco``; any
        other string raises ValueError.
    names, module, qualname, type, start, boundary
        Arguments of :class:`enum.Enum`'s functional API, which makes a new enum; not
        used with this class, which has its members.
    """

    embedded = "embedded"
    mujoco = "mujoco"
    dart = "dart"


EngineOpt = Annotated[Engine, typer.Option("--engine", help="Physics engine.")]

console = Console(highlight=False)
err_console = Console(stderr=True, highlight=False)
#: -v count of the current invocation (0: normal, 1: step timings, 2: tracebacks of errors).
VERBOSITY = {"level": 0}


def set_verbosity(quiet: bool, verbose: int) -> None:
    """Set the verbosity of the current invocation from the root options.

    Parameters
    ----------
    quiet : bool
        ``-q``: silence :data:`console` (stdout); errors and warnings still go to stderr.
        Wins over ``verbose``.
    verbose : int
        Count of ``-v``: 0 normal, 1 step lines with elapsed times on stderr, 2 also the
        traceback of an error. Stored in :data:`VERBOSITY`.
    """
    console.quiet = quiet
    VERBOSITY["level"] = 0 if quiet else verbose


#: Added to the status while numba compiles (not when it loads from its disk cache).
COMPILING = "compiling the engine for this machine (once; later runs load it from the cache)"


@contextlib.contextmanager
def noting_compiles(say: Callable[[], None]) -> Iterator[None]:
    """Call ``say()`` when numba starts compiling, while the context is active.

    numba reports a compile, and not a load from its disk cache, as a ``numba:compile``
    event; only the outermost compile of a nest calls ``say``.

    Parameters
    ----------
    say : callable
        Called with no argument at the start of each outermost compile.
    """
    from numba.core import event

    depth = [0]

    class _Outermost(event.Listener):
        def on_start(self, ev: event.Event) -> None:
            depth[0] += 1
            if depth[0] == 1:
                say()

        def on_end(self, ev: event.Event) -> None:
            depth[0] -= 1

    listener = _Outermost()
    event.register("numba:compile", listener)
    try:
        yield
    finally:
        event.unregister("numba:compile", listener)


@contextlib.contextmanager
def status(message: str) -> Iterator[Callable[[str], None]]:
    """Show what a command is doing; yield ``update(message)``.

    A spinner on a terminal; plain lines on stderr when stdout is not a terminal (or with
    ``-v``), each with the seconds elapsed since the start; nothing with ``-q``. While
    numba compiles (a first run on a machine), the status says so (:data:`COMPILING`).

    Parameters
    ----------
    message : str
        The first status line; ``update(message)`` replaces it.

    Yields
    ------
    callable
        ``update(message: str) -> None``, to report the next step.
    """
    t0 = time.perf_counter()
    if console.quiet:
        yield lambda _msg: None
        return
    if console.is_terminal and VERBOSITY["level"] == 0:
        current = [message]
        with console.status(message) as st:

            def update(msg: str) -> None:
                current[0] = msg
                st.update(msg)

            with noting_compiles(lambda: st.update(f"{current[0]} — {COMPILING}")):
                yield update
        return

    def line(msg: str) -> None:
        err_console.print(f"[{time.perf_counter() - t0:7.1f} s] {msg}", markup=False, soft_wrap=True)

    line(message)
    with noting_compiles(lambda: line(COMPILING)):
        yield line


def print_frame(
    df: pd.DataFrame, title: str, *, digits: int = 4, styles: dict[str, str] | None = None
) -> None:
    """Print a table that stays readable at any width.

    On a terminal a rich table whose cells wrap (never cut to "…"); otherwise the
    full table as CSV under a ``# title`` line and above a blank line, for pipes and files.

    Parameters
    ----------
    df : pandas.DataFrame
        The table; its index is not printed. NaN and None cells print empty.
    title : str
        Title above the table (the ``# title`` line in CSV).
    digits : int
        Significant digits of float cells (``%.<digits>g``).
    styles : dict of str to str, optional
        Rich style by cell text, e.g. ``{"violated": "bold red"}``: a cell whose text is a key is
        printed in that style (terminal only).
    """

    def cell(v: object) -> str:
        if isinstance(v, float):
            return "" if math.isnan(v) else f"{v:.{digits}g}"
        return "" if v is None else str(v)

    if not console.is_terminal:
        text = df.to_csv(index=False, float_format=f"%.{digits}g", lineterminator="\n")
        console.print(f"# {title}\n{text}", markup=False, highlight=False, soft_wrap=True)
        return
    t = Table(title=title, title_justify="left")
    for col in df.columns:
        text_col = df[col].dtype == object
        t.add_column(str(col), justify="left" if text_col else "right", overflow="fold")
    for _, row in df.iterrows():
        cells = [escape(cell(v)) for v in row]
        t.add_row(*[f"[{styles[c]}]{c}[/]" if styles and c in styles else c for c in cells])
    console.print(t)


EXIT_BAD_INPUT = 2
EXIT_DIVERGED = 3
#: check-bounds: a hypothesis or the conclusion of the paper's theorem fails on the run.
EXIT_BOUNDS_VIOLATED = 4


def _show_note(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: object = None,
    line: str | None = None,
) -> None:
    if issubclass(category, PlatoonlabNote):
        err_console.print(f"[yellow]note:[/] {escape(str(message))}", soft_wrap=True)
    else:
        _default_showwarning(message, category, filename, lineno, file, line)  # type: ignore[arg-type]


_default_showwarning = warnings.showwarning


def run_app(app: typer.Typer, args: list[str] | None = None) -> int:
    """Run the typer app, turning platoonlab errors into one line and an exit code.

    Exit codes: 0 success, 1 another failure (e.g. a busy output folder), 2 bad input
    (nothing is written), 3 a run diverged, 4 violated bounds (``check-bounds``), 130
    interrupted. A command's own ``typer.Exit`` code is passed through.

    Parameters
    ----------
    app : typer.Typer
        The application, :data:`platoonlab.cli.app`.
    args : list of str, optional
        Command-line arguments without the program name; None reads ``sys.argv``.

    Returns
    -------
    int
        The exit code.
    """
    warnings.filterwarnings("ignore", module="numba")
    warnings.simplefilter("always", PlatoonlabNote)
    warnings.showwarning = _show_note
    try:
        rc = app(args=args, standalone_mode=False, prog_name="platoonlab")
    except ScenarioError as exc:
        _error(exc)
        _traceback()
        return EXIT_BAD_INPUT
    except SimulationDiverged as exc:
        _error(exc)
        return EXIT_DIVERGED
    except PlatoonlabError as exc:
        _error(exc)
        _traceback()
        return 1
    except typer.Exit as exc:
        return int(exc.exit_code)
    except typer.Abort:
        err_console.print("aborted")
        return 130
    except ModuleNotFoundError as exc:
        root = (exc.name or "").split(".")[0]
        if root not in EXTRAS:
            raise
        _error(MissingExtra(root))
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        err_console.print("interrupted")
        return 130
    except Exception as exc:
        # Usage errors of typer's (vendored) click carry their own message and exit code.
        if hasattr(exc, "show") and hasattr(exc, "exit_code"):
            if not hasattr(exc, "format_message"):
                exc.show()
                return int(exc.exit_code)
            # One line, like every other bad input: the message and where the help is.
            ctx = getattr(exc, "ctx", None)
            where = f" (see '{ctx.command_path} --help')" if ctx is not None else ""
            _error(" ".join(exc.format_message().replace("Value error, ", "").split()) + where)
            return int(exc.exit_code)
        raise
    # Without standalone mode click returns the code of a typer.Exit instead of raising it.
    return rc if isinstance(rc, int) else 0


def _traceback() -> None:
    if VERBOSITY["level"] >= 2:
        err_console.print(traceback.format_exc(), markup=False, highlight=False)


def _error(exc: Exception | str) -> None:
    """One line on stderr; the message is printed literally (no rich markup)."""
    err_console.print(f"[bold red]error:[/] {escape(str(exc))}", soft_wrap=True)


def load_world(spec: str) -> CompiledScenario:
    """Load and compile a scenario given as a TOML file or a built-in name.

    Parameters
    ----------
    spec : str
        Path of a scenario TOML file, or the name of a built-in (``platoonlab scenario
        list``).

    Returns
    -------
    CompiledScenario
        The validated, compiled scenario; bad input raises ScenarioError.
    """
    from platoonlab.scenario.compile import compile_scenario
    from platoonlab.scenario.load import load_scenario

    scenario, base = load_scenario(spec)
    return compile_scenario(scenario, base)


def exit_if_diverged(diverged: int, total: int, what: str = "runs") -> None:
    """Say how many of ``total`` runs diverged; exit with :data:`EXIT_DIVERGED` if any did.

    Parameters
    ----------
    diverged : int
        Number of diverged runs; 0 prints nothing and returns.
    total : int
        Number of runs in all.
    what : str
        What was counted, for the message ("runs", "trials", ...).
    """
    if diverged:
        err_console.print(f"[bold yellow]{diverged} of {total} {what} diverged[/]", soft_wrap=True)
        raise typer.Exit(EXIT_DIVERGED)


def out_dir(given: Path | None, default: str) -> Path:
    """The output folder: the user's, or ``results/<default>``.

    Parameters
    ----------
    given : Path or None
        The ``--out`` option; returned unchanged when given.
    default : str
        Folder name under ``results/`` (relative to the working directory) otherwise.
    """
    return given if given is not None else Path("results") / default

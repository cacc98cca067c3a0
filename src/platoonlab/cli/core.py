"""Core commands: ``paper``, ``run`` and ``scenario``."""

from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich import box
from rich.table import Table

from platoonlab.cli.common import (
    ControllersOpt,
    DpiOpt,
    Engine,
    EngineOpt,
    EnsembleOpt,
    FigureFormat,
    FigureFormatOpt,
    ForceOpt,
    OutOpt,
    console,
    load_world,
    out_dir,
    status,
)
from platoonlab.errors import ScenarioError
from platoonlab.io import claim_output
from platoonlab.validation import NAME_RE, shorten

if TYPE_CHECKING:
    import pandas as pd

    from platoonlab.pipeline import Experiment


def _views(df: pd.DataFrame, steady_after: float) -> list[tuple[str, pd.DataFrame]]:
    """The whole-run and the steady columns of a paper table, each beside the paper's."""
    import pandas as pd

    # "stopped <controller>" columns (a diverged run) are said once below the tables instead
    df = df[[c for c in df.columns if not str(c).startswith("stopped ")]]
    keys = [c for c in df.columns if not pd.api.types.is_numeric_dtype(df[c])]
    paper = [c for c in df.columns if c.startswith("paper")]
    ours = [c for c in df.columns if c not in keys + paper and "(line)" not in c]
    whole = [c for c in ours if not c.endswith(" steady")]
    steady = {c: c[: -len(" steady")] for c in ours if c.endswith(" steady")}
    return [
        ("whole run", df[keys + whole + paper]),
        (f"steady, t ≥ {steady_after:g} s", df[keys + list(steady) + paper].rename(columns=steady)),
    ]


def _print_ensemble_tables(exp: Experiment) -> None:
    """Tables I and II over the ensemble: mean ± CI half-width (the CSVs have the ends)."""
    from platoonlab.report.verdict import ensemble_display

    n = exp.metrics["ensemble"]["size"]
    steady_after = exp.world.scenario.timing.steady_after
    for key, title in (
        ("table1_tracking", "Table I — RMS tracking error (m)"),
        ("table2_gap", "Table II — RMS gap error (m)"),
    ):
        for window, words in (("whole", "whole run"), ("steady", f"steady, t ≥ {steady_after:g} s")):
            df = ensemble_display(exp.tables["ensemble_values"], key, digits=3, hw_digits=1, window=window)
            t = Table(
                title=f"{title}, {words}, mean ± CI half-width over {n} replicas",
                title_justify="left",
                box=box.SIMPLE_HEAD,
                padding=(0, 1),
            )
            for col in df.columns:
                t.add_column(_short(col), justify="left" if col in ("row", "quantity") else "right")
            for _, row in df.iterrows():
                t.add_row(*[_cell(v) for v in row])
            console.print(t)
    console.print(
        "[dim]The nominal run's tables (replica 0): table1_tracking.csv, table2_gap.csv; every "
        "value with its interval: ensemble_values.csv.[/]"
    )


def _print_tables(exp: Experiment) -> None:
    import pandas as pd

    if "ensemble_values" in exp.tables:
        _print_ensemble_tables(exp)
        return
    steady_after = exp.world.scenario.timing.steady_after
    for key, title in (
        ("table1_tracking", "Table I — RMS tracking error (m)"),
        ("table2_gap", "Table II — RMS gap error along the path (m)"),
    ):
        # The paper's layout; the straight-line gap columns are in table2_gap.csv.
        for view, df in _views(exp.tables[key], steady_after):
            t = Table(title=f"{title}, {view}", title_justify="left", box=box.SIMPLE_HEAD, padding=(0, 1))
            for col in df.columns:
                text = not pd.api.types.is_numeric_dtype(df[col])
                t.add_column(
                    _short(col),
                    justify="left" if text else "right",
                    no_wrap=True,
                    style="dim" if col.startswith("paper") else None,
                )
            for _, row in df.iterrows():
                t.add_row(*[_cell(v) for v in row])
            console.print(t)
    if any(col.startswith("paper") for col in exp.tables["table1_tracking"].columns):
        console.print(
            "[dim]paper columns: the paper's Gazebo results (one number per row, over its "
            "whole run), for reference. proposed/standard < 1: the proposed law is "
            "better; the last row of Table II (r2-r3 / r1-r2) is the growth from the "
            "first pair to the last. All columns: table1_tracking.csv, "
            "table2_gap.csv.[/]"
        )


def _short(name: str) -> str:
    """Column headers that fit 80 columns: standard → std, proposed → prop."""
    short = name.replace("standard", "std").replace("proposed", "prop").replace("position", "axis")
    return short.replace("paper ", "paper\n")


def _cell(v: object) -> str:
    if isinstance(v, float):
        return "—" if v != v else f"{v:.4f}"
    # robot1-robot2 → r1-r2, so that the growth row "r2-r3 / r1-r2" fits a column
    return str(v).replace("robot", "r")


def _experiment(
    spec: str,
    controllers: list[str] | None,
    engine: str,
    out: Path,
    figures: bool,
    force: bool = False,
    figure_format: str = "png",
    dpi: float | None = None,
    ensemble: int | None = None,
) -> Experiment:
    from platoonlab.cli.verdict_print import print_verdict
    from platoonlab.outputs import write_outputs
    from platoonlab.pipeline import run_experiment

    world = load_world(spec)
    t0 = time.perf_counter()
    with claim_output(out, force=force), status(f"running {world.scenario.name} ({engine})…") as update:
        exp = run_experiment(
            world,
            controllers,
            engine=engine,
            progress=lambda n: update(f"running {world.scenario.name} with {n} ({engine})"),
            ensemble=ensemble,
            detail=update,
        )
        update("writing outputs…")
        print_verdict(exp.tables["claims"], exp.metrics)
        _print_tables(exp)
        write_outputs(exp, out, figures=figures, figure_format=figure_format, dpi=dpi)
    wrote = "metrics.json, tables CSV, timeseries.parquet, scenario.toml"
    wrote += ", figures, report.html" if figures else "; no figures or report (--no-figures)"
    console.print(f"wrote {out}/ in {time.perf_counter() - t0:.1f} s ({wrote})")
    if exp.diverged:
        # The folder holds the series up to the divergence; the exit code is still 3.
        raise next(iter(exp.diverged.values()))
    return exp


def register(app: typer.Typer) -> None:
    """Add the core commands ``paper``, ``run`` and ``scenario list|show`` to ``app``.

    Parameters
    ----------
    app : typer.Typer
        The application the commands are registered on (:data:`platoonlab.cli.app`).
    """

    @app.command()
    def paper(
        out: OutOpt = None,
        engine: EngineOpt = Engine.embedded,
        figures: Annotated[bool, typer.Option(help="Write figures and report.html.")] = True,
        force: ForceOpt = False,
        figure_format: FigureFormatOpt = FigureFormat.png,
        dpi: DpiOpt = None,
        ensemble: EnsembleOpt = None,
    ) -> None:
        """Run the paper's experiment with both controllers: the claims' verdicts, Tables I and II."""
        _experiment(
            "paper", None, engine, out_dir(out, "paper"), figures, force, figure_format, dpi, ensemble
        )

    @app.command("run")
    def run_cmd(
        scenario: Annotated[str, typer.Argument(help="A scenario TOML file or built-in name.")],
        controller: ControllersOpt = None,
        out: OutOpt = None,
        engine: EngineOpt = Engine.embedded,
        figures: Annotated[bool, typer.Option(help="Write figures and report.html.")] = True,
        force: ForceOpt = False,
        figure_format: FigureFormatOpt = FigureFormat.png,
        dpi: DpiOpt = None,
        ensemble: EnsembleOpt = None,
    ) -> None:
        """Run any scenario with its controllers (or those named) and write the outputs."""
        name = Path(scenario).stem if scenario.endswith(".toml") else Path(scenario).name
        if out is None and not NAME_RE.fullmatch(name):
            raise ScenarioError(f"--out: needed, {shorten(name)} does not make a folder name")
        _experiment(
            scenario, controller, engine, out_dir(out, name), figures, force, figure_format, dpi, ensemble
        )

    scen = typer.Typer(help="Built-in scenarios.", no_args_is_help=True)
    app.add_typer(scen, name="scenario")

    @scen.command("list")
    def scenario_list() -> None:
        """List the built-in scenarios, one per line with a description."""
        from platoonlab.scenario.builtins import BUILTINS

        for name, (_, desc) in BUILTINS.items():
            console.print(f"{name:<18} {desc}", soft_wrap=True)

    @scen.command("show")
    def scenario_show(name: Annotated[str, typer.Argument(help="Built-in scenario name.")]) -> None:
        """Print a built-in scenario as TOML you can copy and edit, its effective tables included.

        The [uncertainty] set (what check-bounds assumes) and the [ensemble] table (what
        --ensemble perturbs) are printed with the values a run uses, also where the
        built-in leaves them to their defaults.
        """
        from platoonlab.scenario.ensemble import EnsembleConfig
        from platoonlab.scenario.load import builtin, to_toml
        from platoonlab.scenario.sensing import Actuation
        from platoonlab.scenario.uncertainty import UncertaintySet

        sc = builtin(name)
        sc = sc.model_copy(
            update={
                "uncertainty": sc.uncertainty or UncertaintySet(),
                "ensemble": sc.ensemble or EnsembleConfig(),
                "actuation": sc.actuation or Actuation(),
            }
        )
        text = to_toml(sc)
        if sc.sensing is None or sc.sensing.rate is None or sc.sensing.odometry is None:
            # Off by default and without a TOML value for "off": shown as comments (docs/model.md §5.5).
            text += (
                "\n# [sensing] rate = 30.0            # Hz: refresh the measurement every"
                " round(1/(rate·T_c)) periods\n# [sensing.odometry]               # dead reckoning"
                " from the wheel encoders\n# right_radius_error = 0.0\n# left_radius_error = 0.0\n"
                "# track_error = 0.0\n"
            )
        console.print(text, markup=False, soft_wrap=True)

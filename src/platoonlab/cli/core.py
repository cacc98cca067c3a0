"""Core commands: ``paper``, ``run`` and ``scenario``."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from platoonlab.cli.common import ControllersOpt, ForceOpt, OutOpt, console, load_world, out_dir
from platoonlab.errors import ScenarioError
from platoonlab.io import claim_output
from platoonlab.pipeline import Experiment, run_experiment, write_outputs
from platoonlab.scenario.builtins import BUILTINS
from platoonlab.scenario.load import builtin, to_toml
from platoonlab.validation import NAME_RE, shorten

EngineOpt = Annotated[str, typer.Option("--engine", help="Physics engine: embedded or mujoco.")]


def _print_tables(exp: Experiment) -> None:
    for key, title in (("table1_tracking", "Table I — RMS tracking error (m)"),
                       ("table2_gap", "Table II — RMS gap error along the path (m)")):  # fmt: skip
        df = exp.tables[key]
        # The paper's layout; the straight-line gap columns are in table2_gap.csv.
        df = df[[c for c in df.columns if not c.endswith("(line)")]]
        t = Table(title=title, title_justify="left")
        for col in df.columns:
            paper = col.startswith("paper")
            text = df[col].dtype == object
            t.add_column(col, justify="left" if text else "right", no_wrap=text,
                         style="dim" if paper else None)  # fmt: skip
        for _, row in df.iterrows():
            t.add_row(*[f"{v:.4f}" if isinstance(v, float) else str(v) for v in row])
        console.print(t)
    if any(col.startswith("paper") for col in exp.tables["table1_tracking"].columns):
        console.print("[dim]paper columns: the paper's Gazebo results, for reference.[/]")


def _experiment(spec: str, controllers: list[str] | None, engine: str, out: Path,
                figures: bool, force: bool = False) -> Experiment:  # fmt: skip
    world = load_world(spec)
    t0 = time.perf_counter()
    with claim_output(out, force=force), console.status("running…") as status:
        exp = run_experiment(
            world, controllers, engine=engine,
            progress=lambda n: status.update(f"running {world.scenario.name} with {n} ({engine})"),
        )  # fmt: skip
        status.update("writing outputs…")
        _print_tables(exp)
        write_outputs(exp, out, figures=figures)
    console.print(f"wrote {out}/ in {time.perf_counter() - t0:.1f} s "
                  "(metrics.json, tables CSV, timeseries.parquet, figures, report.html)")  # fmt: skip
    if exp.diverged:
        # The folder holds the series up to the divergence; the exit code is still 3.
        raise next(iter(exp.diverged.values()))
    return exp


def register(app: typer.Typer) -> None:
    """Add the core commands to ``app``."""

    @app.command()
    def paper(
        out: OutOpt = None,
        engine: EngineOpt = "embedded",
        figures: Annotated[bool, typer.Option(help="Write figures and report.html.")] = True,
        force: ForceOpt = False,
    ) -> None:
        """Run the paper's experiment with both controllers and print Tables I and II."""
        _experiment("paper", None, engine, out_dir(out, "paper"), figures, force)

    @app.command("run")
    def run_cmd(
        scenario: Annotated[str, typer.Argument(help="A scenario TOML file or built-in name.")],
        controller: ControllersOpt = None,
        out: OutOpt = None,
        engine: EngineOpt = "embedded",
        figures: Annotated[bool, typer.Option(help="Write figures and report.html.")] = True,
        force: ForceOpt = False,
    ) -> None:
        """Run any scenario with its controllers (or those named) and write the outputs."""
        name = Path(scenario).stem if scenario.endswith(".toml") else Path(scenario).name
        if out is None and not NAME_RE.fullmatch(name):
            raise ScenarioError(f"--out: needed, {shorten(name)} does not make a folder name")
        _experiment(scenario, controller, engine, out_dir(out, name), figures, force)

    scen = typer.Typer(help="Built-in scenarios.", no_args_is_help=True)
    app.add_typer(scen, name="scenario")

    @scen.command("list")
    def scenario_list() -> None:
        """List the built-in scenarios, one per line with a description."""
        for name, (_, desc) in BUILTINS.items():
            console.print(f"{name:<18} {desc}", soft_wrap=True)

    @scen.command("show")
    def scenario_show(name: Annotated[str, typer.Argument(help="Built-in scenario name.")]) -> None:
        """Print a built-in scenario as TOML you can copy and edit."""
        console.print(to_toml(builtin(name)), markup=False, soft_wrap=True)

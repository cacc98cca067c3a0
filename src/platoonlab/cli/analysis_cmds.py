"""Analysis commands: ``check-bounds``, ``ablate`` and ``tune`` (issue 7)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import pandas as pd
import typer
from rich.table import Table

from platoonlab.cli.common import console


def _print_frame(df: pd.DataFrame, title: str, styles: dict[str, str] | None = None) -> None:
    t = Table(title=title, title_justify="left")
    for col in df.columns:
        t.add_column(str(col), justify="left" if df[col].dtype == object else "right")
    for _, row in df.iterrows():
        cells = []
        for v in row:
            if isinstance(v, float):
                cells.append(f"{v:.4g}")
            else:
                s = str(v)
                cells.append(f"[{styles[s]}]{s}[/]" if styles and s in styles else s)
        t.add_row(*cells)
    console.print(t)


def register(app: typer.Typer) -> None:
    """Add the analysis commands to ``app``."""

    @app.command("check-bounds")
    def check_bounds(
        run_dir: Annotated[Path, typer.Argument(help="A run folder (platoonlab run/paper --out).")],
        controller: Annotated[
            list[str] | None, typer.Option("--controller", "-c", help="Controller(s) to check.")
        ] = None,
        scale: Annotated[float, typer.Option("--scale", help="Multiply every K* by this.")] = 1.0,
        plots: Annotated[bool, typer.Option(help="Write PNG plots.")] = True,
    ) -> None:
        """Check |ε| ≤ the paper's bound structure with the true K* at every sample.

        Writes RUN_DIR/bounds/ (bounds.json, plots of ε vs bound, K̂ vs K*, V(t)).
        Exit 0 when the bounds hold for every robot, 1 when they do not.
        """
        from platoonlab.analysis import bounds

        with console.status("checking bounds…"):
            _, results = bounds.check_run(run_dir, controller, scale=scale)
            out = bounds.write_bounds(run_dir, results, plots=plots)
        _print_frame(bounds.bounds_frame(results), f"Bound check (K* × {scale:g})",
                     {"hold": "green", "violated": "bold red"})  # fmt: skip
        for cb in results:
            for rb in cb.robots:
                for v in rb.first_violations:
                    console.print(
                        f"[red]violation[/] {cb.controller} {v['robot']} t = {v['t']:.3f} s "
                        f"ε_{v['channel']} = {v['eps']:.4g}, bound = {v['bound']:.4g}"
                    )
        for note in bounds.COEFFICIENT_NOTES:
            console.print(f"[dim]coefficient vs paper: {note}[/]", soft_wrap=True)
        for cb in results:
            for note in cb.notes:
                console.print(f"[dim]{cb.controller}: {note}[/]", soft_wrap=True)
        ok = all(cb.holds for cb in results)
        console.print(f"wrote {out}/ — bounds {'hold' if ok else 'VIOLATED'}")
        if not ok:
            # SystemExit, not typer.Exit: run_app (standalone_mode=False) drops Exit codes.
            raise SystemExit(1)

    @app.command("ablate")
    def ablate(
        scenario: Annotated[str, typer.Argument(help="A scenario TOML file or built-in name.")],
        controller: Annotated[
            str | None, typer.Option("--controller", "-c", help="Controller to vary (default: proposed).")
        ] = None,
        out: Annotated[Path | None, typer.Option("--out", help="Output folder.")] = None,
    ) -> None:
        """Run a scenario under controller variants and tabulate them (CSV + JSON).

        Factors: cross_adaptation, switching (with chattering), boundary layer ε,
        control period, adaptive-gain initial values; other controllers as references.
        """
        from platoonlab.analysis import ablation
        from platoonlab.cli.common import load_world, out_dir

        world = load_world(scenario)
        name = controller or ablation.default_controller(world)
        with console.status(f"running the ablation of {name} on {world.scenario.name}…"):
            table = ablation.run_ablation(world, name)
        folder = ablation.write_ablation(
            table, out_dir(out, f"ablate-{world.scenario.name}"),
            {"scenario": world.scenario.name, "controller": name,
             "duration_s": world.scenario.timing.duration},
        )  # fmt: skip
        short = table.rename(columns={"controller": "ctrl", "rms_gap": "gap", "chattering": "chatter",
                                      "diverged": "div"})  # fmt: skip
        _print_frame(short, f"Ablation of {name} on {world.scenario.name} "
                     "(means over robots / pairs; RMS in m, chattering N·m/s, effort N·m)")  # fmt: skip
        console.print(f"wrote {folder}/ (ablation.csv, ablation.json)")

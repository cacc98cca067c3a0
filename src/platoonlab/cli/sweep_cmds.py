"""Sweep commands: ``sweep`` (run, resumable) and ``sweep-report``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from platoonlab.cli.common import (
    DpiOpt,
    Engine,
    FigureFormat,
    FigureFormatOpt,
    ForceOpt,
    console,
    exit_if_diverged,
    out_dir,
    print_frame,
)
from platoonlab.io import output_folder


def register(app: typer.Typer) -> None:
    """Add the sweep commands ``sweep`` and ``sweep-report`` to ``app``.

    Parameters
    ----------
    app : typer.Typer
        The application the commands are registered on (:data:`platoonlab.cli.app`).
    """

    @app.command("sweep")
    def sweep_cmd(
        sweep_file: Annotated[Path, typer.Argument(help="The sweep TOML file.")],
        scheduler: Annotated[
            str | None, typer.Option("--scheduler", help="Dask scheduler address (tcp://host:8786).")
        ] = None,
        workers: Annotated[
            int | None, typer.Option("--workers", help="Local worker processes (default: cores; 0: serial).")
        ] = None,
        batch_size: Annotated[
            int | None, typer.Option("--batch-size", min=1, help="Runs per batch (default: the file's).")
        ] = None,
        serial: Annotated[bool, typer.Option("--serial", help="Run in this process, without Dask.")] = False,
        out: Annotated[Path | None, typer.Option("--out", help="Results folder.")] = None,
        timeseries: Annotated[
            bool, typer.Option("--timeseries", help="Also keep each run's full time series (Parquet).")
        ] = False,
        engine: Annotated[
            Engine | None, typer.Option("--engine", help="Physics engine (default: the file's engine).")
        ] = None,
        force: ForceOpt = False,
    ) -> None:
        """Run a sweep of scenario variants in batches; rerunning skips stored runs."""
        from platoonlab.sweep import expand, read_sweep, run_sweep
        from platoonlab.sweep.progress import SweepProgress

        spec, folder = read_sweep(sweep_file)
        if timeseries:
            spec = spec.model_copy(update={"timeseries": True})
        if engine is not None:
            spec = spec.model_copy(update={"engine": str(engine)})
        with console.status("expanding and validating the sweep…"):
            plan = expand(spec, folder)
        target = out_dir(out, f"sweep-{spec.name}")
        if serial or workers == 0:
            where = "this process (serial)"
        else:
            where = scheduler or f"a local cluster of {workers or 'one per core'} workers"
        console.print(
            f"{spec.name}: {len(plan.runs)} runs ({', '.join(plan.factor_names) or 'no factors'}"
            f" × controllers) → {target}/ on {where}"
        )
        with output_folder(target, force=force, kind="sweep"), SweepProgress(console, spec.name) as bar:
            res = run_sweep(
                plan,
                target,
                scheduler=scheduler,
                workers=workers,
                serial=serial,
                batch_size=batch_size,
                on_start=bar.start,
                on_batch=bar.batch,
            )
        console.print(
            f"{res.executed_runs} runs in {res.executed_batches} batches in {res.elapsed:.1f} s"
            f" ({res.runs_per_s:.2f} runs/s); {res.skipped} already stored"
        )
        for name in res.set_aside:
            console.print(
                f"[yellow]set aside the unreadable part {name} (its runs were recomputed)[/]", soft_wrap=True
            )
        if res.failed_batches:
            from platoonlab.sweep.runner import SweepBatchesFailed

            first = next(iter(res.failed_batches.items()))
            raise SweepBatchesFailed(
                f"{len(res.failed_batches)} batches failed after retries (rerun to retry them);"
                f" first: {first[0]}: {first[1]}"
            )
        if res.diverged and spec.expect_divergence:
            console.print(f"{res.diverged} of {res.total} runs diverged (expected: expect_divergence = true)")
        elif res.diverged:
            exit_if_diverged(res.diverged, res.total)

    @app.command("sweep-report")
    def sweep_report_cmd(
        results: Annotated[Path, typer.Argument(help="A sweep results folder.")],
        x: Annotated[str | None, typer.Option("--x", help="Factor on the x axis of the maps.")] = None,
        y: Annotated[str | None, typer.Option("--y", help="Factor on the y axis of the maps.")] = None,
        out: Annotated[Path | None, typer.Option("--out", help="Report folder (default: RESULTS).")] = None,
        force: ForceOpt = False,
        figure_format: FigureFormatOpt = FigureFormat.png,
        dpi: DpiOpt = None,
    ) -> None:
        """Runs completed and diverged per controller, statistics, robustness maps and distributions."""
        from platoonlab.report.figstyle import DPI
        from platoonlab.sweep.report import write_report

        with output_folder(out or results, force=force, kind="sweep-report"):
            rep = write_report(
                results,
                out or results,
                x=x,
                y=y,
                figure_format=figure_format,
                dpi=DPI if dpi is None else dpi,
            )
        for line in rep.lines:  # first: how many runs completed and diverged out of n, and where
            console.print(line, markup=False, soft_wrap=True)
        console.print(rep.status.drop(columns="diverged_where").to_string(), markup=False, soft_wrap=True)
        for ctrl, sub in rep.summary.groupby("controller", sort=False):
            cols = sub[["label", "n", "mean", "std", "min", "max", "worst_case"]]
            print_frame(
                cols.rename(columns={"label": "metric"}), f"{ctrl}: statistics over {sub['covers'].iloc[0]}"
            )
        console.print(f"wrote {rep.html} (and sweep_summary.csv, {figure_format.upper()} figures)")

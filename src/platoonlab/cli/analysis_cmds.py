"""Analysis commands: ``check-bounds``, ``ablate`` and ``tune``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from platoonlab.cli.common import (
    EXIT_BOUNDS_VIOLATED,
    ForceOpt,
    console,
    err_console,
    exit_if_diverged,
    print_frame,
    status,
)
from platoonlab.cli.progress import TrialProgress
from platoonlab.errors import ScenarioError
from platoonlab.io import claim_output, output_folder


def register(app: typer.Typer) -> None:
    """Add the analysis commands ``check-bounds``, ``ablate`` and ``tune`` to ``app``.

    Parameters
    ----------
    app : typer.Typer
        The application the commands are registered on (:data:`platoonlab.cli.app`).
    """

    @app.command("check-bounds")
    def check_bounds(
        run_dir: Annotated[Path, typer.Argument(help="A run folder (platoonlab run/paper --out).")],
        controller: Annotated[
            list[str] | None, typer.Option("--controller", "-c", help="Controller(s) to check.")
        ] = None,
        plots: Annotated[bool, typer.Option(help="Write PNG plots.")] = True,
        out: Annotated[
            Path | None, typer.Option("--out", help="Output folder (default: RUN_DIR/bounds/).")
        ] = None,
    ) -> None:
        """Check the paper's theorem on a run with K* and β fixed a priori.

        K* and β come from the scenario's \\[uncertainty] set (default: the paper's) and
        its path, never from the run (docs/bounds.md). Per robot and channel: did the
        run stay in the set, worst |ε|/bound and where, V(t) against β. Writes
        RUN_DIR/bounds/, or the --out folder (bounds.json, plots of ε vs bound, K̂ vs
        K*, V(t), report.html). Exit 0 when hypotheses and conclusion hold, 4 (with one
        line naming robot, channel, time and hypothesis) when they do not, 2 on bad input.
        """
        from platoonlab.analysis import bounds, bounds_report

        bounds_report.bounds_target(run_dir, out)  # a bad --out fails before the check runs
        with status(f"checking the bounds of {run_dir}…"):
            world, results = bounds.check_run(run_dir, controller)
            out = bounds_report.write_bounds(run_dir, world, results, plots=plots, out=out)
        src = "the scenario's [uncertainty]" if world.scenario.uncertainty else "the paper's default set"
        print_frame(
            bounds_report.bounds_frame(results),
            f"Bound check, a-priori K* from {src}",
            styles={"hold": "green", "violated": "bold red", "NO": "bold red"},
        )
        for cc in results:
            for note in cc.notes:
                console.print(f"[dim]{cc.controller}: {note}[/]", soft_wrap=True)
        console.print(f"wrote {out}/")
        bad = [(cc.controller, cc.first_violation()) for cc in results if not cc.holds]
        if bad:
            for name, f in bad:
                err_console.print(f"bounds violated: {name}: {f.line()}", soft_wrap=True, markup=False)
            raise typer.Exit(EXIT_BOUNDS_VIOLATED)
        console.print("bounds hold: hypotheses, |ε| ≤ bound and V ≤ max(V(0), β) for every robot")

    @app.command("ablate")
    def ablate(
        scenario: Annotated[str, typer.Argument(help="A scenario TOML file or built-in name.")],
        controller: Annotated[
            str | None, typer.Option("--controller", "-c", help="Controller to vary (default: proposed).")
        ] = None,
        out: Annotated[Path | None, typer.Option("--out", help="Output folder.")] = None,
        force: ForceOpt = False,
    ) -> None:
        """Run a scenario under controller variants and tabulate them (CSV + JSON).

        Factors: cross_adaptation, switching (with chattering), boundary layer ε,
        control period, adaptive-gain initial values; other controllers as references.
        """
        from platoonlab.analysis import ablation
        from platoonlab.cli.common import load_world, out_dir

        world = load_world(scenario)
        name = controller or ablation.default_controller(world)
        target = out_dir(out, f"ablate-{world.scenario.name}")
        with claim_output(target, force=force):
            with status(f"running the ablation of {name} on {world.scenario.name}…"):
                table = ablation.run_ablation(world, name)
            folder = ablation.write_ablation(
                table,
                target,
                {
                    "scenario": world.scenario.name,
                    "controller": name,
                    "duration_s": world.scenario.timing.duration,
                },
            )
        short = table.rename(
            columns={"controller": "ctrl", "rms_gap": "gap", "chattering": "chatter", "diverged": "div"}
        )
        print_frame(
            short,
            f"Ablation of {name} on {world.scenario.name} "
            "(means over robots / pairs; RMS in m, chattering N·m/s, effort N·m)",
        )
        console.print(f"wrote {folder}/ (ablation.csv, ablation.json)")

    @app.command("tune")
    def tune_cmd(
        scenario: Annotated[str, typer.Argument(help="A scenario TOML file or built-in name.")],
        trials: Annotated[int, typer.Option("--trials", "-n", help="New trials to run.")],
        controller: Annotated[
            str | None, typer.Option("--controller", "-c", help="Controller to tune (default: proposed).")
        ] = None,
        param: Annotated[
            list[str] | None,
            typer.Option("--param", help="Search range NAME=LOW:HIGH[:log] (repeatable)."),
        ] = None,
        weights: Annotated[
            str | None,
            typer.Option("--weights", help="Objective weights, e.g. tracking=1,gap=1,effort=0.01."),
        ] = None,
        sweep: Annotated[
            Path | None, typer.Option("--sweep", help="Sweep file: tune robustly over its variants.")
        ] = None,
        variants_from: Annotated[
            Path | None,
            typer.Option("--variants-from", help=r"TOML of \[\[variant]] tables of dotted overrides."),
        ] = None,
        scheduler: Annotated[str | None, typer.Option("--scheduler", help="Dask scheduler address.")] = None,
        workers: Annotated[int | None, typer.Option("--workers", help="Local Dask workers.")] = None,
        study: Annotated[
            Path | None, typer.Option("--study", help="Study folder (resumed if it exists).")
        ] = None,
        seed: Annotated[int, typer.Option("--seed", help="TPE seed.")] = 0,
        batch: Annotated[int, typer.Option("--batch", help="Trials evaluated per round.")] = 4,
        force: Annotated[
            bool,
            typer.Option("--force", help="Replace an existing --study folder that platoonlab did not write."),
        ] = False,
    ) -> None:
        r"""Tune a controller's gains with Optuna (TPE); resumable SQLite study.

        Minimises w_tracking·mean(rms_x, rms_y) + w_gap·rms_gap + w_effort·effort and writes
        DIR/best.toml (\[controllers.NAME], ready to paste), study.db, objective.png.
        Exit code 3 when any trial diverged (scored with the divergence penalty).
        """
        from platoonlab.analysis import ablation, variants
        from platoonlab.analysis import tune as tuning
        from platoonlab.analysis.executor import make_executor
        from platoonlab.cli.common import out_dir
        from platoonlab.scenario.compile import compile_scenario
        from platoonlab.scenario.load import load_scenario

        scen, base = load_scenario(scenario)
        world = compile_scenario(scen, base)
        name = controller or ablation.default_controller(world)
        w = variants.parse_weights(weights)
        if sweep is not None and variants_from is not None:
            raise ScenarioError("--sweep, --variants-from: give one of them, not both")
        var_list = None
        if sweep is not None:
            var_list = [ov for _, ov in variants.sweep_variants(sweep)]
        elif variants_from is not None:
            var_list = [ov for _, ov in variants.load_variants(variants_from)]
        folder = study or out_dir(None, f"tune-{scen.name}-{name}")
        with output_folder(folder, force=force, kind="tune"):
            executor = make_executor(scheduler, workers)
            try:
                with TrialProgress(f"tuning {name} on {scen.name}", trials) as bar:
                    res = tuning.tune(
                        scen.model_dump(mode="json"),
                        name,
                        trials,
                        folder=folder,
                        params=param,
                        weights=w,
                        variants=var_list,
                        executor=executor,
                        seed=seed,
                        batch=batch,
                        base_dir=base,
                        on_batch=bar.update,
                    )
            finally:
                executor.close()
        console.print(
            f"objective: best {res.best_value:.6g}, starting gains {res.start_value:.6g} "
            f"({res.n_trials} trials in the study, {res.new_trials} new)"
        )
        console.print(res.snippet, markup=False, soft_wrap=True)
        console.print(f"wrote {folder}/ (best.toml, study.db, objective.png, trials.csv)")
        exit_if_diverged(res.diverged_trials, res.n_trials, "trials")

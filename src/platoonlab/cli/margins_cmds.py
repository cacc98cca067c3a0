"""``platoonlab margins``: where each law breaks along each axis, why, and what widens it."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from platoonlab.cli.common import ForceOpt, console, out_dir, print_frame, status


def register(app: typer.Typer) -> None:
    """Add the ``margins`` command to ``app``.

    Parameters
    ----------
    app : typer.Typer
        The application the command is registered on (:data:`platoonlab.cli.app`).
    """

    @app.command("margins")
    def margins(
        scenario: Annotated[str, typer.Argument(help="A scenario TOML file or built-in name.")],
        axis: Annotated[
            list[str],
            typer.Option("--axis", help="PATH[:LO:HI], a scenario number by dotted path (repeatable)."),
        ],
        controller: Annotated[
            list[str] | None, typer.Option("--controller", "-c", help="Controller(s) (default: all).")
        ] = None,
        fixes: Annotated[bool, typer.Option(help="Also search the fix candidates of each ASMC.")] = True,
        accuracy: Annotated[
            float, typer.Option("--accuracy", help="Largest RMS position error (m) of a passing run.")
        ] = 0.5,
        resolution: Annotated[
            float, typer.Option("--resolution", help="Bracket width, a fraction of each searched range.")
        ] = 0.01,
        points: Annotated[int, typer.Option("--points", help="Points (worlds) per search round.")] = 8,
        replicas: Annotated[
            int, typer.Option("--replicas", help="Replicas per point, all must pass (docs/model.md §12.2).")
        ] = 1,
        map_axes: Annotated[
            str | None, typer.Option("--map", help="A 2-D map over two of the axes: PATH,PATH.")
        ] = None,
        map_points: Annotated[int, typer.Option("--map-points", help="Map points per axis.")] = 9,
        out: Annotated[Path | None, typer.Option("--out", help="Output folder.")] = None,
        force: ForceOpt = False,
    ) -> None:
        """Margins of each law along each axis: the last value at which a run completes and
        holds the accuracy, found by bisection on batches of worlds, with the mechanism at
        each edge and the fix candidates' margins (docs/model.md §13)."""
        from platoonlab.io import claim_output
        from platoonlab.margins.run import margins_study, prepare
        from platoonlab.margins.write import write_margins
        from platoonlab.scenario.load import load_scenario

        scen, base = load_scenario(scenario)
        target = out_dir(out, f"margins-{scen.name}")
        setup = prepare(
            scen,
            base,
            axis,
            controller,
            fixes=fixes,
            accuracy=accuracy,
            resolution=resolution,
            points=points,
            replicas=replicas,
            map_axes=map_axes,
            map_points=map_points,
        )
        with claim_output(target, force=force), status("searching the margins…") as say:
            plan = margins_study(setup, progress=say)
            folder = write_margins(
                target, plan.study, plan.diagnoses, plan.meta, plan.map_labels, force=force
            )
        table = plan.study.table()
        show = table[
            [
                "controller",
                "variant",
                "axis",
                "direction",
                "nominal",
                "margin",
                "first_failure",
                "status",
                "nominal_worst_rms_pos",
            ]
        ]
        print_frame(
            show.rename(columns={"nominal_worst_rms_pos": "nominal_rms_m"}),
            f"Margins on {plan.meta['scenario']} (accuracy {accuracy:g} m, bracket "
            f"{100 * resolution:g} % of each range)",
        )
        for line in plan.answer:
            console.print(line, markup=False, soft_wrap=True)
        console.print(f"wrote {folder}/ (margins.csv, margins.json, report.html, figures/)")

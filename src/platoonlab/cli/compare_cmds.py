"""``compare-engines``: one scenario on two or three engines side by side (sim-to-sim report).

The engines are the embedded one (the paper's model) and the contact engines MuJoCo and
DART (docs/model.md §10.5, §10.6); by default every installed contact engine runs beside
the embedded one, and one whose extra is missing is left out with a note.
"""

from __future__ import annotations

import json
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from platoonlab.cli.common import (
    ControllersOpt,
    DpiOpt,
    EnsembleOpt,
    FigureFormat,
    FigureFormatOpt,
    ForceOpt,
    OutOpt,
    console,
    exit_if_diverged,
    load_world,
    out_dir,
    print_frame,
    status,
)
from platoonlab.cli.engine_choice import EnginesOpt, choose_engines
from platoonlab.errors import PlatoonlabNote
from platoonlab.io import atomic_dir

if TYPE_CHECKING:
    from platoonlab.scenario.compile import CompiledScenario


def _json_safe(obj: Any) -> Any:
    """NaN (e.g. no sample near a bump) becomes JSON null."""
    import numpy as np

    if isinstance(obj, dict):
        return {k: _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_json_safe(v) for v in obj]
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    return obj


def _notes(world: CompiledScenario, engines: list[str], skipped: list[str], warned: list[str]) -> list[str]:
    """The report's notes: what each engine is, isotropic friction, skipped engines, warnings."""
    from platoonlab.engine.mjcf import lateral_mu_mismatch
    from platoonlab.metrics.engines import CONTACT_ENGINES, engine_words
    from platoonlab.scenario.contact import embedded_note

    touching = [e for e in engines if e in CONTACT_ENGINES]
    mism = lateral_mu_mismatch(world)
    lateral = "lateral friction equals the tile's μ" + (
        f"; it differs from arena.lateral_mu = {world.scenario.arena.lateral_mu:g} on: {', '.join(mism)}."
        if mism
        else "."
    )
    contact = embedded_note(world.scenario.contact) if "embedded" in engines else None
    return [
        f"Scenario {world.scenario.name}; the embedded engine is the paper's model (docs/model.md),"
        f" {engine_words(touching, ' and ')} add contact physics (docs/model.md §10.5, §10.6).",
        *([contact] if contact else []),
        f"{engine_words(touching, ' and ')} contact friction is isotropic: {lateral}",
        *skipped,
        "A diverged run is reported over the samples before its divergence.",
        *warned,
        f"Near a bump: within arena.bump_window = {world.scenario.arena.bump_window:g} m of a bump's axis,"
        " as in every other report.",
    ]


def compare_engines(
    spec: str,
    controllers: list[str] | None,
    out: Path,
    *,
    figure_format: str = "png",
    dpi: float | None = None,
    ensemble: int | None = None,
    engines: str | Sequence[str] | None = None,
) -> dict[str, Any]:
    """Run a scenario on two or three engines and write the sim-to-sim report to ``out``.

    Prints each engine's verdict, Tables I and II (and their ensemble means with
    intervals when an ensemble has replicas) and the contact table, then writes,
    replacing ``out`` atomically: ``compare.json``, the tables as CSV, ``contact.csv``,
    ``runs.csv``, ``claims_<engine>.csv``, ``timeseries.parquet``, ``figures/`` and
    ``report.html``.

    Parameters
    ----------
    spec : str
        A scenario TOML file or built-in name.
    controllers : list of str or None
        Controllers to run; None or empty: the scenario's own.
    out : Path
        Output folder.
    figure_format : {"png", "svg", "pdf"}
        File format of the figures.
    dpi : float, optional
        Raster resolution (dots per inch); None: :data:`platoonlab.report.figstyle.DPI`.
    ensemble : int, optional
        Replicas per engine and controller (docs/model.md §12.2); None: the scenario's
        ``[ensemble]`` size, 1 without one.
    engines : str, sequence of str or None
        ``--engines`` (:func:`platoonlab.cli.engine_choice.choose_engines`); None:
        embedded and every installed contact engine, a missing one named in a note.

    Returns
    -------
    dict
        The content of ``compare.json``: ``scenario``, ``status`` (``"completed"`` or
        ``"diverged"``), ``engines`` (in column order), ``controllers``, ``runs`` (one row
        per engine and controller, as ``info`` of :func:`run_engines`), ``metrics``
        (``"<engine>/<controller>"`` -> :func:`platoonlab.metrics.summarize`), ``answers``
        (engine -> its ``ensemble``, ``claims`` and ``sensitivity``), ``contact`` (one row
        per contact engine, controller and robot) and ``notes``.
    """
    import pandas as pd

    from platoonlab.cli.engine_runs import engine_answers, ensemble_tables, run_engines
    from platoonlab.cli.verdict_print import print_verdict
    from platoonlab.metrics.engines import CONTACT_ENGINES, ENGINE_LABELS, build_comparison, engine_words
    from platoonlab.report.compare import write_comparison_page
    from platoonlab.report.compare_figures import write_comparison_figures
    from platoonlab.report.figstyle import DPI, check_format
    from platoonlab.report.verdict import claims_frame, verdict_section

    dpi = DPI if dpi is None else dpi
    check_format(figure_format, dpi)
    engines, skipped = choose_engines(engines)
    for line in skipped:
        warnings.warn(line, PlatoonlabNote, stacklevel=2)
    world = load_world(spec)
    names = list(controllers) if controllers else list(world.scenario.controllers)
    for n in names:
        world.controller(n)  # validates the names before running anything
    words = engine_words(engines)
    with status(f"running {world.scenario.name} on {engine_words(engines, ', ')}…") as update:
        results, info = run_engines(world, names, engines, update)
        cmp = build_comparison(world, names, results, info)
        answers = engine_answers(world, names, results, info, ensemble, update)
    tables, contact, flags = cmp["tables"], cmp["contact"], cmp["flags"]
    claims = {eng: claims_frame(st.claims) for eng, st in answers.items()}
    for eng, st in answers.items():
        print_verdict(claims[eng], st.as_dict(), f" on {eng}")
    for line in cmp["warnings"]:
        console.print(line, style="yellow", markup=False, soft_wrap=True, highlight=False)
    marked = {col: f"{col} [{flag}]" for col, flag in flags.items()}
    print_frame(
        tables["table1_tracking"].rename(columns=marked), f"Table I — RMS tracking error (m), {words}"
    )
    print_frame(
        tables["table2_gap"].rename(columns=marked), f"Table II — RMS gap error along the path (m), {words}"
    )
    spread = ensemble_tables(answers, list(tables))
    for key, df in spread.items():
        print_frame(
            df,
            f"{'Table I' if key == 'table1_tracking' else 'Table II'} over the ensemble,"
            " mean ± half-width (m)",
        )
    short = {
        "controller": "ctrl",
        "lateral_slip_rms": "lat rms",
        "lateral_slip_max": "lat max",
        "wheel_slip_rms": "wheel rms",
        "wheel_slip_max": "wheel max",
        "pitch_max_deg": "pitch max",
        "bump_speed_transient": "bump |v-v_c|",
        "bump_lift_max": "bump lift",
        "lost_at_s": "lost at",
        "flipped_at_s": "flipped at",
    }
    touching = engine_words([e for e in engines if e in CONTACT_ENGINES], " and ")
    print_frame(
        contact.rename(columns=short),
        f"{touching} contact physics: slip (m/s), pitch (deg), bump"
        " transient |v − v_c| (m/s), bump lift (m), times (s)",
    )
    info_rows = [
        dict(engine=e, controller=c, **v, status=cmp["status"][(e, c)]) for (e, c), v in info.items()
    ]
    notes = _notes(world, engines, skipped, cmp["warnings"])
    report = {
        "scenario": world.scenario.name,
        "status": "diverged" if any(r["diverged"] for r in info_rows) else "completed",
        "engines": engines,
        "controllers": names,
        "runs": info_rows,
        "metrics": {f"{e}/{c}": m for (e, c), m in cmp["metrics"].items()},
        "answers": {eng: st.as_dict() for eng, st in answers.items()},
        "contact": contact.to_dict("records"),
        "notes": notes,
    }
    runs = cmp["runs"].drop(columns=["diverged_at_s"])
    runs["diverged"] = runs["diverged"].map(lambda d: d or "no")
    with status("writing the report…"), atomic_dir(out) as tmp:
        (tmp / "compare.json").write_text(json.dumps(_json_safe(report), indent=2, allow_nan=False))
        for name, df in tables.items():
            df.to_csv(tmp / f"{name}.csv", index=False)
        contact.to_csv(tmp / "contact.csv", index=False)
        for eng, st in answers.items():
            claims[eng].to_csv(tmp / f"claims_{eng}.csv", index=False)
            if st.config.size > 1:
                st.values_table().to_csv(tmp / f"ensemble_values_{eng}.csv", index=False)
        # The series of every run, a diverged one up to its divergence.
        pd.concat(
            [r.to_frame().assign(engine=e) for (e, _), r in results.items()], ignore_index=True
        ).to_parquet(tmp / "timeseries.parquet", index=False)
        pd.DataFrame(info_rows).to_csv(tmp / "runs.csv", index=False)
        figs = write_comparison_figures(world, results, names, tmp / "figures", fmt=figure_format, dpi=dpi)
        title = ("DIVERGED — " if report["status"] == "diverged" else "") + f"{world.scenario.name}: {words}"
        write_comparison_page(
            tmp / "report.html",
            title,
            tables,
            contact,
            runs,
            figs,
            notes,
            {
                "scenario": world.scenario.name,
                "engines": engine_words(engines, ", "),
                "controllers": ", ".join(names),
            },
            flags=flags,
            stopped=cmp["stopped"],
            headline=cmp["headline"],
            lead=[
                verdict_section(st.as_dict(), claims[eng], f"Verdict on {ENGINE_LABELS.get(eng, eng)}")
                for eng, st in answers.items()
            ],
            spread=spread,
        )
    console.print(f"wrote {out}/ (compare.json, tables CSV, figures, report.html)")
    return report


def register(app: typer.Typer) -> None:
    """Add ``compare-engines`` to ``app``.

    Parameters
    ----------
    app : typer.Typer
        The application the command is registered on (:data:`platoonlab.cli.app`).
    """

    @app.command("compare-engines")
    def compare_cmd(
        scenario: Annotated[str, typer.Argument(help="A scenario TOML file or built-in name.")],
        controller: ControllersOpt = None,
        out: OutOpt = None,
        force: ForceOpt = False,
        figure_format: FigureFormatOpt = FigureFormat.png,
        dpi: DpiOpt = None,
        ensemble: EnsembleOpt = None,
        engines: EnginesOpt = None,
    ) -> None:
        """Run a scenario on the embedded, MuJoCo and DART engines and write a sim-to-sim report.

        Exit code 3 when any run diverged (the report is written either way).
        """
        from platoonlab.io import claim_output

        choose_engines(engines)  # bad --engines: one line, before any folder is made
        name = Path(scenario).stem if scenario.endswith(".toml") else Path(scenario).name
        target = out_dir(out, f"{name}-compare")
        with claim_output(target, force=force):
            report = compare_engines(
                scenario,
                controller,
                target,
                figure_format=figure_format,
                dpi=dpi,
                ensemble=ensemble,
                engines=engines,
            )
        runs = report["runs"]
        exit_if_diverged(sum(1 for r in runs if r["diverged"]), len(runs))

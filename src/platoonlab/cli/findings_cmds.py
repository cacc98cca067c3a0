"""The ``findings`` command: rerun what the README quotes, write docs/findings.{json,md}."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import typer

from platoonlab.cli.common import console, status
from platoonlab.errors import ScenarioError

#: Where a quick run writes unless ``--out`` says otherwise (never over the real findings).
QUICK_OUT = Path("results/findings-quick")


def findings(out: Path | None, quick: bool, readme: Path | None, render_only: bool) -> None:
    """Run (or only render) the findings and rewrite the README's generated blocks.

    Parameters
    ----------
    out : pathlib.Path or None
        Folder of ``findings.json`` and ``findings.md``; None: ``docs``, or
        ``results/findings-quick`` with ``quick``.
    quick : bool
        Cut every run to 6 s and the ensemble to 4 replicas (a smoke test).
    readme : pathlib.Path or None
        A README whose ``<!-- findings:NAME -->`` blocks are rewritten from the findings.
    render_only : bool
        Do not rerun anything: render ``OUT/findings.json`` again.
    """
    from platoonlab.findings import collect, read_findings, update_readme, write_findings
    from platoonlab.findings.collect import JSON_NAME

    if quick and render_only:
        raise ScenarioError("--quick, --render-only: give one of them, not both")
    if readme is not None and not readme.is_file():
        raise ScenarioError(f"--readme: {str(readme)!r} is not a file")
    out = out if out is not None else (QUICK_OUT if quick else Path("docs"))
    t0 = time.perf_counter()
    if render_only:
        doc = read_findings(out / JSON_NAME)
    else:
        if quick and readme is not None:
            raise ScenarioError(
                "--readme: a --quick run's numbers are not the findings; rerun without --quick"
            )
        with status("findings: rerunning every experiment the README quotes…") as update:
            doc = collect(quick=quick, say=update)
    if readme is not None and doc.get("quick"):
        raise ScenarioError(f"--readme: {out / JSON_NAME} holds a --quick run's numbers, not the findings")
    js, md = write_findings(doc, out)
    took = f"in {time.perf_counter() - t0:.1f} s" if not render_only else "from the stored numbers"
    console.print(f"wrote {js} and {md} {took}")
    if readme is not None:
        text, names = update_readme(readme.read_text(encoding="utf-8"), doc)
        readme.write_text(text, encoding="utf-8")
        console.print(f"rewrote {len(names)} generated blocks of {readme} ({', '.join(names)})")


def register(app: typer.Typer) -> None:
    """Add ``findings`` to ``app``.

    Parameters
    ----------
    app : typer.Typer
        The application the command is registered on (:data:`platoonlab.cli.app`).
    """

    @app.command("findings")
    def findings_cmd(
        out: Annotated[
            Path | None,
            typer.Option(
                "--out",
                help="Folder of findings.json and findings.md (default: docs; "
                "results/findings-quick with --quick).",
            ),
        ] = None,
        quick: Annotated[
            bool, typer.Option("--quick", help="Smoke test: 6 s runs, 4 replicas (not the findings).")
        ] = False,
        readme: Annotated[
            Path | None,
            typer.Option("--readme", help="Rewrite this README's <!-- findings:NAME --> blocks."),
        ] = None,
        render_only: Annotated[
            bool, typer.Option("--render-only", help="Rerun nothing: render OUT/findings.json again.")
        ] = False,
    ) -> None:
        """Rerun every experiment the README quotes; write OUT/findings.json and findings.md.

        Each number keeps the command it came from; --readme rewrites the README's
        generated blocks from the same file. About 2-3 minutes on two cores.
        """
        findings(out, quick, readme, render_only)

"""The answer first on the terminal: the claims' verdicts and what they rest on (docs/model.md §12)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from rich import box
from rich.table import Table

from platoonlab.cli.common import console

if TYPE_CHECKING:
    import pandas as pd


def print_verdict(claims: pd.DataFrame, metrics: dict[str, Any], heading: str = "") -> None:
    """Print the claims table, then the ensemble, divergence and sensitivity lines.

    Parameters
    ----------
    claims : pandas.DataFrame
        :func:`platoonlab.report.verdict.claims_frame` (empty: no table).
    metrics : dict
        What :func:`platoonlab.report.verdict.answer_lines` reads (``ensemble``,
        ``sensitivity``).
    heading : str
        Words after the title (the engine, on a comparison).
    """
    from platoonlab.report.verdict import answer_lines

    if len(claims):
        t = Table(
            title=f"The paper's claims{heading}, proposed vs standard ASMC (prop − std < 0: proposed "
            "better; claims*.csv has their words and units)",
            title_justify="left",
            box=box.SIMPLE_HEAD,
            padding=(0, 1),
        )
        for col in ("claim", "window", "verdict", "n", "std", "prop", "prop − std"):
            left = col in ("claim", "window", "verdict")
            t.add_column(col, justify="left" if left else "right", no_wrap=True)
        for _, r in claims.iterrows():
            hw = (r["difference high"] - r["difference low"]) / 2
            diff = f"{r['difference mean']:.3g}" + (f" ±{hw:.2g}" if hw == hw else "")
            t.add_row(
                r["key"],
                r["window"],
                r["verdict"].replace(" (single run, no CI)", "*"),
                str(r["n"]),
                f"{r['standard mean']:.3g}",
                f"{r['proposed mean']:.3g}",
                diff,
            )
        console.print(t)
        if (claims["n"] == 1).any():
            console.print("[dim]* a single run: no confidence interval (--ensemble N gives one)[/]")
    for line in answer_lines(metrics):
        loud = "SENSITIVE" in line or line.startswith("FRAGILE")
        console.print(f"[yellow]{line}[/]" if loud else f"[dim]{line}[/]", soft_wrap=True)

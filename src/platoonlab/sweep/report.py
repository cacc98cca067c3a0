"""``platoonlab sweep-report``: statistics per controller, robustness maps, distributions.

Figures use matplotlib's object API (:class:`matplotlib.figure.Figure`), never pyplot's
global state; the HTML report embeds them as base64 PNGs.
"""

from __future__ import annotations

import io
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.colors import TwoSlopeNorm
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from platoonlab.errors import ScenarioError
from platoonlab.io import atomic_write_bytes
from platoonlab.report.figstyle import DPI, check_format, styled
from platoonlab.report.page import Section, figure_block, table_block, write_page
from platoonlab.sweep.store import load_results, read_spec

#: Metrics summarised per controller: column -> label.
METRICS = {
    "mean_rms_pos": "mean RMS tracking error (m)",
    "mean_rms_x": "mean RMS x error (m)",
    "mean_rms_y": "mean RMS y error (m)",
    "mean_rms_gap": "mean RMS gap error (m)",
    "max_max_gap": "max gap error (m)",
}
MAP_METRICS = ("mean_rms_gap", "mean_rms_pos")


@dataclass
class SweepReport:
    """What :func:`write_report` produced.

    Attributes
    ----------
    summary : pandas.DataFrame
        :func:`summary_table` of the sweep (also ``sweep_summary.csv``).
    status : pandas.DataFrame
        :func:`status_table` of the sweep (also ``sweep_status.csv``).
    figures : dict of str to Path
        Figure key (``map_<metric>``, ``distributions``) -> the file written.
    html : Path or None
        The HTML report (``sweep_report.html``).
    axes : (str, str) or None
        The factors (x, y) of the robustness maps; ``None`` when there are none.
    """

    summary: pd.DataFrame
    status: pd.DataFrame
    figures: dict[str, Path] = field(default_factory=dict)
    html: Path | None = None
    axes: tuple[str, str] | None = None


def factor_columns(results: Path, df: pd.DataFrame) -> list[str]:
    """The sweep's factor columns (from ``sweep.json``, else inferred).

    Without ``sweep.json``, a factor column is one with a dot in its name that is not a
    metric column (``robot…``, ``zone.…``, ``bump.…``) nor a fixed column.

    Parameters
    ----------
    results : Path
        The sweep's results folder.
    df : pandas.DataFrame
        The sweep's results, one row per run (:func:`platoonlab.sweep.store.load_results`).
    """
    spec = read_spec(results)
    if spec is not None:
        return [f for f in spec["factors"] if f in df.columns]
    fixed = {"run_hash", "variant", "controller", "engine", "status", "message"}
    return [c for c in df.columns if c not in fixed and "." in c and not c.startswith(("zone.", "bump."))
            and not c.split(".")[0].startswith("robot")]  # fmt: skip


def _describe(row: pd.Series, factors: list[str]) -> str:
    return ", ".join(f"{f} = {row[f]:.4g}" if isinstance(row[f], float) else f"{f} = {row[f]}"
                     for f in factors)  # fmt: skip


def summary_table(df: pd.DataFrame, factors: list[str]) -> pd.DataFrame:
    """Per controller and metric: runs, mean, std, min, max and the worst case's factors.

    Statistics are over the runs with status ``ok``; std is the sample standard
    deviation (ddof = 1); the worst case is the run with the largest value. Metrics are
    those of :data:`METRICS` (m) that the results hold.

    Parameters
    ----------
    df : pandas.DataFrame
        The sweep's results, one row per run (:func:`platoonlab.sweep.store.load_results`).
    factors : list of str
        The factor columns named in the worst case (:func:`factor_columns`).

    Returns
    -------
    pandas.DataFrame
        One row per (controller, metric): ``controller``, ``metric``, ``label``,
        ``runs_ok``, ``runs_failed``, ``mean``, ``std``, ``min``, ``max``, ``worst_case``.
    """
    rows = []
    for ctrl, sub in df.groupby("controller", sort=False):
        ok = sub[sub["status"] == "ok"]
        for col, label in METRICS.items():
            if col not in ok.columns or ok[col].isna().all():
                continue
            vals = ok[col]
            worst = ok.loc[vals.idxmax()]
            rows.append({"controller": ctrl, "metric": col, "label": label, "runs_ok": len(ok),
                         "runs_failed": len(sub) - len(ok), "mean": vals.mean(), "std": vals.std(ddof=1),
                         "min": vals.min(), "max": vals.max(),
                         "worst_case": _describe(worst, factors)})  # fmt: skip
    return pd.DataFrame(rows)


def status_table(df: pd.DataFrame) -> pd.DataFrame:
    """Run counts per controller and status.

    Parameters
    ----------
    df : pandas.DataFrame
        The sweep's results, one row per run (:func:`platoonlab.sweep.store.load_results`).

    Returns
    -------
    pandas.DataFrame
        Index ``controller``, one column per status (``ok``, ``diverged``, ``error``)
        that occurs, 0 where none.
    """
    return df.pivot_table(index="controller", columns="status", values="run_hash", aggfunc="count",
                          fill_value=0, sort=False)  # fmt: skip


def map_axes(df: pd.DataFrame, factors: list[str], x: str | None, y: str | None) -> tuple[str, str] | None:
    """The two factors of the robustness maps: the given ones or the first two numeric ones.

    A factor fills a missing axis only if it is numeric and takes at least two values.

    Parameters
    ----------
    df : pandas.DataFrame
        The sweep's results, one row per run (:func:`platoonlab.sweep.store.load_results`).
    factors : list of str
        The sweep's factor columns, in order.
    x, y : str or None
        Factors asked for on the horizontal and vertical axis (``--x``, ``--y``);
        ``None``: chosen as above.

    Returns
    -------
    (str, str) or None
        The (x, y) factors, or ``None`` when fewer than two are available.

    Raises
    ------
    ScenarioError
        When ``x`` or ``y`` is not a factor of the sweep.
    """
    numeric = [f for f in factors if pd.api.types.is_numeric_dtype(df[f]) and df[f].nunique() > 1]
    for given, name in ((x, "--x"), (y, "--y")):
        if given is not None and given not in factors:
            raise ScenarioError(
                f"{name}: {given!r} is not a factor of this sweep; factors: {', '.join(factors)}"
            )
    chosen = [a for a in (x, y) if a is not None]
    chosen += [f for f in numeric if f not in chosen][: 2 - len(chosen)]
    return (chosen[0], chosen[1]) if len(chosen) == 2 else None


@styled
def robustness_map(df: pd.DataFrame, x: str, y: str, metric: str) -> Figure:
    """Heatmaps of ``metric`` over ``x`` × ``y`` (mean over the other factors), one panel per
    controller and one per ratio to the first controller; blank cells have no finished run.

    Only runs with status ``ok`` enter the means; a ratio panel is coloured on a
    diverging scale centred on 1 (below 1: better than the first controller).

    Parameters
    ----------
    df : pandas.DataFrame
        The sweep's results, one row per run (:func:`platoonlab.sweep.store.load_results`).
    x, y : str
        Factor columns of the horizontal and vertical axis (see :func:`map_axes`).
    metric : str
        The metric column shown (e.g. ``mean_rms_gap``, in m).
    """
    ctrls = list(dict.fromkeys(df["controller"]))
    ok = df[df["status"] == "ok"]
    xs, ys = sorted(df[x].unique()), sorted(df[y].unique())
    grids = {
        c: ok[ok["controller"] == c].pivot_table(index=y, columns=x, values=metric, aggfunc="mean")
        .reindex(index=ys, columns=xs).to_numpy(float)
        for c in ctrls
    }  # fmt: skip
    panels = [(c, grids[c], "viridis", None) for c in ctrls]
    for c in ctrls[1:]:
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = grids[c] / grids[ctrls[0]]
        fin = ratio[np.isfinite(ratio)]
        lo, hi = (min(fin.min(), 0.99), max(fin.max(), 1.01)) if fin.size else (0.5, 2.0)
        panels.append((f"{c} / {ctrls[0]}", ratio, "RdBu_r", TwoSlopeNorm(1.0, lo, hi)))
    fig = Figure(figsize=(4.2 * len(panels), 3.6), layout="constrained")
    axs = fig.subplots(1, len(panels), squeeze=False)[0]
    for ax, (title, grid, cmap, norm) in zip(axs, panels, strict=True):
        im = ax.imshow(np.ma.masked_invalid(grid), origin="lower", aspect="auto", cmap=cmap, norm=norm)
        ax.set_xticks(range(len(xs)), [f"{v:.3g}" for v in xs])
        ax.set_yticks(range(len(ys)), [f"{v:.3g}" for v in ys])
        ax.set_xlabel(x)
        ax.set_ylabel(y)
        ax.set_title(title)
        if len(xs) * len(ys) <= 100:
            for (i, j), v in np.ndenumerate(grid):
                if np.isfinite(v):
                    ax.text(j, i, f"{v:.2g}", ha="center", va="center", fontsize=7, color="k",
                            bbox={"boxstyle": "round,pad=0.1", "fc": "w", "alpha": 0.5, "lw": 0})  # fmt: skip
        fig.colorbar(im, ax=ax, shrink=0.85)
    fig.suptitle(f"{METRICS.get(metric, metric)} over {x} × {y}"
                 " (mean over the other factors; blank: no finished run)")  # fmt: skip
    return fig


@styled
def distributions(df: pd.DataFrame, metrics: tuple[str, ...] = ("mean_rms_pos", "mean_rms_gap")) -> Figure:
    """Histogram and box plot of RMS errors per controller (finished runs only).

    Parameters
    ----------
    df : pandas.DataFrame
        The sweep's results, one row per run (:func:`platoonlab.sweep.store.load_results`).
    metrics : tuple of str
        Metric columns, one row of panels each (default: the mean RMS tracking and gap
        errors, m).
    """
    ok = df[df["status"] == "ok"]
    ctrls = list(dict.fromkeys(df["controller"]))
    fig = Figure(figsize=(10, 3.4 * len(metrics)), layout="constrained")
    axs = fig.subplots(len(metrics), 2, squeeze=False)
    for row, m in zip(axs, metrics, strict=True):
        data = [ok.loc[ok["controller"] == c, m].dropna().to_numpy() for c in ctrls]
        for c, d in zip(ctrls, data, strict=True):
            if d.size:
                row[0].hist(d, bins=min(30, max(5, d.size // 3)), alpha=0.55, label=c)
        row[0].set_xlabel(METRICS.get(m, m))
        row[0].set_ylabel("runs")
        row[0].yaxis.set_major_locator(MaxNLocator(integer=True))
        row[0].legend()
        row[1].boxplot([d if d.size else [np.nan] for d in data], tick_labels=ctrls)
        row[1].set_ylabel(METRICS.get(m, m))
    return fig


def _png(fig: Figure, dpi: float, fmt: str = "png") -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=dpi)
    return buf.getvalue()


def _page(target: Path, title: str, summary: pd.DataFrame, status: pd.DataFrame,
          images: dict[str, tuple[bytes, str]], notes: list[str], meta: dict[str, str]) -> None:  # fmt: skip
    """The sweep page on the shared report look."""
    summary = summary.drop(columns="metric")
    tsec = Section("Tables", tables=[
        table_block(summary, "Summary per controller and metric", fmt=lambda v: f"{v:.4g}",
                    labels={"mean": "mean (m)", "std": "std (m)", "min": "min (m)", "max": "max (m)"},
                    note="Statistics over the finished runs; worst case: the factors of the largest value."),
        table_block(status, "Runs by status", labels={c: f"{c} (runs)" for c in status.columns[1:]}),
    ])  # fmt: skip
    fsec = Section("Figures", figures=[figure_block(name[:1].upper() + name[1:], cap, data, ".png")
                                       for name, (data, cap) in images.items()])  # fmt: skip
    write_page(target, title, [tsec, fsec, Section("Notes", items=notes)], meta=meta)


def write_report(results: str | Path, out: str | Path | None = None, *, x: str | None = None,
                 y: str | None = None, figure_format: str = "png",
                 dpi: float = DPI) -> SweepReport:  # fmt: skip
    """Write ``sweep_summary.csv``, ``sweep_status.csv``, figures and ``sweep_report.html``.

    ``figure_format`` (png, svg or pdf) and ``dpi`` apply to the figure files; the page
    embeds PNG.

    Parameters
    ----------
    results : str or Path
        The sweep's results folder (as written by :func:`platoonlab.sweep.run_sweep`).
    out : str or Path, optional
        Folder for the report files; ``None``: ``results``.
    x, y : str, optional
        Factors of the robustness maps' axes (see :func:`map_axes`).
    figure_format : {"png", "svg", "pdf"}
        File format of the figure files.
    dpi : float
        Resolution of the figure files (20 to 1200 dots per inch).

    Raises
    ------
    ValueError
        For a figure format or dpi not accepted.
    ScenarioError
        When ``results`` holds no readable results, or ``x`` / ``y`` is not a factor.
    """
    check_format(figure_format, dpi)
    results = Path(results)
    out = Path(out) if out is not None else results
    df = load_results(results)
    factors = factor_columns(results, df)
    rep = SweepReport(summary_table(df, factors), status_table(df))
    atomic_write_bytes(out / "sweep_summary.csv", rep.summary.to_csv(index=False).encode())
    atomic_write_bytes(out / "sweep_status.csv", rep.status.to_csv().encode())
    images: dict[str, tuple[bytes, str]] = {}
    notes = [f"{len(df)} runs; factors: {', '.join(factors) or 'none'}."]
    rep.axes = map_axes(df, factors, x, y)
    figs: dict[str, Figure] = {}
    if rep.axes is not None:
        for m in MAP_METRICS:
            figs[f"map_{m}"] = robustness_map(df, *rep.axes, m)
            images[f"robustness map: {METRICS[m]}"] = (b"", (
                f"{METRICS[m]} over {rep.axes[0]} × {rep.axes[1]}, mean over the other factors, one panel per"
                " controller and one per ratio to the first; blank cells: no finished run."))  # fmt: skip
    else:
        notes.append("No robustness maps: they need two numeric factors with at least two values each.")
    figs["distributions"] = distributions(df)
    images["distributions of RMS errors"] = (b"", "Histogram (left) and box plot (right) of the RMS errors"
                                             " per controller, finished runs only.")  # fmt: skip
    for (name, (_, cap)), (key, fig) in zip(list(images.items()), figs.items(), strict=True):
        path = out / f"{key}.{figure_format}"
        atomic_write_bytes(path, _png(fig, dpi, figure_format))
        rep.figures[key] = path
        images[name] = (_png(fig, dpi) if figure_format != "png" else path.read_bytes(), cap)
    spec_name = (read_spec(results) or {}).get("spec", {}).get("name", results.name)
    rep.html = out / "sweep_report.html"
    status = rep.status.reset_index()
    status.columns.name = None
    _page(rep.html, f"Sweep report: {spec_name}", rep.summary, status, images, notes,
          {"sweep": spec_name, "runs": str(len(df)), "factors": ", ".join(factors) or "none"})  # fmt: skip
    return rep

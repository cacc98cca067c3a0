"""A self-contained HTML report: tables, embedded figures, scenario and notes.

The page has no external resources: figures are base64 data URIs, the CSS is inline
and there is no JavaScript, so it can be mailed or archived as one file.
"""

from __future__ import annotations

import base64
import datetime as _dt
import json
from html import escape
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from platoonlab.io import atomic_write_bytes

#: Marker of the columns that hold the paper's published numbers, not ours.
PAPER_MARK = "paper (Gazebo)"

_MIME = {".png": "image/png", ".jpg": "image/jpeg", ".jpeg": "image/jpeg",
         ".svg": "image/svg+xml"}  # fmt: skip

_CAPTIONS = {
    "arena": "The arena: friction zones shaded by Coulomb μ, speed-bump footprints and the path.",
    "trajectory": "Trajectory tracking of {robot}: reference and actual path per controller.",
    "tracking_error": (
        "Position tracking error of {robot} (x_ref − x, y_ref − y); shaded: time in zones"
        " whose μ differs from the default surface, hatched: near a speed bump."
    ),
    "gap_error": (
        "Gap error per pair (desired − actual gap), along the path (solid) and in a"
        " straight line (dotted)."
    ),
    "adaptive_gains": "Adaptive switching gains of the leader, per controller.",
    "wheel_torques": "Right and left wheel torques of the leader, per controller.",
    "zone_rms": "RMS tracking error per friction zone and near each bump (robots pooled).",
}

_CSS = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1100px;
       color: #222; line-height: 1.4; padding: 0 1em; }
h1 { margin-bottom: 0.2em; }
.meta { color: #555; margin-top: 0; }
table.tbl { border-collapse: collapse; margin: 0.5em 0 1.5em; font-size: 0.9em; }
table.tbl th, table.tbl td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: right; }
table.tbl th { background: #f2f2f2; }
table.tbl td:first-child, table.tbl th:first-child { text-align: left; }
figure { margin: 1.5em 0; }
figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { color: #444; font-size: 0.9em; }
pre { background: #f7f7f7; padding: 0.8em; overflow-x: auto; font-size: 0.85em; }
details { margin: 1em 0; }
.note { color: #555; font-size: 0.9em; }
"""


def caption_for(key: str) -> str:
    """Caption of a figure key of :func:`platoonlab.report.plots.write_figures`."""
    if key in _CAPTIONS:
        return _CAPTIONS[key]
    for prefix in ("tracking_error", "trajectory"):
        if key.startswith(prefix + "_"):
            return _CAPTIONS[prefix].format(robot=key[len(prefix) + 1 :])
    return key.replace("_", " ")


def mark_paper_columns(df: pd.DataFrame) -> pd.DataFrame:
    """Rename ``paper <controller>`` columns to ``<controller> — paper (Gazebo)``."""
    names = {c: f"{str(c)[len('paper '):]} — {PAPER_MARK}" for c in df.columns
             if str(c).startswith("paper ")}  # fmt: skip
    return df.rename(columns=names)


def table_html(df: pd.DataFrame) -> str:
    """One table as HTML, floats to 4 decimals, missing values as a dash."""
    return mark_paper_columns(df).to_html(
        index=False, float_format=lambda v: f"{v:.4f}", na_rep="—", border=0,
        classes="tbl", escape=True,
    )  # fmt: skip


def data_uri(path: Path) -> str:
    """The file as a base64 ``data:`` URI (PNG, JPEG or SVG)."""
    path = Path(path)
    mime = _MIME.get(path.suffix.lower())
    if mime is None:
        raise ValueError(f"figure {str(path)!r}: unsupported image type {path.suffix!r}")
    return f"data:{mime};base64,{base64.b64encode(path.read_bytes()).decode('ascii')}"


def _header(title: str, metrics: dict[str, Any]) -> str:
    ctrls = ", ".join(metrics.get("controllers", {}))
    date = _dt.datetime.now().astimezone().isoformat(timespec="seconds")
    items = [("scenario", metrics.get("scenario", "?")), ("engine", metrics.get("engine", "?")),
             ("controllers", ctrls or "?"), ("generated", date)]  # fmt: skip
    meta = " · ".join(f"{escape(k)}: <b>{escape(str(v))}</b>" for k, v in items)
    return f"<h1>{escape(title)}</h1>\n<p class=\"meta\">{meta}</p>"


def _tables(tables: dict[str, pd.DataFrame]) -> str:
    if not tables:
        return ""
    parts = ["<h2>Tables</h2>",
             f"<p class=\"note\">Columns marked “{escape(PAPER_MARK)}” are the paper's published"
             " numbers, for comparison; all other numbers come from this run.</p>"]  # fmt: skip
    for name, df in tables.items():
        parts.append(f"<h3>{escape(name)}</h3>\n{table_html(df)}")
    return "\n".join(parts)


def _figures(figures: dict[str, Path]) -> str:
    if not figures:
        return ""
    parts = ["<h2>Figures</h2>"]
    for key, path in figures.items():
        cap = escape(caption_for(key))
        parts.append(
            f"<figure id=\"fig-{escape(key)}\"><img src=\"{data_uri(path)}\" alt=\"{cap}\">"
            f"<figcaption><b>{escape(key)}</b>: {cap}</figcaption></figure>"
        )
    return "\n".join(parts)


def _json_default(v: Any) -> Any:
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    return str(v)


def _details(summary: str, text: str) -> str:
    return f"<details><summary>{escape(summary)}</summary><pre>{escape(text)}</pre></details>"


def _notes(notes: list[str] | None) -> str:
    if not notes:
        return ""
    items = "\n".join(f"<li>{escape(n)}</li>" for n in notes)
    return f"<h2>Notes</h2>\n<ul>\n{items}\n</ul>"


def render_report(title: str, metrics: dict[str, Any], tables: dict[str, pd.DataFrame],
                  figures: dict[str, Path], scenario_toml: str,
                  notes: list[str] | None = None) -> str:  # fmt: skip
    """The report page as a string (see :func:`write_report`)."""
    body = [
        _header(title, metrics),
        _tables(tables),
        _figures(figures),
        "<h2>Scenario</h2>",
        _details("Scenario (TOML)", scenario_toml),
        _details("All metrics (JSON)", json.dumps(metrics, indent=1, default=_json_default)),
        _notes(notes),
    ]
    return (
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
        f"<title>{escape(title)}</title>\n<style>{_CSS}</style>\n</head>\n<body>\n"
        + "\n".join(b for b in body if b)
        + "\n</body>\n</html>\n"
    )


def write_report(out_dir: Path, title: str, metrics: dict[str, Any],
                 tables: dict[str, pd.DataFrame], figures: dict[str, Path], scenario_toml: str,
                 notes: list[str] | None = None) -> Path:  # fmt: skip
    """Write a self-contained ``out_dir/report.html``.

    Parameters
    ----------
    out_dir : Path
        Output folder (created if missing).
    title : str
        Page title.
    metrics : dict
        ``{"scenario", "engine", "controllers": {label: summarize(result)}}``; shown in
        the header and in full in a collapsible block.
    tables : dict of str to DataFrame
        Tables by heading; floats are printed to 4 decimals and ``paper …`` columns are
        marked as the paper's numbers.
    figures : dict of str to Path
        Figure key -> image file (PNG), embedded as data URIs in the given order.
    scenario_toml : str
        The scenario as TOML, shown escaped in a collapsible block.
    notes : list of str, optional
        Free-text remarks, listed at the end.

    Returns
    -------
    Path
        The written file, replaced atomically.
    """
    page = render_report(title, metrics, tables, figures, scenario_toml, notes)
    target = Path(out_dir) / "report.html"
    atomic_write_bytes(target, page.encode("utf-8"))
    return target

"""One look for every HTML page: a jinja2 base template, sections, tables and figures.

Pages are self-contained: the CSS is inline, figures are base64 ``data:`` URIs and
there is no JavaScript, so a page can be mailed or archived as one file. Tables show
human titles and unit-bearing headings (:mod:`platoonlab.report.labels`), never a
pandas index or a Python ``None``.
"""

from __future__ import annotations

import base64
import datetime as _dt
import math
import re
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

import jinja2
import numpy as np
import pandas as pd

from platoonlab import __version__
from platoonlab.io import atomic_write_bytes
from platoonlab.report.labels import PAPER_MARK, column_label

_MIME = {".png": "image/png", ".jpg": "image/jpeg", ".jpeg": "image/jpeg", ".svg": "image/svg+xml"}
MISSING = "—"


@dataclass
class Column:
    """A table heading and its CSS class.

    Attributes
    ----------
    label : str
        The heading as shown, with its unit (:func:`platoonlab.report.labels.column_label`).
    css : str
        CSS class of the heading and its cells: ``""`` a number (right-aligned),
        ``"text"`` text (left-aligned), ``"text long"`` text that may wrap, ``"ref"`` the
        paper's published numbers (grey, italic).
    """

    label: str
    css: str = ""


@dataclass
class TableBlock:
    """A rendered table: title, headings and formatted cells (see :func:`table_block`).

    Attributes
    ----------
    title : str
        Human title, an ``<h3>`` and an entry of the page's contents.
    columns : list of Column
        The headings, one per column.
    rows : list of list of str
        The cells as text, one list per row, one cell per column; no rows: only the note.
    note : str
        A line under the table; empty for none.
    id : str
        HTML id of the title; empty: made from the title when the page is rendered.
    """

    title: str
    columns: list[Column]
    rows: list[list[str]]
    note: str = ""
    id: str = ""


@dataclass
class FigureBlock:
    """An embedded figure with a title and caption (see :func:`figure_block`).

    Attributes
    ----------
    title : str
        Human title, shown bold before the caption and listed in the contents.
    caption : str
        What the figure shows (also the image's alt text, after the title).
    uri : str
        The image as a ``data:`` URI (:func:`data_uri`).
    id : str
        HTML id; empty: made from the title when the page is rendered.
    """

    title: str
    caption: str
    uri: str
    id: str = ""


@dataclass
class Section:
    """One ``<h2>`` section of a page; its tables and figures appear in the contents.

    Shown in this order: paragraphs, tables, figures, items, details; a section with
    none of them is left out of the page.

    Attributes
    ----------
    title : str
        Human title of the section.
    paragraphs : list of str
        Notes under the title.
    tables : list of TableBlock
        Tables (:func:`table_block`).
    figures : list of FigureBlock
        Figures (:func:`figure_block`).
    items : list of str
        A bulleted list.
    details : list of (str, str)
        Collapsible blocks, ``(summary, preformatted text)``.
    links : list of (str, str)
        Links shown after the paragraphs, ``(text, href)`` (``#id`` for a place on the page).
    id : str
        HTML id; empty: made from the title when the page is rendered.
    """

    title: str
    paragraphs: list[str] = field(default_factory=list)
    tables: list[TableBlock] = field(default_factory=list)
    figures: list[FigureBlock] = field(default_factory=list)
    items: list[str] = field(default_factory=list)
    details: list[tuple[str, str]] = field(default_factory=list)
    links: list[tuple[str, str]] = field(default_factory=list)
    id: str = ""

    def entries(self) -> list[TableBlock | FigureBlock]:
        """The tables and figures of the section, for the table of contents."""
        return [*self.tables, *self.figures]


def slug(text: str) -> str:
    """A lower-case HTML id made of ASCII letters, digits and dashes.

    Parameters
    ----------
    text : str
        A title; every run of other characters becomes one dash, and a title with no
        ASCII letter or digit gives ``"x"``.
    """
    s = re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")
    return s or "x"


def format_cell(v: Any, fmt: Callable[[float], str]) -> str:
    """One cell as text: floats through ``fmt``, missing values (None, NaN) as a dash.

    Parameters
    ----------
    v : object
        The cell. None and NaN give :data:`MISSING`, booleans ``yes``/``no``, ±inf
        ``inf``/``-inf``, NumPy integers their int; anything else ``str(v)``.
    fmt : callable
        Formatter of finite floats, ``float -> str`` (e.g. :func:`four_decimals`).
    """
    if v is None or (isinstance(v, float | np.floating) and math.isnan(v)):
        return MISSING
    if isinstance(v, bool | np.bool_):
        return "yes" if v else "no"
    if isinstance(v, float | np.floating):
        return fmt(float(v)) if math.isfinite(v) else str(float(v))
    if isinstance(v, np.integer):
        return str(int(v))
    return str(v)


def four_decimals(v: float) -> str:
    """The default float format of the report tables: four decimals.

    Parameters
    ----------
    v : float
        The number; ``0.07612`` gives ``"0.0761"``.
    """
    return f"{v:.4f}"


def table_block(
    df: pd.DataFrame,
    title: str,
    *,
    unit: str | None = None,
    note: str = "",
    fmt: Callable[[float], str] = four_decimals,
    labels: dict[str, str] | None = None,
) -> TableBlock:
    """A DataFrame as a :class:`TableBlock`; its index is dropped (reset it to keep it).

    Parameters
    ----------
    df : pandas.DataFrame
        The table; columns are labelled by :func:`platoonlab.report.labels.column_label`.
    title : str
        Human title of the table.
    unit : str, optional
        Unit of its bare numeric controller columns (a text column gets none).
    note : str
        A line under the table.
    fmt : callable
        Float formatter.
    labels : dict, optional
        Headings that override the automatic ones, by column name.

    Returns
    -------
    TableBlock
    """
    labels = labels or {}
    cols = []
    for c in df.columns:
        numeric = pd.api.types.is_numeric_dtype(df[c]) or all(
            isinstance(v, float | int | np.number) or v is None for v in df[c]
        )
        text = not numeric
        label = labels.get(str(c), column_label(str(c), None if text else unit))
        long = text and max((len(str(v)) for v in df[c]), default=0) > 24
        css = ("text long" if long else "text") if text else ("ref" if PAPER_MARK in label else "")
        cols.append(Column(label, css))
    rows = [[format_cell(v, fmt) for v in rec] for rec in df.itertuples(index=False, name=None)]
    if not rows:
        note = "No rows in this run." + (f" ({note})" if note else "")
    return TableBlock(title, cols, rows, note)


def data_uri(source: Path | bytes, suffix: str | None = None) -> str:
    """An image file (PNG, JPEG or SVG), or its bytes with ``suffix``, as a ``data:`` URI.

    Parameters
    ----------
    source : Path or bytes
        The image file, or its content.
    suffix : str, optional
        Type of ``source`` given as bytes (``".png"``, ``".jpg"``, ``".jpeg"``,
        ``".svg"``; default ``".png"``); a file's type is its suffix.

    Returns
    -------
    str
        ``data:<mime>;base64,...``; another type raises ValueError.
    """
    if isinstance(source, bytes | bytearray):
        data, ext = bytes(source), (suffix or ".png")
        name = f"<bytes{ext}>"
    else:
        path = Path(source)
        data, ext, name = path.read_bytes(), path.suffix, str(path)
    mime = _MIME.get(ext.lower())
    if mime is None:
        raise ValueError(f"figure {name!r}: unsupported image type {ext!r}; accepted: png, jpg, svg")
    return f"data:{mime};base64,{base64.b64encode(data).decode('ascii')}"


def figure_block(title: str, caption: str, source: Path | bytes, suffix: str | None = None) -> FigureBlock:
    """A figure from a file or bytes (see :func:`data_uri`).

    Parameters
    ----------
    title : str
        Human title of the figure.
    caption : str
        What it shows.
    source : Path or bytes
        The image (PNG, JPEG or SVG), a file or its content.
    suffix : str, optional
        Type of ``source`` given as bytes (default ``".png"``).
    """
    return FigureBlock(title, caption, data_uri(source, suffix))


@cache
def _environment() -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.PackageLoader("platoonlab.report", "templates"),
        autoescape=True,
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
    )


def _assign_ids(sections: Iterable[Section]) -> list[Section]:
    seen: set[str] = set()

    def unique(base: str) -> str:
        out, k = base, 2
        while out in seen:
            out, k = f"{base}-{k}", k + 1
        seen.add(out)
        return out

    out = list(sections)
    for s in out:
        s.id = unique(s.id or slug(s.title))
        for e in s.entries():
            e.id = unique(e.id or slug(e.title))
    return out


def render_page(
    title: str, sections: Iterable[Section], *, meta: dict[str, Any] | None = None, intro: Iterable[str] = ()
) -> str:
    """The page as a string: header, table of contents, sections, footer.

    Parameters
    ----------
    title : str
        Human title (``<title>`` and ``<h1>``).
    sections : iterable of Section
        The page's sections, in order; empty ones are left out.
    meta : dict, optional
        Key facts shown under the title (scenario, engine, ...).
    intro : iterable of str
        Paragraphs under the header.

    Returns
    -------
    str
        The HTML document; every text is escaped.
    """
    shown = [s for s in sections if s.paragraphs or s.tables or s.figures or s.items or s.details]
    generated = _dt.datetime.now().astimezone().isoformat(timespec="seconds")
    meta_s = {str(k): MISSING if v is None else str(v) for k, v in (meta or {}).items()}
    return (
        _environment()
        .get_template("base.html.j2")
        .render(
            title=title,
            sections=_assign_ids(shown),
            meta=meta_s,
            intro=list(intro),
            version=__version__,
            generated=generated,
            zip=zip,
        )
    )


def write_page(
    target: Path,
    title: str,
    sections: Iterable[Section],
    *,
    meta: dict[str, Any] | None = None,
    intro: Iterable[str] = (),
) -> Path:
    """Render a page (:func:`render_page`) and write it atomically to ``target``.

    Parameters
    ----------
    target : Path
        The HTML file; replaced atomically, its folder created if missing.
    title, sections, meta, intro
        As :func:`render_page`.

    Returns
    -------
    Path
        ``target``.
    """
    page = render_page(title, sections, meta=meta, intro=intro)
    atomic_write_bytes(Path(target), page.encode("utf-8"))
    return Path(target)

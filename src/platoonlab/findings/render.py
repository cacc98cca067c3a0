"""The findings document as Markdown: ``findings.md`` and the README's generated blocks.

Each block of :data:`BLOCKS` is a Jinja template under ``templates/`` that reads the
document's ``sections`` (``s``) and writes its sentences and tables with the helpers of
:mod:`platoonlab.findings.words` (numbers) and :mod:`platoonlab.findings.phrases`
(places, sets); it computes no experiment. A README holds a block between
``<!-- findings:NAME -->`` and ``<!-- /findings:NAME -->``; :func:`update_readme`
rewrites what is between them.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import jinja2

from platoonlab.errors import ScenarioError
from platoonlab.findings import phrases, words


@dataclass(frozen=True)
class Block:
    """One generated block.

    Attributes
    ----------
    title : str
        Its heading in ``findings.md``.
    needs : tuple of str
        The sections of the document it reads (it is left out of ``findings.md`` when one
        is missing, e.g. after a partial run).
    readme : bool
        Whether the README quotes it (the others are details of ``findings.md``).
    """

    title: str
    needs: tuple[str, ...]
    readme: bool = True


#: Block name -> its template ``templates/NAME.md.j2``, in the order of ``findings.md``.
BLOCKS: dict[str, Block] = {
    "sources": Block("Where each number comes from", (), readme=False),
    "claims": Block("The paper's claims over an ensemble", ("paper",)),
    "paper-tables": Block("Tables I and II", ("paper",)),
    "paper-claims": Block("What of the paper's claims holds here", ("paper", "paper_target")),
    "contact-physics": Block("The paper's step start on contact physics", ("mujoco",)),
    "soft-start": Block("After a soft start, on both engines", ("soft_start", "mujoco")),
    "beyond": Block("Findings beyond the paper", ("sweep_q3_payload", "ablation", "bounds", "platoons")),
    "margins": Block("Robustness margins", ("margins",)),
    "magnitude": Block("The magnitude gap", ("sweep_magnitude", "paper", "soft_start")),
    "q3-map": Block("Where the Q3 × payload sweep diverges", ("sweep_q3_payload",), readme=False),
    "ablation-table": Block("The ablation of the proposed ASMC", ("ablation",), readme=False),
    "platoons-table": Block("String stability of long platoons", ("platoons",), readme=False),
    "bounds-table": Block("The bound check", ("bounds",), readme=False),
    "mujoco-variants": Block("Variants of the step start on MuJoCo", ("mujoco",), readme=False),
}
TEMPLATES = Path(__file__).resolve().parent / "templates"
MARKER = re.compile(
    r"<!-- findings:(?P<name>[a-z0-9-]+) -->\n(?P<body>.*?)<!-- /findings:(?P=name) -->", re.S
)
OPEN = re.compile(r"<!-- findings:([a-z0-9-]+) -->")


def _env() -> jinja2.Environment:
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(TEMPLATES),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        autoescape=False,  # Markdown, not HTML
    )
    env.filters.update(words.FILTERS)
    env.globals.update(phrases.GLOBALS)
    env.globals["md_table"] = words.md_table
    return env


def render_block(name: str, doc: dict[str, Any]) -> str:
    """The Markdown of block ``name`` from a findings document.

    Parameters
    ----------
    name : str
        A key of :data:`BLOCKS`.
    doc : dict
        The findings document (:func:`platoonlab.findings.collect`).

    Returns
    -------
    str
        The block's text, ending in one newline.

    Raises
    ------
    ScenarioError
        For an unknown block or a document that lacks a section the block reads.
    """
    if name not in BLOCKS:
        raise ScenarioError(f"findings block {name!r}: unknown; blocks: {', '.join(BLOCKS)}")
    missing = [n for n in BLOCKS[name].needs if n not in doc["sections"]]
    if missing:
        raise ScenarioError(
            f"findings block {name!r}: the findings JSON has no section {missing[0]!r} "
            "(rerun platoonlab findings)"
        )
    text = _env().get_template(f"{name}.md.j2").render(s=doc["sections"], doc=doc)
    return re.sub(r"\n{3,}", "\n\n", text).strip() + "\n"


def render_markdown(doc: dict[str, Any]) -> str:
    """``findings.md``: a header saying it is generated and how, then every block it can make.

    Parameters
    ----------
    doc : dict
        The findings document; blocks whose sections it lacks are left out.
    """
    head = _env().get_template("header.md.j2").render(doc=doc, blocks=BLOCKS).strip()
    parts = [head]
    for name, block in BLOCKS.items():
        if all(n in doc["sections"] for n in block.needs):
            parts.append(f"## {block.title}\n\n{render_block(name, doc).strip()}")
    return "\n\n".join(parts).rstrip() + "\n"


def readme_blocks(text: str) -> dict[str, str]:
    """The generated blocks of a README: name -> the text between its markers.

    Parameters
    ----------
    text : str
        The README.

    Raises
    ------
    ScenarioError
        For a block opened and not closed, or opened twice.
    """
    found = {m["name"]: m["body"] for m in MARKER.finditer(text)}
    opened = OPEN.findall(text)
    for name in opened:
        if name not in found:
            raise ScenarioError(
                f"--readme: <!-- findings:{name} --> has no <!-- /findings:{name} --> after it"
            )
        if opened.count(name) > 1:
            raise ScenarioError(f"--readme: the block findings:{name} appears twice")
    return found


def update_readme(text: str, doc: dict[str, Any]) -> tuple[str, list[str]]:
    """Rewrite every ``<!-- findings:NAME -->`` block of ``text`` from ``doc``.

    Parameters
    ----------
    text : str
        The README.
    doc : dict
        The findings document.

    Returns
    -------
    (str, list of str)
        The new text and the names of the blocks rewritten, in their order.

    Raises
    ------
    ScenarioError
        For a malformed or unknown block (naming ``--readme``).
    """
    names = list(readme_blocks(text))
    for name in names:
        if name not in BLOCKS:
            raise ScenarioError(f"--readme: unknown block findings:{name}; blocks: {', '.join(BLOCKS)}")
    out = MARKER.sub(
        lambda m: (
            f"<!-- findings:{m['name']} -->\n{render_block(m['name'], doc)}<!-- /findings:{m['name']} -->"
        ),
        text,
    )
    return out, names

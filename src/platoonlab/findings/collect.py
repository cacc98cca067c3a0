"""Run the findings' experiments and keep every number in one JSON document.

The document (``docs/findings.json``) holds ``generated_by``, ``platoonlab`` (version),
``date`` (ISO 8601, local time), ``quick``, ``runtime_s`` and ``sections``: one per
experiment of :data:`EXPERIMENTS`, each naming the command that reproduces it
(:func:`platoonlab.findings.context.source`) with its wall time ``wall_s``.
:mod:`platoonlab.findings.render` makes ``findings.md`` and the README's blocks from it.
"""

from __future__ import annotations

import datetime as _dt
import json
import platform
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from platoonlab import __version__
from platoonlab.errors import ScenarioError
from platoonlab.findings import analyses, magnitude_engines, margins, paper, physics, sweeps
from platoonlab.findings.context import Context, clean
from platoonlab.io import atomic_write_bytes

#: Experiment name -> the function that runs it, in the order they run (the paper's
#: runs first: the bound check and the engine comparison reuse them).
EXPERIMENTS: dict[str, Callable[[Context], dict[str, Any]]] = {
    "paper": paper.paper,
    "paper_target": paper.paper_target,
    "bounds": paper.bounds,
    "ablation": analyses.ablation,
    "platoons": analyses.platoons,
    "sweep_q3_payload": sweeps.q3_payload,
    "margins": margins.margins,
    "sweep_magnitude": sweeps.magnitude,
    "sweep_magnitude_engines": magnitude_engines.magnitude_engines,
    "mujoco": physics.mujoco,
    "soft_start": physics.soft_start,
}
#: File names inside ``--out``.
JSON_NAME, MD_NAME = "findings.json", "findings.md"


def check_names(names: Sequence[str] | None) -> list[str]:
    """The experiments to run, in :data:`EXPERIMENTS` order; None or empty: all of them.

    Parameters
    ----------
    names : sequence of str or None
        Experiment names.

    Raises
    ------
    ScenarioError
        Naming ``--only`` and the accepted names, for an unknown name.
    """
    if not names:
        return list(EXPERIMENTS)
    bad = [n for n in names if n not in EXPERIMENTS]
    if bad:
        raise ScenarioError(f"--only: unknown experiment {bad[0]!r}; accepted: {', '.join(EXPERIMENTS)}")
    return [n for n in EXPERIMENTS if n in names]


def collect(
    names: Sequence[str] | None = None,
    *,
    quick: bool = False,
    say: Callable[[str], None] | None = None,
    work: Path | None = None,
) -> dict[str, Any]:
    """Run the experiments and return the findings document.

    Parameters
    ----------
    names : sequence of str, optional
        Experiments of :data:`EXPERIMENTS` to run; None: all of them.
    quick : bool
        Cut every run to 6 s and the ensemble to 4 replicas (a smoke test; the numbers
        are not the findings, and the document says ``quick: true``).
    say : callable, optional
        Called with a line of what runs now.
    work : pathlib.Path, optional
        Scratch folder for reports an experiment writes (the engine comparison's);
        None: a temporary folder, removed afterwards.

    Returns
    -------
    dict
        The document described in the module's docstring.
    """
    todo = check_names(names)
    t0 = time.perf_counter()
    sections: dict[str, Any] = {}
    with tempfile.TemporaryDirectory(prefix="platoonlab-findings-") as tmp:
        ctx = Context(quick=quick, work=Path(work or tmp), say=say or (lambda _m: None))
        ctx.work.mkdir(parents=True, exist_ok=True)
        for i, name in enumerate(todo):
            ctx.say(f"[{i + 1}/{len(todo)}] {name}")
            t = time.perf_counter()
            sec = EXPERIMENTS[name](ctx)
            sec["wall_s"] = time.perf_counter() - t
            sections[name] = sec
    return clean(
        {
            "generated_by": "platoonlab findings" + (" --quick" if quick else ""),
            "platoonlab": __version__,
            "date": _dt.datetime.now().astimezone().isoformat(timespec="seconds"),
            "quick": quick,
            "machine": {
                "python": platform.python_version(),
                "system": platform.system(),
                "processor": platform.machine(),
            },
            "runtime_s": time.perf_counter() - t0,
            "sections": sections,
        }
    )


def write_findings(doc: dict[str, Any], out: Path) -> tuple[Path, Path]:
    """Write ``findings.json`` and the rendered ``findings.md`` into ``out``.

    Parameters
    ----------
    doc : dict
        The findings document (:func:`collect`).
    out : pathlib.Path
        The folder (created if missing); only these two files in it are replaced.

    Returns
    -------
    (pathlib.Path, pathlib.Path)
        The JSON and Markdown files.
    """
    from platoonlab.findings.render import render_markdown

    out = Path(out)
    js, md = out / JSON_NAME, out / MD_NAME
    atomic_write_bytes(js, (json.dumps(doc, indent=1, ensure_ascii=False, allow_nan=False) + "\n").encode())
    atomic_write_bytes(md, render_markdown(doc).encode())
    return js, md


def read_findings(path: Path) -> dict[str, Any]:
    """Read a findings document written by :func:`write_findings`.

    Parameters
    ----------
    path : pathlib.Path
        ``findings.json``.

    Raises
    ------
    ScenarioError
        When the file is missing or is not a findings document.
    """
    path = Path(path)
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ScenarioError(f"--out: {str(path)!r} does not exist (run platoonlab findings first)") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ScenarioError(f"--out: {str(path)!r} is not a findings JSON file ({exc})") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("sections"), dict):
        raise ScenarioError(f"--out: {str(path)!r} is not a findings JSON file (no 'sections')")
    return doc

"""Helpers of the hostile-input and fault tests: the CLI in-process, tiny scenarios."""

from __future__ import annotations

import copy
import os
from pathlib import Path
from typing import Any

import tomli_w

from platoonlab.scenario import builtin

#: A run of a few control periods: each CLI call stays well under a second.
TINY = {"duration": 0.05, "steady_after": 0.02}


def tiny_scenario(**timing: float) -> dict[str, Any]:
    """``paper-short`` cut to a few control periods (a dict ready for TOML)."""
    data = copy.deepcopy(builtin("paper-short").model_dump(mode="json", exclude_none=True))
    data["timing"].update(TINY | timing)
    return data


def write_toml(path: Path, data: dict[str, Any]) -> Path:
    path.write_text(tomli_w.dumps(data))
    return path


def invoke(args: list[str], capsys: Any) -> tuple[int, str, str]:
    """Run ``platoonlab ARGS`` in this process; (exit code, stdout, stderr)."""
    from platoonlab.cli import app
    from platoonlab.cli.common import run_app

    env = dict(os.environ)
    try:
        rc = run_app(app, [str(a) for a in args])
    finally:
        os.environ.clear()
        os.environ.update(env)
    out, err = capsys.readouterr()
    return rc, out, err


def tree(folder: Path) -> set[str]:
    """Every path under ``folder`` (relative), for nothing-written-elsewhere checks."""
    return {str(p.relative_to(folder)) for p in Path(folder).rglob("*")}

"""House rules a newcomer relies on: small modules, and code that explains instead of telling history.

- No module of the package is over :data:`MAX_LINES` lines (one job per module).
- No source, test or script cites an issue number or the design notes outside the
  repository (``docs/model.md`` is the project's own account of the model).
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MAX_LINES = 400
#: An issue number or the design notes' file name (built in pieces, so this file does not match).
HISTORY = re.compile(r"\bissue [0-9]|" + "DESIGN" + r"\.md", re.IGNORECASE)


def long_modules(files: list[Path], limit: int = MAX_LINES) -> list[str]:
    """``"path: n lines"`` for every file of more than ``limit`` lines."""
    out = []
    for f in files:
        n = len(f.read_text(encoding="utf-8").splitlines())
        if n > limit:
            out.append(f"{f.name}: {n} lines")
    return out


def history_lines(files: list[Path]) -> list[str]:
    """``"path:line: text"`` for every line that cites an issue number or the design notes."""
    out = []
    for f in files:
        for i, line in enumerate(f.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
            if HISTORY.search(line):
                out.append(f"{f.relative_to(ROOT) if f.is_relative_to(ROOT) else f}:{i}: {line.strip()}")
    return out


def test_no_module_over_the_limit() -> None:
    files = sorted((ROOT / "src" / "platoonlab").rglob("*.py"))
    assert len(files) > 80
    assert not long_modules(files), "split by job:\n" + "\n".join(long_modules(files))


def test_no_history_in_code() -> None:
    files = [f for d in ("src", "tests", "scripts") for f in sorted((ROOT / d).rglob("*"))
             if f.is_file() and f.suffix in (".py", ".sh", ".toml", ".js")]  # fmt: skip
    assert len(files) > 100
    found = history_lines(files)
    assert not found, "\n".join(found)


def test_the_checks_find_what_they_look_for(tmp_path: Path) -> None:
    long = tmp_path / "long.py"
    long.write_text("x = 1\n" * (MAX_LINES + 1))
    short = tmp_path / "short.py"
    short.write_text("x = 1\n" * MAX_LINES)
    assert long_modules([long, short]) == [f"long.py: {MAX_LINES + 1} lines"]
    cited = tmp_path / "cited.py"
    lines = ["# fixed in Is" + "sue 7", "ok = 1", "# see " + "DESIGN" + ".md §3", "# tis" + "sue 5 is fine"]
    cited.write_text("\n".join(lines) + "\n")
    assert [line.split(":")[1] for line in history_lines([cited])] == ["1", "3"]

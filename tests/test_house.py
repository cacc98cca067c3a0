"""House rules a newcomer relies on: small modules, and code that explains instead of telling history.

- No module of the package is over :data:`MAX_LINES` lines (one job per module).
- No source, test or script cites an issue number or the design notes outside the
  repository (``docs/model.md`` is the project's own account of the model).
- Imports flow one way: every module of the package sits in a layer of :data:`LAYERS`
  (docs/architecture.md, "Layers") and imports only from its own layer or lower ones, at
  module level, inside a function or under ``TYPE_CHECKING`` alike; today's exceptions are
  :data:`UPWARD`, each with its reason, and a new one fails until it is listed there.
"""

from __future__ import annotations

import ast
import re
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MAX_LINES = 400
#: An issue number or the design notes' file name (built in pieces, so this file does not match).
HISTORY = re.compile(r"\bissue [0-9]|" + "DESIGN" + r"\.md", re.IGNORECASE)
PACKAGE = ROOT / "src" / "platoonlab"
#: The package's layers, lowest first: a module imports from its own layer or below. A
#: module belongs to the longest prefix listed (``platoonlab.engine.jit``, the numba options
#: every compiling module shares, sits below the model that compiles with it).
LAYERS: tuple[tuple[str, ...], ...] = (
    (
        "platoonlab",
        "platoonlab.validation",
        "platoonlab.errors",
        "platoonlab.columns",
        "platoonlab.io",
        "platoonlab.input_files",
        "platoonlab.engine.jit",
    ),
    ("platoonlab.model",),
    ("platoonlab.platoon",),
    ("platoonlab.control",),
    ("platoonlab.budget",),
    ("platoonlab.scenario",),
    ("platoonlab.engine",),
    ("platoonlab.metrics",),
    ("platoonlab.ensemble",),
    ("platoonlab.report",),
    ("platoonlab.sweep", "platoonlab.export"),
    ("platoonlab.analysis",),
    ("platoonlab.margins", "platoonlab.pipeline", "platoonlab.outputs"),
    ("platoonlab.findings",),
    ("platoonlab.api",),
    ("platoonlab.cli", "platoonlab.gym"),
)
#: The imports that still climb a layer: (importing module, imported module) -> why.
UPWARD: dict[tuple[str, str], str] = {
    ("platoonlab", "platoonlab.control.base"): "lazy re-export of ControllerPlugin on first access",
    ("platoonlab", "platoonlab.api"): "lazy re-export of the top-level API on first access",
    ("platoonlab.budget", "platoonlab.engine.layout"): "a log's size needs the engine's channel count",
    ("platoonlab.budget", "platoonlab.scenario.schema"): "annotation only (TYPE_CHECKING)",
    ("platoonlab.budget", "platoonlab.sweep.spec"): "annotation only (TYPE_CHECKING)",
    ("platoonlab.platoon.path", "platoonlab.budget"): "a path file's point count is checked by the budget",
    ("platoonlab.platoon.query", "platoonlab.engine.batch"): "annotation only (TYPE_CHECKING) of PathTable",
    ("platoonlab.control.recorded", "platoonlab.engine.law_guard"): "the law guard says what a user law is",
    ("platoonlab.sweep.expand", "platoonlab.margins.axes"): "[fixed] tables filled as a margin axis's",
    ("platoonlab.findings.physics", "platoonlab.cli.common"): "silences the CLI console while a finding runs",
    ("platoonlab.findings.physics", "platoonlab.cli.mujoco_cmds"): "a finding that is a CLI command's run",
}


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


def module_name(path: Path, package: Path) -> str:
    """Dotted name of a module file of ``package`` (a package's ``__init__`` is the package)."""
    parts = list(path.relative_to(package.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imported_modules(path: Path, package: Path) -> Iterator[tuple[int, str]]:
    """``(line, module)`` for every import of the package's modules in ``path``, at any depth.

    ``from a import b`` names ``a.b`` where ``b`` is a module, ``a`` otherwise; relative
    imports are resolved against ``path``'s package.
    """
    me = module_name(path, package)
    here = me if path.name == "__init__.py" else me.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            yield from ((node.lineno, a.name) for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = here.split(".")[: len(here.split(".")) - node.level + 1]
                base = ".".join(up + ([node.module] if node.module else []))
            for a in node.names:
                sub = package.parent.joinpath(*f"{base}.{a.name}".split("."))
                is_module = sub.with_suffix(".py").exists() or sub.is_dir()
                yield node.lineno, f"{base}.{a.name}" if is_module else base


def layer_of(module: str, layers: tuple[tuple[str, ...], ...] = LAYERS) -> int:
    """Index in ``layers`` of the longest listed prefix of ``module``; KeyError if none.

    The package's own name stands for its ``__init__`` only: a new top-level module is in
    no layer until it is listed.
    """
    rank = {m: i for i, ms in enumerate(layers) for m in ms}
    parts = module.split(".")
    for n in range(len(parts), 1 if len(parts) > 1 else 0, -1):
        if ".".join(parts[:n]) in rank:
            return rank[".".join(parts[:n])]
    raise KeyError(f"{module} is in no layer of LAYERS")


def upward_imports(package: Path, layers: tuple[tuple[str, ...], ...] = LAYERS) -> dict[tuple[str, str], str]:
    """``(importer, imported) -> "file:line"`` for every import of a higher layer in ``package``."""
    out = {}
    for f in sorted(package.rglob("*.py")):
        me = module_name(f, package)
        for line, target in imported_modules(f, package):
            if target.split(".")[0] == package.name and layer_of(target, layers) > layer_of(me, layers):
                out.setdefault((me, target), f"{f.relative_to(package.parent)}:{line}")
    return out


def test_imports_flow_one_way() -> None:
    found = upward_imports(PACKAGE)
    new = [f"{where}: {a} imports {b}" for (a, b), where in sorted(found.items()) if (a, b) not in UPWARD]
    assert not new, "an import climbs a layer (docs/architecture.md, Layers):\n" + "\n".join(new)
    gone = sorted(set(UPWARD) - set(found))
    assert not gone, f"no longer imported, take them out of UPWARD: {gone}"


def test_every_module_has_a_layer() -> None:
    modules = [module_name(f, PACKAGE) for f in sorted(PACKAGE.rglob("*.py"))]
    assert len(modules) > 80
    for m in modules:
        layer_of(m)
    assert layer_of("platoonlab.engine.jit") < layer_of("platoonlab.model") < layer_of("platoonlab.engine")
    with pytest.raises(KeyError, match="platoonlab.newcomer is in no layer"):
        layer_of("platoonlab.newcomer")


def test_the_layer_check_finds_what_it_looks_for(tmp_path: Path) -> None:
    pkg = tmp_path / "platoonlab"
    (pkg / "model").mkdir(parents=True)
    (pkg / "analysis").mkdir()
    for f in ("__init__.py", "model/__init__.py", "analysis/__init__.py", "analysis/plant.py"):
        (pkg / f).write_text("")
    (pkg / "model" / "a.py").write_text("import numpy\nfrom platoonlab.model import b\n")
    (pkg / "model" / "b.py").write_text("def f():\n    from ..analysis import plant\n")
    (pkg / "analysis" / "c.py").write_text("from platoonlab.model.b import f\nfrom . import plant\n")
    layers = (("platoonlab",), ("platoonlab.model",), ("platoonlab.analysis",))
    assert upward_imports(pkg, layers) == {
        ("platoonlab.model.b", "platoonlab.analysis.plant"): "platoonlab/model/b.py:2"
    }
    assert list(imported_modules(pkg / "analysis" / "c.py", pkg)) == [
        (1, "platoonlab.model.b"),
        (2, "platoonlab.analysis.plant"),
    ]


def test_no_module_over_the_limit() -> None:
    files = sorted((ROOT / "src" / "platoonlab").rglob("*.py"))
    assert len(files) > 80
    assert not long_modules(files), "split by job:\n" + "\n".join(long_modules(files))


def test_no_history_in_code() -> None:
    files = [
        f
        for d in ("src", "tests", "scripts")
        for f in sorted((ROOT / d).rglob("*"))
        if f.is_file() and f.suffix in (".py", ".sh", ".toml", ".js")
    ]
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

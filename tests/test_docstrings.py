"""Every public function and class of the package documents each of its parameters.

As python-control's docstring test does: walk the package's modules, take the public
functions, classes and methods each module defines, and check that the numpydoc
"Parameters" section (for a class: "Parameters" or "Attributes", or a pydantic field
description) names every parameter of the signature, and that a function's section
names no parameter the signature lacks. numba dispatchers are checked through their
``py_func``.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import docstring_parser
import pytest

import platoonlab

#: Callables whose parameters are obvious from their name and one-line summary.
OBVIOUS: dict[str, str] = {}

_SKIP_PARAMS = {"self", "cls"}


def _modules() -> list[str]:
    names = [platoonlab.__name__]
    for info in pkgutil.walk_packages(platoonlab.__path__, prefix="platoonlab."):
        if not any(part.startswith("_") for part in info.name.split(".")):
            names.append(info.name)
    return sorted(names)


def _unwrap(obj: Any) -> Any:
    """The Python function behind a numba dispatcher; anything else unchanged."""
    return getattr(obj, "py_func", obj)


def _is_pydantic(cls: type) -> bool:
    return hasattr(cls, "model_fields") and isinstance(getattr(cls, "model_fields", None), dict)


def _documented(doc: str | None, kinds: tuple[str, ...]) -> set[str]:
    """Names in the docstring's sections of the given kinds ("param", "attribute")."""
    if not doc:
        return set()
    parsed = docstring_parser.parse(doc, style=docstring_parser.DocstringStyle.NUMPYDOC)
    names: set[str] = set()
    for p in parsed.params:
        if p.args and p.args[0] in kinds:
            names.update(n.strip().lstrip("*") for n in p.arg_name.split(","))
    return names


def _parameters(fn: Callable[..., Any]) -> list[str]:
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        return []
    return [p for p in sig.parameters if p not in _SKIP_PARAMS]


def _check_function(qualname: str, fn: Callable[..., Any], *, method: bool = False) -> list[str]:
    if qualname in OBVIOUS:
        return []
    params = _parameters(fn)
    if method and isinstance(fn, staticmethod | classmethod):
        params = _parameters(fn.__func__)
    if not params:
        return []
    documented = _documented(inspect.getdoc(fn), ("param",))
    problems = [f"{qualname}: parameter {p!r} is not documented" for p in params if p not in documented]
    problems += [
        f"{qualname}: documents {d!r}, which is not a parameter" for d in sorted(documented - set(params))
    ]
    return problems


def _check_class(qualname: str, cls: type) -> list[str]:
    problems: list[str] = []
    if qualname not in OBVIOUS:
        documented = _documented(inspect.getdoc(cls), ("param", "attribute"))
        if _is_pydantic(cls):
            fields = cls.model_fields
            params = [n for n in fields if not n.startswith("_")]
            documented |= {n for n, f in fields.items() if f.description}
        elif cls.__init__ is object.__init__:
            params = []
        else:
            params = _parameters(cls)
        problems += [f"{qualname}: parameter {p!r} is not documented" for p in params if p not in documented]
    for name, member in vars(cls).items():
        if name.startswith("_"):
            continue
        fn = member.__func__ if isinstance(member, staticmethod | classmethod) else member
        fn = _unwrap(fn)
        if inspect.isfunction(fn):
            problems += _check_function(f"{qualname}.{name}", fn)
    return problems


def _public_members(module: Any) -> Iterator[tuple[str, Any]]:
    for name, obj in vars(module).items():
        if name.startswith("_"):
            continue
        target = _unwrap(obj)
        if getattr(target, "__module__", None) != module.__name__:
            continue  # imported from elsewhere: checked where it is defined
        if inspect.isfunction(target) or inspect.isclass(target):
            yield name, target


def problems_of(module_name: str) -> list[str]:
    """Every undocumented (or wrongly documented) parameter of a module's public API."""
    module = importlib.import_module(module_name)
    problems: list[str] = []
    for name, obj in _public_members(module):
        qualname = f"{module_name}.{name}"
        if inspect.isclass(obj):
            problems += _check_class(qualname, obj)
        else:
            problems += _check_function(qualname, obj)
    return problems


@pytest.mark.parametrize("module_name", _modules())
def test_parameters_documented(module_name: str) -> None:
    problems = problems_of(module_name)
    assert not problems, "\n".join(problems)


def test_checker_finds_an_undocumented_parameter() -> None:
    """The checker itself: a missing, a stale and a documented parameter."""

    def f(a: int, b: int) -> int:
        """Sum.

        Parameters
        ----------
        a : int
            First.
        c : int
            Not a parameter.
        """
        return a + b

    assert _check_function("f", f) == [
        "f: parameter 'b' is not documented",
        "f: documents 'c', which is not a parameter",
    ]

    def g(x: float, y: float) -> float:
        """Product.

        Parameters
        ----------
        x, y : float
            The factors.
        """
        return x * y

    assert _check_function("g", g) == []


def test_every_module_is_walked() -> None:
    names = _modules()
    assert "platoonlab.model.friction" in names
    assert "platoonlab.control.asmc" in names
    assert "platoonlab.metrics.tracking" in names
    assert len(names) > 40


_MODEL_MD = Path(__file__).resolve().parents[1] / "docs" / "model.md"
_SRC = Path(__file__).resolve().parents[1] / "src"
_CITATION = re.compile(r"docs/model\.md\s+((?:§[\d.]*\d[\s,–-]*(?:and\s+)?)+)")


def model_sections(text: str) -> set[str]:
    """Section numbers of docs/model.md ("3", "3.1", …) from its headings."""
    return set(re.findall(r"^#{2,3} (\d+(?:\.\d+)?)\.? ", text, flags=re.MULTILINE))


def dangling_citations(source: str, sections: set[str]) -> list[str]:
    """Sections cited as ``docs/model.md §N`` in ``source`` that do not exist."""
    cited = [n for m in _CITATION.finditer(source) for n in re.findall(r"§([\d.]*\d)", m.group(1))]
    return [n for n in cited if n not in sections]


def test_model_citations_exist() -> None:
    """Every "docs/model.md §N" in the package names a section of docs/model.md."""
    sections = model_sections(_MODEL_MD.read_text(encoding="utf-8"))
    assert {"2.4", "3.1", "7.5", "9.9", "12"} <= sections
    bad = []
    n_cited = 0
    for file in sorted((_SRC / "platoonlab").rglob("*.py")):
        text = file.read_text(encoding="utf-8")
        n_cited += len(_CITATION.findall(text))
        bad += [f"{file.relative_to(_SRC)}: §{n}" for n in dangling_citations(text, sections)]
    assert n_cited > 20
    assert not bad, "citations of missing docs/model.md sections:\n" + "\n".join(bad)


def test_citation_checker_finds_a_missing_section() -> None:
    sections = {"3", "3.1", "4"}
    assert dangling_citations("see docs/model.md §3.1, §4 and §9.2.", sections) == ["9.2"]
    assert dangling_citations("docs/model.md §2–§4", sections) == ["2"]

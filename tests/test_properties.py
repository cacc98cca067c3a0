"""Property-based: generated and corrupted scenario and sweep files through the CLI.

Each example ends with exit 0, 2 or 3, no traceback, nothing written outside the
output folder and no partial output folder. The example budget is fixed and the
search derandomized, so CI runs the same examples every time (hypothesis prints the
failing example and its reproduction blob on failure).
"""

from __future__ import annotations

import copy
import math
import tempfile
from pathlib import Path
from typing import Any

import tomli_w
from hostile import invoke, tiny_scenario, tree
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from platoonlab.io import MARKER

PROFILE = settings(
    max_examples=30,
    derandomize=True,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow],
)

scalars = st.one_of(
    st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(
        [
            0,
            -1,
            1,
            1e-300,
            1e308,
            2**63,
            "",
            "../../x",
            "[red]x[/red]",
            "Робот",
            "a/b",
            "x" * 300,
            True,
            False,
        ]
    ),
    st.text(max_size=12),
)
values = st.recursive(
    scalars,
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=6), inner, max_size=3),
    max_leaves=6,
)


def _paths(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix] if prefix else []
    if isinstance(node, dict):
        for k, v in node.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += _paths(v, (*prefix, i))
    return out


def _keep_small(doc: dict[str, Any], base: dict[str, Any]) -> None:
    """Keep runs tiny: a mutated duration, step or robot count goes back to the base's."""
    t = doc.get("timing")
    if isinstance(t, dict):
        for k in ("duration", "dt", "control_period"):
            v = t.get(k)
            if isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) and v > 0:
                t[k] = base["timing"][k] if (k == "duration" and v > 0.2) or v < 1e-4 else v
    p = doc.get("platoon")
    if isinstance(p, dict) and isinstance(p.get("n_robots"), int) and p["n_robots"] > 5:
        p["n_robots"] = 3


@st.composite
def corrupted_scenarios(draw: Any) -> dict[str, Any]:
    base = tiny_scenario()
    doc = copy.deepcopy(base)
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(doc)
        where = draw(st.sampled_from(paths))
        parent: Any = doc
        for part in where[:-1]:
            parent = parent[part]
        action = draw(st.sampled_from(["delete", "replace", "junk"]))
        if action == "delete":
            del parent[where[-1]]
        elif action == "replace":
            parent[where[-1]] = draw(values)
        elif isinstance(parent, dict):
            parent[draw(st.text(min_size=1, max_size=8))] = draw(values)
    _keep_small(doc, base)
    return doc


def _dump(doc: dict[str, Any]) -> bytes | None:
    try:
        return tomli_w.dumps(doc).encode()
    except (TypeError, ValueError):  # a value TOML cannot hold (e.g. an integer over 64 bits)
        return None


class _Capture:
    """A capsys stand-in usable inside hypothesis examples (no function-scoped fixture)."""

    def readouterr(self) -> tuple[str, str]:
        return self.out, self.err

    def __init__(self) -> None:
        self.out = self.err = ""


def _invoke_capturing(args: list[str]) -> tuple[int, str, str]:
    import contextlib
    import io

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc, _, _ = invoke(args, _Capture())
    return rc, out.getvalue(), err.getvalue()


def _check(files: dict[str, bytes], args: list[str]) -> None:
    with tempfile.TemporaryDirectory() as d:
        root = Path(d)
        for name, data in files.items():
            (root / name).write_bytes(data)
        rc, out, err = _invoke_capturing([a.replace("ROOT", str(root)) for a in args])
        assert rc in (0, 2, 3), (rc, err[-2000:])
        assert "Traceback" not in err + out, err[-2000:]
        written = tree(root) - set(files)
        inside = {"o"} | ({f"o/{p}" for p in tree(root / "o")} if (root / "o").is_dir() else set())
        assert written <= inside, written - inside
        if rc == 2:
            assert "o" not in written, err
        if "o" in written:
            assert (root / "o" / MARKER).is_file()  # a complete folder, never a partial one


RUN = ["run", "ROOT/s.toml", "--out", "ROOT/o", "--no-figures", "-c", "proposed"]


@PROFILE
@given(corrupted_scenarios())
def test_corrupted_scenarios(doc: dict[str, Any]) -> None:
    data = _dump(doc)
    if data is not None:
        _check({"s.toml": data}, RUN)


#: Where a wrong container or number hurts most: tables, names, kinds, counts.
STRUCTURAL = [
    ("controllers",),
    ("controllers", "proposed"),
    ("controllers", "proposed", "type"),
    ("timing",),
    ("timing", "dt"),
    ("platoon", "names"),
    ("platoon", "n_robots"),
    ("arena", "zones"),
    ("arena", "zones", 0),
    ("arena", "zones", 0, "name"),
    ("path",),
    ("path", "kind"),
    ("seed",),
    ("name",),
]


@settings(PROFILE, max_examples=40)
@given(st.sampled_from(STRUCTURAL), values)
def test_wrong_values_where_structure_is_expected(where: tuple[Any, ...], value: Any) -> None:
    doc = tiny_scenario()
    doc["platoon"]["names"] = ["a", "b", "c"]
    parent: Any = doc
    for part in where[:-1]:
        parent = parent[part]
    parent[where[-1]] = value
    _keep_small(doc, tiny_scenario())
    data = _dump(doc)
    if data is not None:
        _check({"s.toml": data}, RUN)


@settings(PROFILE, max_examples=25)
@given(st.data())
def test_corrupted_bytes(data: Any) -> None:
    text = bytearray(tomli_w.dumps(tiny_scenario()).encode())
    for _ in range(data.draw(st.integers(1, 4))):
        i = data.draw(st.integers(0, len(text) - 1))
        op = data.draw(st.sampled_from(["flip", "insert", "delete"]))
        b = data.draw(st.integers(0, 255))
        if op == "flip":
            text[i] = b
        elif op == "insert":
            text.insert(i, b)
        else:
            del text[i]
    _check({"s.toml": bytes(text)}, RUN)


factor = st.one_of(
    st.fixed_dictionaries({"values": st.lists(values, max_size=3)}),
    st.fixed_dictionaries({"linspace": st.tuples(scalars, scalars, st.integers(-2, 3))}),
    st.fixed_dictionaries(
        {
            "dist": st.sampled_from(["uniform", "normal", "loguniform", "x"]),
            "low": scalars,
            "high": scalars,
            "n": st.integers(-1, 3),
        }
    ),
    values,
)
sweep_docs = st.fixed_dictionaries(
    {
        "base": st.sampled_from(["paper-short", "paper", "nope", "../x.toml", "circle"]),
        "controllers": st.sampled_from([["proposed"], ["nope"], [], "proposed"]),
    },
    optional={
        "name": st.one_of(st.just("ok"), scalars),
        "batch_size": st.one_of(st.integers(-1, 4), scalars),
        "replicates": st.integers(-1, 2),
        "expect_divergence": st.booleans(),
        "factors": st.dictionaries(
            st.sampled_from(
                ["platoon.gap", "arena.zones.Q3.mu", "nope.x", "limits.max_tracking_error", "seed", ""]
            ),
            factor,
            max_size=2,
        ),
        "junk": values,
    },
)


@settings(PROFILE, max_examples=25)
@given(sweep_docs)
def test_generated_sweeps(doc: dict[str, Any]) -> None:
    doc = {**doc, "fixed": {"timing.duration": 0.05, "timing.steady_after": 0.02}}
    data = _dump(doc)
    if data is not None:
        _check({"sw.toml": data}, ["sweep", "ROOT/sw.toml", "--serial", "--out", "ROOT/o"])

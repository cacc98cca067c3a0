"""Scenario variants: dotted-path overrides of a scenario mapping, and the objective.

Shared by ``ablate`` and ``tune``. An override is ``{"timing.control_period": 0.02,
"arena.zones.2.mu": 0.2}``: dotted keys into the scenario's JSON form, integers index
lists. A variants file (``tune --variants-from``) is TOML with one ``[[variant]]``
table per variant, holding such keys (quoted dotted keys or nested tables) and an
optional ``name``.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

from platoonlab.errors import ScenarioError
from platoonlab.input_files import read_toml

#: Objective penalty of a diverged run (m-scale errors are ~0.01–1).
DIVERGED_PENALTY = 1e3
#: Accepted objective weights.
WEIGHT_NAMES = ("tracking", "gap", "effort")


def apply_overrides(
    data: dict[str, Any], overrides: dict[str, Any], source: str = "variant"
) -> dict[str, Any]:
    """A deep copy of scenario mapping ``data`` with dotted-path ``overrides`` applied.

    Paths are those of sweep files (list items by index or by ``name``, e.g.
    ``arena.zones.Q3.mu``); an unknown path raises ScenarioError naming it. The value
    is not validated here (validate the result as a scenario).

    Parameters
    ----------
    data : dict
        A scenario's JSON mapping (``Scenario.model_dump(mode="json")``); not modified.
    overrides : dict
        Dotted path -> new value, applied in order. A top-level key without a dot whose
        value is a table (``{"timing": {...}}``) replaces that whole section.
    source : str, optional
        Prefix of error messages, naming where the overrides came from.

    Returns
    -------
    dict
        The changed copy.
    """
    from platoonlab.sweep.paths import set_path

    out = copy.deepcopy(data)
    for dotted, value in overrides.items():
        if isinstance(value, dict) and "." not in dotted and dotted in out:
            out[dotted] = copy.deepcopy(value)  # a whole section, e.g. {"timing": {...}}
        else:
            set_path(out, dotted, value, label=source)
    return out


def _flatten(table: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    flat: dict[str, Any] = {}
    for k, v in table.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            flat.update(_flatten(v, key + "."))
        else:
            flat[key] = v
    return flat


def load_variants(path: Path) -> list[tuple[str, dict[str, Any]]]:
    """Read a variants file: ``[[variant]]`` tables of dotted overrides -> [(name, overrides)].

    Parameters
    ----------
    path : Path
        The TOML file (``tune --variants-from``). A variant without ``name`` is called
        ``variant1``, ``variant2``, … by its place; nested tables are flattened to
        dotted keys.

    Returns
    -------
    list of (str, dict)
        Each variant's name and its dotted overrides, in file order.

    Raises
    ------
    ScenarioError
        When the file cannot be read or has no ``[[variant]]`` table.
    """
    path = Path(path)
    doc = read_toml(path, "--variants-from: file")
    tables = doc.get("variant")
    if not isinstance(tables, list) or not tables:
        raise ScenarioError(
            f"--variants-from: {path.name}: needs one or more variant tables (an array of tables 'variant')"
        )
    out = []
    for i, t in enumerate(tables):
        t = dict(t)
        name = str(t.pop("name", f"variant{i + 1}"))
        out.append((name, _flatten(t)))
    return out


def parse_weights(spec: str | None) -> dict[str, float]:
    """``tracking=1,gap=1,effort=0.01`` -> weights (missing names keep their defaults).

    Parameters
    ----------
    spec : str or None
        Comma-separated ``NAME=VALUE`` pairs (``--weights``), NAME one of
        :data:`WEIGHT_NAMES` and VALUE ≥ 0; None or empty gives the defaults
        (tracking 1, gap 1, effort 0.01).

    Returns
    -------
    dict of str to float
        A weight for each of :data:`WEIGHT_NAMES`.

    Raises
    ------
    ScenarioError
        On an unknown name, a value that is not a number or a negative value.
    """
    w = {"tracking": 1.0, "gap": 1.0, "effort": 0.01}
    if not spec:
        return w
    for item in spec.split(","):
        name, sep, val = item.partition("=")
        name = name.strip()
        if not sep or name not in WEIGHT_NAMES:
            raise ScenarioError(
                f"--weights: expected NAME=VALUE with NAME in {', '.join(WEIGHT_NAMES)}, got {item.strip()!r}"
            )
        try:
            w[name] = float(val)
        except ValueError:
            raise ScenarioError(f"--weights: {name}: not a number: {val!r}") from None
        if not w[name] >= 0:
            raise ScenarioError(f"--weights: {name}: must be >= 0, got {val}")
    return w


def headline(metrics: dict[str, Any]) -> dict[str, float]:
    """Means over robots / pairs of a :func:`platoonlab.metrics.summarize` result.

    Parameters
    ----------
    metrics : dict
        A run's summary, with its ``robots`` and ``pairs`` rows.

    Returns
    -------
    dict of str to float
        ``rms_x``, ``rms_y`` (m), ``chattering`` (N·m/s) and ``effort`` (N·m) averaged
        over the robots, and ``rms_gap`` (m) over the pairs (0 without pairs).
    """
    robots, pairs = metrics["robots"], metrics["pairs"]

    def mean(rows: list[dict[str, Any]], key: str) -> float:
        return float(sum(r[key] for r in rows) / len(rows)) if rows else 0.0

    return {
        "rms_x": mean(robots, "rms_x"),
        "rms_y": mean(robots, "rms_y"),
        "rms_gap": mean(pairs, "rms_gap"),
        "chattering": mean(robots, "chattering"),
        "effort": mean(robots, "effort"),
    }


def objective(head: dict[str, float], weights: dict[str, float], diverged: bool = False) -> float:
    """Tuning objective: w_t·mean(rms_x, rms_y) + w_g·rms_gap + w_e·effort (means over robots).

        J = w_t ½(rms_x + rms_y) + w_g rms_gap + w_e effort,

    or :data:`DIVERGED_PENALTY` for a diverged run.

    Parameters
    ----------
    head : dict of str to float
        Headline metrics of a run (:func:`headline`).
    weights : dict of str to float
        The weights w_t, w_g, w_e under ``tracking``, ``gap`` and ``effort``.
    diverged : bool, optional
        True when the run diverged.
    """
    if diverged:
        return DIVERGED_PENALTY
    tracking = 0.5 * (head["rms_x"] + head["rms_y"])
    return float(
        weights["tracking"] * tracking + weights["gap"] * head["rms_gap"] + weights["effort"] * head["effort"]
    )


def sweep_variants(path: Path) -> list[tuple[str, dict[str, Any]]]:
    """The distinct variants of a sweep file (see :func:`platoonlab.sweep.expand_variants`).

    Parameters
    ----------
    path : Path
        The sweep file (``tune --sweep``).

    Returns
    -------
    list of (str, dict)
        Each variant's name and its dotted overrides (the sweep's fixed values and the
        variant's factor values).
    """
    from platoonlab.sweep.expand import expand_variants

    return expand_variants(Path(path))

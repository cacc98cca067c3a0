"""Dotted paths into a scenario mapping (``arena.zones.Q3.mu``, ``platoon.overrides.0.payload``).

A part of a path is a table key, a list index, or the ``name`` of a list item (so
``arena.zones.Q3`` is the zone named ``Q3`` wherever it sits in the list).
"""

from __future__ import annotations

from typing import Any

from platoonlab.errors import ScenarioError


def _step(node: Any, part: str, done: str, full: str, label: str) -> tuple[Any, Any]:
    """The child of ``node`` named by ``part`` and the key or index that reaches it."""
    where = done or "(top level)"
    if isinstance(node, dict):
        if part not in node:
            raise ScenarioError(
                f"{label}.{full}: unknown key {part!r} at {where}; valid keys: {', '.join(sorted(node))}"
            )
        return node[part], part
    if isinstance(node, list):
        names = [item.get("name") for item in node if isinstance(item, dict) and "name" in item]
        if part in names:
            idx = names.index(part)
            return node[idx], idx
        if part.lstrip("-").isdigit():
            idx = int(part)
            if 0 <= idx < len(node):
                return node[idx], idx
            raise ScenarioError(f"{label}.{full}: index {idx} is out of range at {where} ({len(node)} items)")
        hint = f"names: {', '.join(map(str, names))}" if names else f"indices 0 … {len(node) - 1}"
        if not node:
            hint = "the list is empty"
        raise ScenarioError(f"{label}.{full}: no item {part!r} at {where}; {hint}")
    raise ScenarioError(f"{label}.{full}: {where} is a value, not a table or list; cannot go into {part!r}")


def resolve(data: dict[str, Any], path: str, label: str = "factors") -> tuple[Any, Any]:
    """Check that ``path`` names a settable value of ``data``; return (parent, key).

    Parameters
    ----------
    data : dict
        A scenario mapping (``Scenario.model_dump(mode="json")`` or a TOML table).
    path : str
        Dotted path such as ``arena.zones.Q3.mu``: table keys, list indices or item names.
    label : str
        Prefix of error messages: the sweep-file table the path came from
        (``factors``, ``fixed``).

    Returns
    -------
    (dict or list, str or int)
        The container holding the value and its key or index.

    Raises
    ------
    ScenarioError
        Naming the path, the failing level and the valid keys there.
    """
    parts = path.split(".")
    if not path or any(not p for p in parts):
        raise ScenarioError(f"{label}.{path}: not a dotted path such as 'arena.zones.Q3.mu'")
    node: Any = data
    parent: Any = None
    key: Any = None
    done: list[str] = []
    for part in parts:
        parent = node
        node, key = _step(node, part, ".".join(done), path, label)
        done.append(part)
    if isinstance(node, dict):
        raise ScenarioError(
            f"{label}.{path}: is a table, not a value; name one of its keys: {', '.join(sorted(node))}"
        )
    return parent, key


def get_path(data: dict[str, Any], path: str, label: str = "factors") -> Any:
    """The value at ``path``.

    Parameters
    ----------
    data : dict
        A scenario mapping.
    path : str
        Dotted path (see :func:`resolve`).
    label : str
        Prefix of error messages (the sweep-file table the path came from).
    """
    parent, key = resolve(data, path, label)
    return parent[key]


def set_path(data: dict[str, Any], path: str, value: Any, label: str = "factors") -> None:
    """Set the value at ``path`` in place (the path must exist, see :func:`resolve`).

    Parameters
    ----------
    data : dict
        A scenario mapping, changed in place.
    path : str
        Dotted path of an existing value (see :func:`resolve`).
    value : object
        The new value (not validated here; the scenario's validation checks it).
    label : str
        Prefix of error messages (the sweep-file table the path came from).
    """
    parent, key = resolve(data, path, label)
    parent[key] = value

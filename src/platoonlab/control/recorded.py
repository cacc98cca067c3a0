"""What a run folder records of its user laws, and reading the folder where they are missing.

A run of a user law (a plugin's ``type = "package.module:Name"``, or a type given to
``register_controller``) writes ``laws.json`` beside ``scenario.toml``: per controller its
type, the law's module and name, the SHA-256 of the law's source file, its parameters
(the scenario's table, and the packed ``p`` and ``z(0)``), its state names and adaptive
slots. A built-in law is named by the package's version and needs no record.

The commands that only read a run (``export``, ``render``, ``check-bounds``,
``pl.load_run``) read its scenario with ``load_scenario(..., recorded=True)``: a
controller whose type cannot be loaded in this process becomes a :class:`RecordedConfig`
(its table kept as it was, the record attached), so the folder can be shared and viewed
without the controller's source. Running such a controller needs the law; building it
raises one line that says so (docs/architecture.md).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, PrivateAttr

from platoonlab.errors import ScenarioError

#: The record of a run folder's user laws.
LAWS_FILE = "laws.json"
#: The key of pydantic's validation context that lets unavailable laws through (its value:
#: the records of ``laws.json`` by controller name).
OFFLINE = "recorded_laws"


class RecordedConfig(BaseModel):
    """The table of a controller whose law cannot be loaded here, kept as the run wrote it.

    Every key of the scenario's ``[controllers.NAME]`` is an attribute (``cfg.phi_v``); it
    dumps back to the same table.

    Parameters
    ----------
    type : str
        The controller's type (``package.module:Name``, an entry point or a registered name).
    **data : Any
        The table's other keys.
    """

    model_config = ConfigDict(extra="allow", frozen=True)
    type: str
    _reason: str = PrivateAttr("")
    _record: dict = PrivateAttr(default_factory=dict)

    def model_post_init(self, context: Any, /) -> None:
        """pydantic's hook after validation: nothing to add (the reason and record are set by
        :func:`offline`).

        Parameters
        ----------
        context : Any
            pydantic's validation context (unused).
        """

    @property
    def record(self) -> dict[str, Any]:
        """The controller's entry of ``laws.json`` ({} for a folder without one)."""
        return dict(self._record)

    def unavailable(self, name: str) -> ScenarioError:
        """The one-line error of a command that needs this controller's law.

        Parameters
        ----------
        name : str
            The controller's name in the scenario.
        """
        digest = self._record.get("source_sha256")
        where = (
            f"; the run recorded its source {self._record.get('source_file')} sha256 {digest[:12]}…"
            if (digest)
            else ""
        )
        return ScenarioError(
            f"controller {name!r}: this needs its law {self.type!r}, which cannot be loaded"
            f" here ({self._reason}){where}"
        )


def offline(kind: str, table: dict[str, Any], reason: str, record: dict[str, Any] | None) -> RecordedConfig:
    """A :class:`RecordedConfig` of ``table`` (a controller whose type failed to load).

    Parameters
    ----------
    kind : str
        The table's ``type``.
    table : dict
        The scenario's ``[controllers.NAME]`` table.
    reason : str
        Why the type could not be loaded (one line).
    record : dict or None
        The controller's entry of ``laws.json``, if the folder has one.
    """
    cfg = RecordedConfig.model_validate({**table, "type": kind})
    cfg._reason = reason
    cfg._record = dict(record or {})
    return cfg


def law_records(world: Any) -> dict[str, dict[str, Any]]:
    """The records of ``world``'s controllers that run a user law (none: {}).

    Parameters
    ----------
    world : CompiledScenario
        The scenario that ran.
    """
    from platoonlab.engine.jit import source_digest
    from platoonlab.engine.law_guard import is_user_law

    out: dict[str, dict[str, Any]] = {}
    for name, cfg in world.scenario.controllers.items():
        if isinstance(cfg, RecordedConfig):
            if cfg.record:
                out[name] = cfg.record
            continue
        c = world.controller(name)
        if not is_user_law(c.law):
            continue
        py = getattr(c.law, "py_func", c.law)
        code = getattr(py, "__code__", None)
        out[name] = {
            "type": c.kind,
            "law": f"{py.__module__}:{py.__qualname__}",
            "source_file": Path(code.co_filename).name if code else None,
            "source_sha256": source_digest(c.law),
            "config": cfg.model_dump(mode="json"),
            "params": c.params.tolist(),
            "state0": c.state0.tolist(),
            "state_names": list(c.state_names),
            "adaptive": list(c.adaptive),
        }
    return out


def write_laws(world: Any, folder: Path) -> None:
    """Write ``folder/laws.json`` when ``world`` runs a user law (see the module).

    Parameters
    ----------
    world : CompiledScenario
        The scenario that ran.
    folder : pathlib.Path
        The run folder being written.
    """
    records = law_records(world)
    if records:
        (Path(folder) / LAWS_FILE).write_text(json.dumps(records, indent=2) + "\n")


def read_laws(folder: Path | None) -> dict[str, dict[str, Any]]:
    """The records of ``folder/laws.json`` ({} without one, or when it cannot be read).

    Parameters
    ----------
    folder : pathlib.Path or None
        A run folder (None: no folder, {}).
    """
    path = Path(folder) / LAWS_FILE if folder is not None else None
    if path is None or not path.is_file():
        return {}
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    return {k: v for k, v in data.items() if isinstance(v, dict)} if isinstance(data, dict) else {}


def shape(world: Any, name: str) -> tuple[tuple[str, ...], tuple[int, ...]]:
    """The state names and adaptive slots of a controller, from its law or its record.

    What a reading command needs of a controller without running it.

    Parameters
    ----------
    world : CompiledScenario
        The run's scenario.
    name : str
        The controller.

    Raises
    ------
    ScenarioError
        The law cannot be loaded and the folder has no record of it.
    """
    cfg = world.scenario.controllers.get(name)
    if isinstance(cfg, RecordedConfig):
        rec = cfg.record
        if "state_names" not in rec:
            raise cfg.unavailable(name)
        return tuple(rec["state_names"]), tuple(int(i) for i in rec.get("adaptive", ()))
    c = world.controller(name)
    return tuple(c.state_names), tuple(c.adaptive)

"""Every validator bound, on the bound and one step inside, each side asserted.

The numeric bounds (gt / ge / lt / le) are collected from the pydantic schemas' own
metadata, so a bound added later is tested without editing this file. Each collected
bound must also match its entry in ``tests/data/schema_bounds.json`` (a ``>=`` turned
into ``>`` fails there); ``PYTHONPATH=src python tests/test_schema_bounds.py`` rewrites
that file after a deliberate change. The cross-field rules are listed below.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Annotated, Any, get_args, get_origin

import annotated_types as at
import pytest
from hostile import tiny_scenario
from pydantic import BaseModel, TypeAdapter, ValidationError

from platoonlab.control.base import CONTROLLER_TYPES
from platoonlab.errors import ScenarioError
from platoonlab.scenario import validate
from platoonlab.scenario.schema import SUBSTEPS_MAX, Scenario
from platoonlab.sweep.spec import Factor, SweepSpec

ROOTS: list[type[BaseModel]] = [Scenario, SweepSpec, Factor, *(t.config for t in CONTROLLER_TYPES.values())]


def _models(root: type[BaseModel]) -> list[type[BaseModel]]:
    seen: list[type[BaseModel]] = []
    todo = [root]
    while todo:
        m = todo.pop()
        if m in seen:
            continue
        seen.append(m)
        for info in m.model_fields.values():
            stack = [info.annotation]
            while stack:
                a = stack.pop()
                if isinstance(a, type) and issubclass(a, BaseModel):
                    todo.append(a)
                stack.extend(get_args(a))
    return seen


def _bounds(meta: list[Any]) -> list[tuple[str, float]]:
    out = []
    for m in meta:
        for kind in ("gt", "ge", "lt", "le"):
            v = getattr(m, kind, None)
            if isinstance(m, at.Interval | at.Gt | at.Ge | at.Lt | at.Le) and v is not None:
                out.append((kind, v))
    return out


def collect() -> list[tuple[str, Any, str, float]]:
    """(model.field, annotation with its metadata, kind, bound) of every numeric bound."""
    found = []
    models = {m for r in ROOTS for m in _models(r)}
    for model in sorted(models, key=lambda m: m.__name__):
        for name, info in model.model_fields.items():
            anns = [
                (
                    Annotated[info.annotation, *info.metadata] if info.metadata else info.annotation,
                    list(info.metadata),
                )
            ]
            stack = list(get_args(info.annotation))
            while stack:  # bounds inside unions / tuples, e.g. ``PosFloat | None``
                a = stack.pop()
                if get_origin(a) is Annotated:
                    anns.append((a, list(a.__metadata__)))
                else:
                    stack.extend(get_args(a))
            for ann, meta in anns:
                for kind, bound in _bounds(meta):
                    found.append((f"{model.__name__}.{name}", ann, kind, bound))
    return found


BOUNDS = collect()
PINNED = Path(__file__).parent / "data" / "schema_bounds.json"


def _table() -> dict[str, list[list[Any]]]:
    table: dict[str, list[list[Any]]] = {}
    for field, _, kind, bound in BOUNDS:
        table.setdefault(field, []).append([kind, bound])
    return {k: sorted(v) for k, v in sorted(table.items())}


def test_every_pinned_bound_is_unchanged() -> None:
    pinned = json.loads(PINNED.read_text())
    now = _table()
    changed = {f: (b, now.get(f)) for f, b in pinned.items() if now.get(f) != b}
    assert not changed, f"bounds changed (rerun this file as a script if deliberate): {changed}"


def test_the_schemas_have_the_bounds_we_expect() -> None:
    names = {b[0] for b in BOUNDS}
    assert len(BOUNDS) > 60, len(BOUNDS)
    for must in (
        "Timing.dt",
        "Timing.duration",
        "PathConfig.spacing",
        "PlatoonConfig.n_robots",
        "Communication.loss",
        "Slope.angle_deg",
        "SweepSpec.batch_size",
        "Stribeck.static_ratio",
    ):
        assert must in names, must


def _inside(kind: str, bound: float, integer: bool) -> float:
    """One step inside the accepted side of ``bound``."""
    if integer:
        return bound + 1 if kind in ("gt", "ge") else bound - 1
    return math.nextafter(bound, math.inf if kind in ("gt", "ge") else -math.inf)


def _outside(kind: str, bound: float, integer: bool) -> float:
    if integer:
        return bound - 1 if kind in ("gt", "ge") else bound + 1
    return math.nextafter(bound, -math.inf if kind in ("gt", "ge") else math.inf)


def _accepts(ann: Any, value: float) -> bool:
    adapter = TypeAdapter(ann)
    inner = get_args(ann)[0] if get_origin(ann) is Annotated else ann
    shape = get_origin(inner) is tuple
    try:
        adapter.validate_python((value, value) if shape else value)
        return True
    except ValidationError:
        return False


@pytest.mark.parametrize(
    ("field", "ann", "kind", "bound"), BOUNDS, ids=[f"{b[0]}-{b[2]}{b[3]}" for b in BOUNDS]
)
def test_each_bound_on_and_one_step_inside(field: str, ann: Any, kind: str, bound: float) -> None:
    integer = (
        isinstance(bound, int)
        and _accepts(ann, int(_inside(kind, bound, True)))
        and not _accepts(ann, float(_inside(kind, bound, True)) + 0.5)
    )
    on_bound_ok = kind in ("ge", "le")
    assert _accepts(ann, bound) is on_bound_ok, f"{field} {kind} {bound}: on the bound"
    assert _accepts(ann, _inside(kind, bound, integer)), f"{field} {kind} {bound}: one step inside"
    assert not _accepts(ann, _outside(kind, bound, integer)), f"{field} {kind} {bound}: one step outside"


# ---------------------------------------------------------------- cross-field rules


def _valid(data: dict[str, Any]) -> bool:
    try:
        validate(data)
        return True
    except ScenarioError:
        return False


def test_steady_after_below_duration() -> None:
    d = tiny_scenario(duration=1.0)
    assert not _valid(d | {"timing": d["timing"] | {"steady_after": 1.0}})
    assert _valid(d | {"timing": d["timing"] | {"steady_after": math.nextafter(1.0, 0)}})


def test_control_period_a_whole_multiple_of_dt_and_at_most_substeps_max() -> None:
    d = tiny_scenario(duration=10.0, steady_after=1.0)
    t = d["timing"]
    for steps, ok in ((SUBSTEPS_MAX, True), (SUBSTEPS_MAX + 1, False)):
        period = 1e-5 * steps
        timing = t | {"dt": 1e-5, "control_period": period, "duration": 10 * period}
        assert _valid(d | {"timing": timing}) is ok, steps
    assert _valid(d | {"timing": t | {"dt": 0.001, "control_period": 0.01}})
    assert not _valid(d | {"timing": t | {"dt": 0.001, "control_period": 0.0105}})
    assert not _valid(d | {"timing": t | {"dt": 0.01, "control_period": 0.005}})  # fewer than one step


def test_duration_a_whole_multiple_of_the_control_period() -> None:
    d = tiny_scenario()
    assert _valid(d | {"timing": d["timing"] | {"duration": 0.05}})
    assert not _valid(d | {"timing": d["timing"] | {"duration": 0.055}})


def test_region_and_zone_max_above_min() -> None:
    d = tiny_scenario()
    z = d["arena"]["zones"][0]
    lo = z["x"][0]
    d["arena"]["zones"][0] = z | {"x": [lo, lo]}
    assert not _valid(d)
    d["arena"]["zones"][0] = z | {"x": [lo, math.nextafter(lo, math.inf)]}
    assert _valid(d)


def test_bump_height_at_most_its_radius() -> None:
    d = tiny_scenario()
    d["arena"]["bumps"] = [{"center": [0, 0], "radius": 0.5, "height": 0.5}]
    assert _valid(d)
    d["arena"]["bumps"][0]["height"] = math.nextafter(0.5, 1)
    assert not _valid(d)


def test_wet_patch_end_not_before_start() -> None:
    d = tiny_scenario()
    d["arena"]["wet_patches"] = [{"x": [0, 1], "y": [0, 1], "t_start": 1.0, "t_end": 1.0}]
    assert _valid(d)
    d["arena"]["wet_patches"][0]["t_end"] = math.nextafter(1.0, 0)
    assert not _valid(d)


def test_rough_wavelength_max_not_below_min() -> None:
    d = tiny_scenario()
    d["arena"]["rough"] = {"amplitude": 0.001, "wavelength": [1.0, 1.0]}
    assert _valid(d)
    d["arena"]["rough"]["wavelength"] = [1.0, math.nextafter(1.0, 0)]
    assert not _valid(d)


def test_robot_indices_below_n_robots() -> None:
    d = tiny_scenario()
    n = d["platoon"]["n_robots"]
    for key, item in (("overrides", {"payload": 0.1}), ("payload_events", {"at": 0.0, "delta_mass": 0.1})):
        d2 = tiny_scenario()
        d2["platoon"][key] = [item | {"index" if key == "overrides" else "robot": n - 1}]
        assert _valid(d2), key
        d2["platoon"][key] = [item | {"index" if key == "overrides" else "robot": n}]
        assert not _valid(d2), key
    d["platoon"]["names"] = ["a"] * (n - 1)
    assert not _valid(d)


def test_factor_distribution_high_above_low() -> None:
    ok = {"dist": "uniform", "low": 0.0, "high": math.nextafter(0.0, 1), "n": 1}
    Factor.model_validate(ok)
    with pytest.raises(ValidationError):
        Factor.model_validate(ok | {"high": 0.0})
    Factor.model_validate({"dist": "loguniform", "low": 5e-324, "high": 1.0, "n": 1})
    with pytest.raises(ValidationError):
        Factor.model_validate({"dist": "loguniform", "low": 0.0, "high": 1.0, "n": 1})


if __name__ == "__main__":
    PINNED.write_text(json.dumps(_table(), indent=1) + "\n")
    print(f"wrote {PINNED} ({len(BOUNDS)} bounds)", file=sys.stderr)

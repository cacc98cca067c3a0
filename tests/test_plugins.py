"""Compiled controller plugins named by ``type = "package.module:Name"``: the CLI runs
them (run, sweep, tune); bad plugins are refused with one line and exit 2."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest
from conftest import cli_exit

from platoonlab.scenario.load import builtin, to_toml, validate

PLUGIN = """
import numpy as np
from numba import njit
from pydantic import BaseModel, Field
from platoonlab.control.base import ControllerPlugin

class Gains(BaseModel):
    kv: float = Field(20.0, gt=0)
    kw: float = Field(2.0, gt=0)

@njit(cache=False)
def pd_law(p, z, inp, dt, out):
    out[0] = -p[0] * inp[0]
    out[1] = -p[1] * inp[1]
    z[0] += abs(inp[0]) * dt

@njit
def three_args(p, z, inp):
    pass

@njit
def untypable(p, z, inp, dt, out):
    out[0] = p.no_such_attribute

Mine = ControllerPlugin(law=pd_law, config=Gains, pack=lambda c: ([c.kv, c.kw], [0.0]),
                        state_names=("abs_int_ev",))
Wrong = ControllerPlugin(law=three_args, config=Gains, pack=lambda c: ([c.kv, c.kw], [0.0]))
NotAPlugin = 3
Broken = ControllerPlugin(law=untypable, config=Gains, pack=lambda c: ([c.kv], []))
"""


def _scenario(ctrl: dict) -> dict:
    d = builtin("paper-short").model_dump(mode="json", exclude_none=True)
    d["name"] = "plugin-test"
    d["timing"].update(duration=1.0, steady_after=0.5)
    d["controllers"] = {"mine": ctrl}
    return d


@pytest.fixture
def plugin_dir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    mod = tmp_path / "plug_h" / "myctl_mod.py"
    mod.parent.mkdir()
    mod.write_text(PLUGIN)
    monkeypatch.syspath_prepend(str(mod.parent))
    sys.modules.pop("myctl_mod", None)
    return tmp_path


def test_plugin_runs_with_run_sweep_and_tune(plugin_dir: Path) -> None:
    scen = plugin_dir / "scen.toml"
    scen.write_text(to_toml(validate(_scenario({"type": "myctl_mod:Mine", "kv": 25.0}))))
    out = plugin_dir / "run"
    assert cli_exit("run", str(scen), "--out", str(out), "--no-figures") == 0
    m = json.loads((out / "metrics.json").read_text())["controllers"]["mine"]
    assert m["robots"][0]["rms_x"] > 0.0  # a real run of the plugin's law
    assert 'type = "myctl_mod:Mine"' in (out / "scenario.toml").read_text()

    sweep = plugin_dir / "sweep.toml"
    sweep.write_text(
        'base = "scen.toml"\nbatch_size = 2\n[factors."controllers.mine.kv"]\nvalues = [10.0, 40.0]\n'
    )
    assert cli_exit("sweep", str(sweep), "--serial", "--out", str(plugin_dir / "sw")) == 0
    assert any((plugin_dir / "sw").rglob("*.parquet"))
    import platoonlab as pl

    swept = pl.load_run(plugin_dir / "sw")
    assert swept.kind == "sweep" and swept.frame is not None and len(swept.frame) == 2
    assert pl.load_run(out).kind == "run"

    study = plugin_dir / "study"
    code = cli_exit(
        "tune",
        str(scen),
        "-n",
        "2",
        "-c",
        "mine",
        "--param",
        "kv=5:50",
        "--batch",
        "2",
        "--study",
        str(study),
    )
    assert code == 0 and study.exists()


@pytest.mark.parametrize(
    ("ctrl", "expected"),
    [
        ({"type": "no_such_mod:X"}, "controllers.mine.type: cannot import the module 'no_such_mod'"),
        ({"type": "myctl_mod:Missing"}, "the module 'myctl_mod' has no attribute 'Missing'"),
        ({"type": "myctl_mod:NotAPlugin"}, "is a int, not a platoonlab ControllerPlugin"),
        ({"type": "myctl_mod:Wrong"}, "the law takes 3 arguments, expected law(p, z, inp, dt, out)"),
        ({"type": "myctl_mod:Broken"}, "controllers.mine: myctl_mod:Broken: the law fails on a first call"),
        ({"type": "myctl_mod:Mine", "kv": -1.0}, "controllers.mine.kv"),
        ({"type": "myctl_mod:Mine", "kvv": 1.0}, "controllers.mine.kvv"),
        ({"type": "mine"}, "controllers.mine.type: unknown 'mine'"),
    ],
)
def test_bad_plugin_one_line_exit_2(
    plugin_dir: Path, capsys: pytest.CaptureFixture[str], ctrl: dict, expected: str
) -> None:
    import tomli_w

    scen = plugin_dir / "bad.toml"
    scen.write_text(tomli_w.dumps(_scenario(ctrl)))
    out = plugin_dir / "out"
    assert cli_exit("run", str(scen), "--out", str(out), "--no-figures") == 2
    err = capsys.readouterr().err.strip()
    assert expected in err and len(err.splitlines()) == 1, err
    assert not out.exists()


def test_entry_point_names_a_plugin(plugin_dir: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """``type = "pd_ep"`` resolves through the entry-point group to the module's plugin."""
    import importlib.metadata as md

    from platoonlab.control import plugins
    from platoonlab.control.base import CONTROLLER_TYPES

    ep = md.EntryPoint(name="pd_ep", value="myctl_mod:Mine", group=plugins.ENTRY_POINT_GROUP)
    real = md.entry_points
    monkeypatch.setattr(md, "entry_points", lambda **kw: [ep] if kw.get("group") == ep.group else real(**kw))
    monkeypatch.delitem(CONTROLLER_TYPES, "pd_ep", raising=False)
    sc = validate(_scenario({"type": "pd_ep", "kw": 3.0}))
    assert sc.controllers["mine"].kw == 3.0 and CONTROLLER_TYPES["pd_ep"].plugin
    dict.pop(CONTROLLER_TYPES, "pd_ep")

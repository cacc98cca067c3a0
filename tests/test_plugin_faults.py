"""User laws that fail: one line naming the law, what failed and where (exit 2), never a
traceback; a law writing past its state is refused; ``register_controller`` takes a plain
pydantic config."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np
import pytest
import tomli_w
from conftest import cli_exit
from numba import njit
from pydantic import BaseModel

from platoonlab.control.base import CONTROLLER_TYPES, DynamicController, build_controller
from platoonlab.errors import LawFailed, ScenarioError
from platoonlab.scenario.load import builtin, validate

PLUGIN = """
import numpy as np
from numba import njit
from pydantic import BaseModel
from platoonlab.control.base import ControllerPlugin

class Mode(BaseModel):
    mode: int = 0

@njit(cache=False)
def faulty_law(p, z, inp, dt, out):
    out[0] = -20.0 * inp[0]
    out[1] = -2.0 * inp[1]
    z[0] += dt
    if p[0] == 5.0:  # makes an array at every call
        buf = np.zeros(2)
        buf[1] = -20.0 * inp[0]
        out[0] = buf[1]
    if z[0] > 0.25:
        if p[0] == 1.0:
            raise ValueError("gain schedule out of range")
        elif p[0] == 2.0:
            z[40] = 1.0
        elif p[0] == 3.0:
            z[3] = 1.0
        elif p[0] == 4.0:
            raise ValueError("gain", z[0])

@njit(cache=False)
def overrun_law(p, z, inp, dt, out):
    out[0] = -20.0 * inp[0]
    z[9] = 1.0

Faulty = ControllerPlugin(law=faulty_law, config=Mode, pack=lambda c: ([float(c.mode)], [0.0]),
                          state_names=("t_run",))
Overrun = ControllerPlugin(law=overrun_law, config=Mode, pack=lambda c: ([0.0], [0.0]))
"""


def _run_api(scen: Path) -> None:
    """Run the scenario's controller ``mine`` through the API (no CLI)."""
    import platoonlab as pl

    pl.run(pl.load_scenario(scen), controllers=["mine"])


def _scenario(ctrl: dict) -> dict:
    d = builtin("paper-short").model_dump(mode="json", exclude_none=True)
    d["name"] = "law-faults"
    d["timing"].update(duration=0.6, steady_after=0.3)
    d["controllers"] = {"mine": ctrl}
    return d


@pytest.fixture
def plugin_dir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    mod = tmp_path / "plug_f" / "faulty_mod.py"
    mod.parent.mkdir()
    mod.write_text(PLUGIN)
    monkeypatch.syspath_prepend(str(mod.parent))
    sys.modules.pop("faulty_mod", None)
    return tmp_path


@pytest.mark.parametrize(
    ("mode", "expected"),
    [
        (
            1,
            r"controller 'mine' \(law faulty_mod:Faulty\) raised ValueError: gain schedule out of range"
            r" at \w+, t = 0\.2[0-9]0 s$",
        ),
        (
            2,
            r"controller 'mine' \(law faulty_mod:Faulty\) raised IndexError: index is out of bounds"
            r" \(an index past one of the law's arrays, of lengths z 1, p 1, inp 8, out 6\)"
            r" at \w+, t = 0\.2[0-9]0 s$",
        ),
        (
            3,
            r"controller 'mine' \(law faulty_mod:Faulty\) wrote z\[3\] \(robot1\), past its state of"
            r" length 1",
        ),
    ],
)
def test_law_failing_in_a_run_is_one_line(
    plugin_dir: Path, capsys: pytest.CaptureFixture[str], mode: int, expected: str
) -> None:
    """Raised, indexed past its arrays, wrote past its state: exit 2 and one line, nothing written."""
    scen = plugin_dir / "faulty.toml"
    scen.write_text(tomli_w.dumps(_scenario({"type": "faulty_mod:Faulty", "mode": mode})))
    out = plugin_dir / "out"
    code = cli_exit("run", str(scen), "-c", "mine", "--out", str(out), "--no-figures")
    err = capsys.readouterr().err.strip().splitlines()
    errors = [ln for ln in err if ln.startswith("error:")]
    assert code == 2 and len(errors) == 1 and "Traceback" not in "\n".join(err), err
    assert re.search(expected, errors[0]), errors[0]
    assert not out.exists()


@pytest.mark.parametrize(("engine", "module"), [("mujoco", "mujoco"), ("dart", "dartpy")])
def test_law_failing_on_the_other_engines_is_one_line(
    plugin_dir: Path, capsys: pytest.CaptureFixture[str], engine: str, module: str
) -> None:
    pytest.importorskip(module)
    scen = plugin_dir / "faulty.toml"
    scen.write_text(tomli_w.dumps(_scenario({"type": "faulty_mod:Faulty", "mode": 1})))
    code = cli_exit(
        "run", str(scen), "-c", "mine", "--engine", engine, "--out", str(plugin_dir / "o"), "--no-figures"
    )
    err = [ln for ln in capsys.readouterr().err.strip().splitlines() if ln.startswith("error:")]
    assert code == 2 and len(err) == 1, err
    assert "raised ValueError: gain schedule out of range at robot1, t = 0.240 s" in err[0], err


def test_law_that_makes_arrays_or_raises_with_values_runs(plugin_dir: Path) -> None:
    """The kernel's copy of a user law keeps numba's runtime: a law may make arrays (and
    raise with run-time values), as the plugin's own dispatcher allows on its first call."""
    scen = plugin_dir / "alloc.toml"
    # One law for every mode, so that the suite compiles one kernel for them.
    scen.write_text(tomli_w.dumps(_scenario({"type": "faulty_mod:Faulty", "mode": 5})))
    assert cli_exit("run", str(scen), "-c", "mine", "--out", str(plugin_dir / "out"), "--no-figures") == 0
    scen.write_text(tomli_w.dumps(_scenario({"type": "faulty_mod:Faulty", "mode": 4})))
    with pytest.raises(LawFailed, match=r"raised ValueError: \('gain', 0\.2[0-9]*\) at robot1, t = 0\.240 s"):
        _run_api(scen)


def test_compile_error_of_a_user_law_is_one_line() -> None:
    """What numba raises when a user law cannot be compiled into the kernel: its useful line."""
    from numba.core.errors import TypingError

    from platoonlab.engine.law_guard import failure

    ctrl = DynamicController("mine", "faulty_mod:Faulty", _pd_law, np.zeros(2), np.zeros(1), ("i",))
    exc = TypingError(
        "Failed in nopython mode pipeline (step: nopython frontend)\n"
        "No implementation of function Function(<built-in function zeros>) found\n"
        "During: typing of call at faulty_mod.py (12)"
    )
    err = failure(exc, [ctrl], [["robot1"]], np.zeros((1, 3), dtype=np.int64), 0.01)
    assert str(err) == (
        "controller 'mine' (law faulty_mod:Faulty): cannot be compiled into the engine: No"
        " implementation of function Function(<built-in function zeros>) found"
    )


def test_law_writing_past_its_state_on_a_first_call(plugin_dir: Path) -> None:
    with pytest.raises(
        ScenarioError,
        match=r"controllers\.mine: faulty_mod:Overrun: the law writes z\[9\],"
        r" past its state of length 1",
    ):
        validate(_scenario({"type": "faulty_mod:Overrun"}))


@njit(cache=False)
def _pd_law(p: np.ndarray, z: np.ndarray, inp: np.ndarray, dt: float, out: np.ndarray) -> None:
    out[0] = -p[0] * inp[0]
    out[1] = -p[1] * inp[1]


class PDConfig(BaseModel):
    """A plain pydantic config: no ``type`` field."""

    kv: float = 20.0
    kw: float = 2.0


def test_register_controller_with_a_plain_config() -> None:
    import platoonlab as pl

    def build(name: str, c: PDConfig) -> DynamicController:
        assert isinstance(c, PDConfig)
        return DynamicController(name, c.type, _pd_law, np.array([c.kv, c.kw]), np.zeros(0), ())

    pl.register_controller("pd_plain", PDConfig, build, "PD on the speed errors")
    try:
        sc = validate(_scenario({"type": "pd_plain", "kv": 30.0}))
        cfg = sc.controllers["mine"]
        assert cfg.type == "pd_plain" and cfg.kv == 30.0
        ctrl = build_controller("mine", cfg)
        assert ctrl.kind == "pd_plain" and ctrl.params.tolist() == [30.0, 2.0]
        with pytest.raises(ScenarioError, match="controllers.mine.kvv"):
            validate(_scenario({"type": "pd_plain", "kvv": 1.0}))
    finally:
        dict.pop(CONTROLLER_TYPES, "pd_plain", None)

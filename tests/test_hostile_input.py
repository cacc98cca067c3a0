"""Broken and hostile input files: one short error line, exit 2, nothing written."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest
from hostile import invoke, tiny_scenario, tree, write_toml

from platoonlab.budget import LEMNISCATE_LENGTH, check_scenario
from platoonlab.errors import ScenarioError
from platoonlab.input_files import MAX_DEPTH, read_toml
from platoonlab.platoon import path as paths
from platoonlab.scenario import builtin, validate
from platoonlab.validation import MAX_ERRORS, NAME_MAX


def bad_run(
    tmp_path: Path,
    capsys: Any,
    data: dict[str, Any] | None = None,
    *,
    text: bytes | None = None,
    extra: list[str] | None = None,
) -> str:
    """Run a broken scenario: exit 2, one line naming the problem, nothing written."""
    f = tmp_path / "s.toml"
    if text is not None:
        f.write_bytes(text)
    else:
        write_toml(f, data or {})
    before = tree(tmp_path)
    rc, out, err = invoke(["run", f, "--out", tmp_path / "o", "--no-figures", *(extra or [])], capsys)
    assert rc == 2, (rc, out, err)
    assert "Traceback" not in err and err.startswith("error: ") and err.count("\n") == 1, err
    assert tree(tmp_path) == before  # nothing written, not even the output's parent or a lock
    return err


def test_non_utf8_bytes(tmp_path: Path, capsys: Any) -> None:
    err = bad_run(tmp_path, capsys, text=b'name = "x"\n\n[timing]\ndt = 0.001 # \xff\xfe\n')
    assert "not UTF-8 text (byte 0xff on line 4)" in err


@pytest.mark.parametrize("depth", [MAX_DEPTH + 1, 300, 3000])
def test_deep_nesting(tmp_path: Path, capsys: Any, depth: int) -> None:
    text = ("description = " + "[" * depth + "]" * depth + "\n").encode()
    assert "nested deeper than 32 levels" in bad_run(tmp_path, capsys, text=text)


def test_nesting_on_the_limit_reaches_the_schema(tmp_path: Path) -> None:
    f = tmp_path / "s.toml"
    f.write_text("x = " + "[" * MAX_DEPTH + "]" * MAX_DEPTH + "\n")
    assert read_toml(f, "scenario file") == {"x": eval("[" * MAX_DEPTH + "]" * MAX_DEPTH)}
    f.write_text("x = " + "[" * (MAX_DEPTH + 1) + "]" * (MAX_DEPTH + 1) + "\n")
    with pytest.raises(ScenarioError, match="deeper than"):
        read_toml(f, "scenario file")


@pytest.mark.parametrize(
    ("where", "value", "expected"),
    [
        ("controllers", ["pid"], "controllers: must be a table"),
        ("controllers.proposed", [1, 2], "controllers.proposed: must be a table with a 'type' key"),
        (
            "controllers.proposed.type",
            ["proposed_asmc"],
            "controllers.proposed.type: unknown ['proposed_asmc']",
        ),
        ("controllers.proposed.type", {"a": 1}, "controllers.proposed.type: unknown {'a': 1}"),
        ("timing", [1, 2], "timing: Input should be a valid dictionary"),
        ("platoon.names", {"a": "b"}, "platoon.names: Input should be a valid list"),
        ("platoon.n_robots", math.inf, "platoon.n_robots: Input should be a finite number"),
        ("seed", 1e300, "seed: Unable to parse input string as an integer"),
        ("communication", {"delay": math.inf}, "communication.delay: Input should be a finite number"),
        ("timing.duration", 1e308, "timing.duration: Input should be less than or equal to 1000000"),
        ("timing.dt", 1e-300, "timing.dt: Input should be greater than or equal to 1e-06"),
        ("path.spacing", 1e-9, "path.spacing: Input should be greater than or equal to 0.0001"),
        ("path.alpha", 1e6, "path.alpha: Input should be less than or equal to 100000"),
        ("arena.zones", "Q1", "arena.zones: Input should be a valid list"),
    ],
)
def test_wrong_types_and_numbers_that_do_not_fit(
    tmp_path: Path, capsys: Any, where: str, value: Any, expected: str
) -> None:
    data = tiny_scenario()
    *parents, leaf = where.split(".")
    node = data
    for p in parents:
        node = node.setdefault(p, {})
    node[leaf] = value
    err = bad_run(tmp_path, capsys, data)
    assert expected.replace("1e-06", "0.000001") in err, err


def test_many_errors_are_cut_to_a_few(tmp_path: Path, capsys: Any) -> None:
    data = tiny_scenario()
    data["platoon"]["names"] = ["x" * 300] * data["platoon"]["n_robots"]
    for z in data["arena"]["zones"]:
        z["mu"] = "high" * 500
    err = bad_run(tmp_path, capsys, data)
    assert err.count("; ") == MAX_ERRORS and err.rstrip().endswith(" more")
    assert len(err) < 800, len(err)
    more = int(err.rsplit("and ", 1)[1].split()[0])
    assert more == 3 + len(data["arena"]["zones"]) - MAX_ERRORS


@pytest.mark.parametrize(
    "name",
    [
        "../../escaped",
        "/etc/passwd",
        "a/b",
        "[red]x[/red]",
        "x" * (NAME_MAX + 1),
        "",
        ".",
        "..",
        "-rf",
        "a b",
        "tab\tname",
        "semi;colon",
    ],
)
def test_names_that_cannot_be_file_names(tmp_path: Path, capsys: Any, name: str) -> None:
    for field in ("robot", "zone", "controller"):
        data = tiny_scenario()
        if field == "robot":
            data["platoon"]["names"] = [name, "b", "c"]
        elif field == "zone":
            data["arena"]["zones"][0]["name"] = name
        else:
            data["controllers"] = {name: data["controllers"]["proposed"]}
        err = bad_run(tmp_path, capsys, data)
        assert "a controller name must be" in err or "a name must be" in err, err


def test_names_on_the_pattern_bounds_are_accepted() -> None:
    data = tiny_scenario()
    data["platoon"]["names"] = ["x" * NAME_MAX, "_b", "Робот-3"]
    assert validate(data).platoon.robot_names()[2] == "Робот-3"
    data["platoon"]["names"][0] += "x"
    with pytest.raises(ScenarioError, match=r"platoon\.names\.0: a name must be"):
        validate(data)


@pytest.mark.parametrize("field", ["robot", "zone", "wet"])
def test_duplicate_names_are_refused(tmp_path: Path, capsys: Any, field: str) -> None:
    data = tiny_scenario()
    if field == "robot":
        data["platoon"]["names"] = ["same", "same", "same"]
        expected = "platoon.names: must be unique, repeated: ['same']"
    elif field == "zone":
        data["arena"]["zones"][1]["name"] = data["arena"]["zones"][0]["name"]
        expected = "arena.zones: names must be unique"
    else:
        data["arena"]["wet_patches"] = [{"x": [0, 1], "y": [0, 1]}, {"x": [2, 3], "y": [0, 1]}]
        expected = "arena.wet_patches: names must be unique, repeated: ['wet']"
    assert expected in bad_run(tmp_path, capsys, data)


def test_non_latin_robot_names_run_and_name_their_figures(tmp_path: Path, capsys: Any) -> None:
    data = tiny_scenario()
    data["platoon"]["names"] = ["Робот1", "Ρομπότ2", "robot3"]
    f = write_toml(tmp_path / "s.toml", data)
    rc, _, err = invoke(["run", f, "--out", tmp_path / "o", "-c", "proposed"], capsys)
    assert rc == 0, err
    figs = {p.name for p in (tmp_path / "o" / "figures").iterdir()}
    assert {"trajectory_Робот1.png", "tracking_error_Ρομπότ2.png"} <= figs


def test_a_file_name_cannot_escape_the_default_folder(
    tmp_path: Path, capsys: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "...toml").write_text("")
    rc, _, err = invoke(["run", "...toml"], capsys)
    assert rc == 2 and "--out: needed" in err
    assert tree(tmp_path) == {"...toml"}


def test_csv_path_files_go_through_the_same_loader(tmp_path: Path, capsys: Any) -> None:
    (tmp_path / "p.csv").write_bytes(b"x,y\n0,0\n1,\xff\n")
    data = tiny_scenario()
    data["path"] = {"kind": "csv", "file": "p.csv", "closed": False}
    data["platoon"]["start_s"] = 0.0
    err = bad_run(tmp_path, capsys, data)
    assert "path.file: 'p.csv': not UTF-8 text (byte 0xff on line 3)" in err
    (tmp_path / "p.csv").write_text("0,0\n1e300,0\n")
    assert "needs about" in bad_run(tmp_path, capsys, data)


# ---------------------------------------------------------------- resource budget


def test_path_points_over_the_budget_are_refused_before_any_work(tmp_path: Path, capsys: Any) -> None:
    data = tiny_scenario()
    data["path"].update(alpha=1e5, spacing=1e-4)  # 7.4e9 points
    err = bad_run(tmp_path, capsys, data)
    assert "path: a path of 7.416e+05 m sampled every 0.0001 m" in err and "--memory-budget" in err


def test_log_size_over_the_budget_and_the_override(tmp_path: Path, capsys: Any) -> None:
    data = tiny_scenario(duration=1e5, dt=0.001, control_period=0.001)  # 1e8 samples × 3 × 31
    err = bad_run(tmp_path, capsys, data)
    assert "timing.duration: 1 run(s) of 100000 s logged every 0.001 s for 3 robots" in err
    assert "needs about 208 GiB of memory, over the budget of 4 GiB" in err
    # The same estimate decides both sides of the budget.
    need = (1e5 / 1e-3 + 1) * 3 * 31 * 24 + 3 * 8 * 256
    s = validate(data | {"timing": data["timing"] | {"duration": 10.0}})
    check_scenario(s)  # small: passes
    big = builtin("paper-short").model_copy(deep=True)
    big.timing.duration = 1e5
    big.timing.control_period = 0.001
    big.timing.dt = 0.001
    import os

    os.environ["PLATOONLAB_MEMORY_BUDGET"] = str(int(need))
    try:
        check_scenario(big)
        os.environ["PLATOONLAB_MEMORY_BUDGET"] = str(int(need) - 1)
        with pytest.raises(ScenarioError, match="over the budget"):
            check_scenario(big)
    finally:
        del os.environ["PLATOONLAB_MEMORY_BUDGET"]
    rc, _, err2 = invoke(["--memory-budget", "1KiB", "run", "paper-short", "--out", tmp_path / "o"], capsys)
    assert rc == 2 and "over the budget of 9.54e-07 GiB" in err2, err2
    rc, _, err3 = invoke(["--memory-budget", "lots", "scenario", "list"], capsys)
    assert rc == 2 and "--memory-budget: a size such as 8GiB" in err3


def test_the_lemniscate_length_estimate_is_the_built_path() -> None:
    assert paths.lemniscate(10.0, 0.05).length == pytest.approx(LEMNISCATE_LENGTH * 10.0, rel=1e-6)


def test_sweep_grid_and_batch_bounds(tmp_path: Path, capsys: Any) -> None:
    f = tmp_path / "sw.toml"
    f.write_text('base = "paper-short"\n[factors."platoon.gap"]\nlinspace = [1.0, 1.2, 1000000000000]\n')
    rc, _, err = invoke(["sweep", f, "--serial", "--out", tmp_path / "o"], capsys)
    assert rc == 2 and "factors: the grid has 1e+12 variants, over the limit of 200000" in err, err
    rc, _, err = invoke(["--max-runs", "2", "sweep", f, "--serial", "--out", tmp_path / "o"], capsys)
    assert rc == 2 and "over the limit of 2;" in err
    f.write_text(
        'base = "paper-short"\nbatch_size = 100000\ntimeseries = true\n[fixed]\n"timing.duration" = 5000.0\n'
    )
    rc, _, err = invoke(["sweep", f, "--serial", "--out", tmp_path / "o"], capsys)
    assert rc == 2 and "batch_size: a batch of 100000 worlds of 3 robots with time series" in err, err
    assert not (tmp_path / "o").exists()


# ---------------------------------------------------------------- built-in names


def test_a_folder_never_shadows_a_builtin(
    tmp_path: Path, capsys: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    args = ["run", "paper-short", "--out", "paper-short", "--no-figures", "-c", "proposed"]
    rc, _, err = invoke(args, capsys)
    assert rc == 0, err
    rc, _, err = invoke(args, capsys)  # now ./paper-short is the output folder
    assert rc == 0, err
    assert "note: scenario 'paper-short': using the built-in; ./paper-short is a folder" in err


def test_a_file_of_a_builtin_name_is_taken_with_a_note(
    tmp_path: Path, capsys: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    data = tiny_scenario()
    data["name"] = "from-file"
    write_toml(tmp_path / "paper-short", data)
    rc, _, err = invoke(["run", "paper-short", "--out", "o", "--no-figures", "-c", "proposed"], capsys)
    assert rc == 0, err
    assert "using the file ./paper-short, not the built-in" in err
    assert 'name = "from-file"' in (tmp_path / "o" / "scenario.toml").read_text()


def test_a_sweep_base_is_not_shadowed_by_a_folder(tmp_path: Path, capsys: Any) -> None:
    (tmp_path / "paper-short").mkdir()
    f = tmp_path / "sw.toml"
    f.write_text(
        'base = "paper-short"\ncontrollers = ["proposed"]\n'
        '[fixed]\n"timing.duration" = 0.05\n"timing.steady_after" = 0.02\n'
    )
    rc, _, err = invoke(["sweep", f, "--serial", "--out", tmp_path / "o"], capsys)
    assert rc == 0, err
    assert "base 'paper-short': using the built-in" in err

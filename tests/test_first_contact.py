"""What a new user meets first: help texts that say what they mean, notes that never crash."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

from typer.testing import CliRunner

from platoonlab.cli import app
from platoonlab.pipeline import _scheme_notes
from platoonlab.scenario import builtin
from platoonlab.scenario.compile import compile_scenario

ROOT = Path(__file__).resolve().parents[1]


def _help(*cmd: str) -> str:
    res = CliRunner().invoke(app, [*cmd, "--help"], terminal_width=200)
    assert res.exit_code == 0
    return " ".join(res.output.split())


def test_check_bounds_help_names_the_uncertainty_table() -> None:
    assert "the scenario's [uncertainty] set" in _help("check-bounds")


def test_tune_force_names_the_option_tune_has() -> None:
    text = _help("tune")
    assert "existing --study folder" in text and "--out folder" not in text


def test_scheme_notes_survive_a_string_stability_without_growth() -> None:
    world = compile_scenario(builtin("paper-short"))
    ss = {"worst_l2_gain": 1.2, "worst_follower": "robot3", "growth": None, "verdict": "string unstable"}
    exp = SimpleNamespace(
        world=world,
        metrics={"string_stability": {"standard": ss}, "runs": {"standard": {"status": "diverged"}}},
    )
    notes = _scheme_notes(exp)  # type: ignore[arg-type]
    assert notes[-1] == (
        "standard: string unstable (worst l2 gain 1.200 at robot3, last/first pair RMS gap —, diverged)"
    )


def test_examples_cite_only_what_users_have() -> None:
    design = "DESIGN" + ".md"  # a file of the project's authors, not of its users
    for f in (ROOT / "examples").iterdir():
        assert design not in f.read_text(errors="ignore"), f.name


def test_out_under_a_file_or_where_no_folder_can_be_made_is_one_line(tmp_path: Path, capsys) -> None:  # noqa: ANN001
    from conftest import cli_exit

    afile = tmp_path / "afile"
    afile.write_text("mine")
    for out, words in ((afile / "sub", "is a file, not a folder"), (Path("/proc/none/sub"), "cannot create")):
        assert cli_exit("run", "paper-short", "--no-figures", "--out", str(out)) == 2
        err = capsys.readouterr().err
        assert words in err and "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert afile.read_text() == "mine"


def test_readme_names_every_built_in() -> None:
    from platoonlab.scenario.builtins import BUILTINS

    text = (ROOT / "README.md").read_text()
    section = text[text.index("### Built-in scenarios") :]
    section = section[: section.index("\n### ", 5)]
    missing = [name for name in BUILTINS if f"`{name}`" not in section]
    assert not missing, f"README's built-in list lacks {missing}"


def test_scenario_show_prints_the_effective_uncertainty_and_ensemble_tables() -> None:
    import tomllib

    from platoonlab.scenario import validate

    res = CliRunner().invoke(app, ["scenario", "show", "paper"])
    data = tomllib.loads(res.output)
    assert data["uncertainty"]["mu"] == [0.1, 0.13] and data["ensemble"]["size"] == 1
    assert validate(data).name == "paper"  # what it prints runs as it is

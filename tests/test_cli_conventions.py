"""CLI conventions: --version, completion, choices in --help, -q, progress and tables when piped,
one exit code for a missing extra."""

from __future__ import annotations

import io
import os
import subprocess
import sys

import pandas as pd
import pytest
from conftest import scenario_dict
from rich.console import Console

from platoonlab import __version__
from platoonlab.scenario import to_toml, validate

CLI = [sys.executable, "-c", "from platoonlab.cli import main; main()"]


def cli(*args: str, env: dict[str, str] | None = None, block: str = "") -> subprocess.CompletedProcess[str]:
    """Run the CLI piped (stdout is not a terminal); ``block`` hides a package as if not installed."""
    code = f"import sys; sys.modules[{block!r}] = None; " if block else ""
    cmd = [sys.executable, "-c", code + "from platoonlab.cli import main; main()"] if block else CLI
    return subprocess.run(
        [*cmd, *args],
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, "COLUMNS": "200", **(env or {})},
    )


@pytest.fixture(scope="module")
def short_toml(tmp_path_factory):
    f = tmp_path_factory.mktemp("scen") / "short.toml"
    f.write_text(to_toml(validate(scenario_dict("paper", timing__duration=1.0, timing__steady_after=0.5))))
    return f


def test_version() -> None:
    p = cli("--version")
    assert p.returncode == 0 and p.stdout.strip() == f"platoonlab {__version__}"


def test_shell_completion_completes_commands() -> None:
    p = cli(env={"_PLATOONLAB_COMPLETE": "complete_bash", "COMP_WORDS": "platoonlab ren", "COMP_CWORD": "1"})
    assert p.returncode == 0 and p.stdout.split() == ["render"]
    # The script --show-completion prints (asked for explicitly: detecting the parent
    # shell fails when the tests do not run under one).
    p = cli(env={"_PLATOONLAB_COMPLETE": "source_bash"})
    assert p.returncode == 0 and "_PLATOONLAB_COMPLETE" in p.stdout and "complete " in p.stdout


def test_the_command_line_starts_without_the_numeric_stack() -> None:
    """``platoonlab --help`` and a bad option answer before numpy, pandas, numba or
    matplotlib is imported: each command imports what it runs."""
    heavy = ("numpy", "pandas", "numba", "matplotlib", "scipy")
    code = (
        f"import sys\nfrom platoonlab import cli\nprint(','.join(m for m in {heavy!r} if m in sys.modules))"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0 and p.stdout.strip() == "", (p.stdout, p.stderr)


def test_help_lists_choices_and_keeps_brackets() -> None:
    assert "embedded|mujoco" in cli("run", "--help").stdout
    assert "embedded|mujoco" in cli("paper", "--help").stdout
    assert "auto|mujoco|matplotlib" in cli("render", "--help").stdout
    p = cli("run", "paper-short", "--engine", "bullet")
    assert p.returncode == 2 and "bullet" in p.stderr
    tune = cli("tune", "--help").stdout
    assert "[[variant]]" in tune and "[controllers.NAME]" in tune


def test_no_figures_quiet_and_progress_lines(short_toml, tmp_path) -> None:
    p = cli("run", str(short_toml), "-c", "proposed", "--no-figures", "--out", str(tmp_path / "a"))
    assert p.returncode == 0, p.stderr
    last = p.stdout.strip().splitlines()[-1]
    assert "no figures" in last and "report.html" not in last.split(";")[0]
    assert not (tmp_path / "a" / "figures").exists() and not (tmp_path / "a" / "report.html").exists()
    # piped: plain progress lines on stderr, not a spinner
    assert "running paper with proposed (embedded)" in p.stderr
    p = cli("-q", "run", str(short_toml), "-c", "proposed", "--no-figures", "--out", str(tmp_path / "b"))
    assert p.returncode == 0 and p.stdout == "" and p.stderr == ""
    assert (tmp_path / "b" / "metrics.json").is_file()


def test_piped_table_is_full_csv(short_toml, tmp_path) -> None:
    run = tmp_path / "run"
    assert cli("run", str(short_toml), "--no-figures", "--out", str(run)).returncode == 0
    p = cli("check-bounds", str(run), "--no-plots", env={"COLUMNS": "60"})
    assert p.returncode in (0, 4), p.stderr
    assert "…" not in p.stdout
    head = p.stdout.split("# Bound check, a-priori K* from the paper's default set\n", 1)[1]
    df = pd.read_csv(io.StringIO(head.split("\n\n", 1)[0]))
    # every robot and channel of both controllers, every column, full precision of 4 digits
    assert len(df) == 2 * 3 * 2 and list(df.columns)[:3] == ["ctrl", "robot", "channel"]
    assert set(df["verdict"]) <= {"hold", "violated", "NO"} and df["|ε|/bound"].notna().all()


def test_terminal_table_wraps_instead_of_cutting(monkeypatch) -> None:
    from platoonlab.cli import common

    narrow = Console(width=40, force_terminal=True, highlight=False, record=True)
    monkeypatch.setattr(common, "console", narrow)
    df = pd.DataFrame(
        {
            "controller": ["proposed_with_a_long_name"],
            "rms_tracking_error": [0.0241234],
            "rms_gap_error": [0.0123456],
            "chattering": [123.456],
        }
    )
    common.print_frame(df, "narrow")
    text = narrow.export_text()
    assert "…" not in text
    # reassemble each column from its wrapped fragments
    cols: dict[int, str] = {}
    for line in text.splitlines():
        sep = "┃" if "┃" in line else "│"
        for j, part in enumerate(line.split(sep)[1:-1]):
            cols[j] = cols.get(j, "") + part.strip()
    assert cols == {
        0: "controllerproposed_with_a_long_name",
        1: "rms_tracking_error0.02412",
        2: "rms_gap_error0.01235",
        3: "chattering123.5",
    }


@pytest.mark.parametrize(
    ("block", "extra", "args"),
    # compare-engines asked for MuJoCo: a defaulted engine without its extra is skipped with a
    # note instead (tests/test_compare_engines.py).
    [
        ("mujoco", "mujoco", ["compare-engines", "paper-short", "--engines", "embedded,mujoco"]),
        ("mujoco", "mujoco", ["run", "paper-short", "--engine", "mujoco"]),
        ("dartpy", "dart", ["run", "paper-short", "--engine", "dart"]),
        ("optuna", "tune", ["tune", "paper-short", "-n", "1"]),
        ("mcap", "export", ["export", "RUN", "--mcap", "OUT/x.mcap"]),
        ("rosbags", "export", ["export", "RUN", "--rosbag2", "OUT/bag"]),
    ],
)
def test_missing_extra_exit_2_one_line(block, extra, args, short_toml, tmp_path) -> None:
    run = tmp_path / "run"
    if "RUN" in args:
        p = cli("run", str(short_toml), "-c", "proposed", "--no-figures", "--out", str(run))
        assert p.returncode == 0, p.stderr
    out = tmp_path / "out"
    args = [str(run) if a == "RUN" else a.replace("OUT", str(out)) for a in args]
    if args[0] in ("compare-engines", "run"):
        args = [*args, "--out", str(out)]
    p = cli(*args, block=block)
    assert p.returncode == 2, p.stderr
    # progress lines may come first; the error is one line, the last
    errors = [line for line in p.stderr.splitlines() if line.startswith("error")]
    assert len(errors) == 1 and p.stderr.strip().splitlines()[-1] == errors[0]
    assert f"package '{block}'" in p.stderr and f"platoonlab[{extra}]" in p.stderr
    assert not out.exists()


def test_render_missing_mujoco_exit_2(short_toml, tmp_path) -> None:
    pytest.importorskip("imageio")
    run = tmp_path / "run"
    assert cli("run", str(short_toml), "-c", "proposed", "--no-figures", "--out", str(run)).returncode == 0
    p = cli("render", str(run), "--video", str(tmp_path / "a.gif"), "--backend", "mujoco", block="mujoco")
    if "offscreen rendering needs EGL or OSMesa" in p.stderr:
        pytest.skip("no offscreen OpenGL library: the GL check comes first")
    assert p.returncode == 2 and "platoonlab[mujoco]" in p.stderr
    assert len([line for line in p.stderr.splitlines() if line.startswith("error")]) == 1
    assert not (tmp_path / "a.gif").exists()


def test_tune_reports_trial_n_of_m_and_best_so_far(short_toml, tmp_path) -> None:
    pytest.importorskip("optuna")
    p = cli("tune", str(short_toml), "-n", "4", "--batch", "2", "--study", str(tmp_path / "study"))
    assert p.returncode == 0, p.stderr
    lines = [line for line in p.stderr.splitlines() if "best so far" in line]
    assert [line.split("trial ")[1].split(",")[0] for line in lines] == ["2 of 4", "4 of 4"]
    bests = [float(line.rsplit("best so far ", 1)[1]) for line in lines]
    assert bests[1] <= bests[0]
    assert f"best {bests[1]:.6g}" in p.stdout


def test_status_notes_a_compile_not_a_cached_function() -> None:
    """The status says "compiling" once per outermost numba compile, never for compiled code."""
    from numba import njit

    from platoonlab.cli.common import noting_compiles

    inner = njit(cache=False)(lambda x: x + 1.0)
    outer = njit(cache=False)(lambda x: inner(x) * 2.0)
    notes: list[int] = []
    with noting_compiles(lambda: notes.append(1)):
        assert outer(1.0) == 4.0  # compiles outer, and inner inside it: one note
        assert outer(2.0) == 6.0  # already compiled: none
    assert notes == [1]
    outside = njit(cache=False)(lambda x: x - 1.0)
    assert outside(1.0) == 0.0  # after the context: not noted
    assert notes == [1]

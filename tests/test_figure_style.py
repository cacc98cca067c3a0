"""One figure style: controller colours, the plotted gap error, headings, bounds and compare figures.

Each test pins one visible fault of the figures and pages: a controller changing colour
between figures or runs, a gap error drawn against the wrong desired gap, a unit under
a column that has another, the bound check's promises, ``check-bounds --out`` and the
sim-to-sim zoom panel.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from conftest import cli_exit
from matplotlib.colors import to_rgb

from platoonlab.engine import embedded
from platoonlab.metrics import summarize
from platoonlab.pipeline import run_experiment, write_outputs
from platoonlab.report import compare, plots
from platoonlab.scenario import builtin, validate
from platoonlab.scenario.compile import compile_scenario


def _short(duration: float = 3.0, **platoon: object):
    d = builtin("paper-short").model_dump(mode="json")
    d["timing"].update(duration=duration, steady_after=duration / 2)
    d["platoon"].update(platoon)
    return compile_scenario(validate(d))


@pytest.fixture(scope="module")
def world():
    return _short()


@pytest.fixture(scope="module")
def runs(world):
    return {name: embedded.run(world, name) for name in ("standard", "proposed")}


@pytest.fixture(scope="module")
def run_dir(world, tmp_path_factory) -> Path:
    return write_outputs(run_experiment(world), tmp_path_factory.mktemp("style") / "run", figures=False)


@pytest.fixture(scope="module")
def checks(run_dir):
    from platoonlab.analysis import bounds

    return bounds.check_run(run_dir, None)


def _rgb(line) -> tuple[float, ...]:
    return tuple(round(v, 6) for v in to_rgb(line.get_color()))


def _labelled(fig, label: str) -> set[tuple[float, ...]]:
    """Colours of every line labelled ``label`` in the figure."""
    return {_rgb(ln) for ax in fig.axes for ln in ax.lines if ln.get_label() == label}


def _titled(fig, part: str) -> set[tuple[float, ...]]:
    """Colours of every line in the panels whose title holds ``part``."""
    return {_rgb(ln) for ax in fig.axes if part in ax.get_title() for ln in ax.lines}


# ------------------------------------------------------------------ colours


def test_a_controller_has_one_colour_in_every_figure_and_run(world, runs):
    """standard is the same colour in the run report, a 'plugin' run and the engine comparison."""
    paper = dict(runs)
    plugin = {"super_twisting": runs["proposed"], "standard": runs["standard"]}  # the plugin run's order
    seen: dict[str, list[set[tuple[float, ...]]]] = {"standard": [], "proposed": []}
    both = {(e, c): r for c, r in paper.items() for e in ("embedded", "mujoco")}
    traj = compare.trajectories_figure(world, both, list(paper))
    for res in (paper, plugin):
        for name in res:
            if name not in seen:
                continue
            seen[name].append(_labelled(plots.trajectory_figure(res, world, 1), name))
            seen[name].append(_labelled(plots.tracking_error_figure(res, world, 1), name))
            seen[name].append(_labelled(plots.gap_error_figure(res, world), f"{name}, along the path"))
            seen[name].append(_labelled(plots.adaptive_gains_figure(res), name))
            seen[name].append(_titled(plots.wheel_torques_figure(res), f"wheel τ_r, {name}"))
            zones = plots.zone_rms_figure(res)
            bars = [c for ax in zones.axes for c in ax.containers if c.get_label() == name]
            seen[name].append(
                {tuple(round(v, 6) for v in to_rgb(b.patches[0].get_facecolor())) for b in bars}
            )
    for name in seen:
        seen[name].append(
            {
                _rgb(ln)
                for ax in traj.axes
                if f", {name}:" in ax.get_title()
                for ln in ax.lines
                if ln.get_label().endswith("embedded")
            }
        )
    for name, sets in seen.items():
        assert len(sets[0]) == 1 and all(s == sets[0] for s in sets), (name, sets)
    assert seen["standard"][0] != seen["proposed"][0]

    from platoonlab.report.palette import controller_colour, engine_colour

    for name, sets in seen.items():
        assert sets[0] == {tuple(round(v, 6) for v in controller_colour(name))}
        light = tuple(round(v, 6) for v in engine_colour(name, "mujoco"))
        assert {
            _rgb(ln)
            for ax in traj.axes
            if f", {name}:" in ax.get_title()
            for ln in ax.lines
            if ln.get_label().endswith("mujoco")
        } == {light}
    assert controller_colour("standard") != controller_colour("proposed")


def test_robots_of_one_controller_differ_by_line_style_not_colour(world, runs):
    both = {(e, c): r for c, r in runs.items() for e in ("embedded", "mujoco")}
    fig = compare.errors_figure(world, both, list(runs))
    ax = next(a for a in fig.axes if a.get_title() == "Position tracking error, standard")
    lines = [ln for ln in ax.lines if ln.get_label().endswith("embedded")]
    assert len({_rgb(ln) for ln in lines}) == 1
    assert len({str(ln.get_linestyle()) for ln in lines}) == len(lines) == len(world.names)


def test_sweep_distributions_colour_each_controller_as_the_run_figures_do():
    import pandas as pd

    from platoonlab.report.palette import controller_colour
    from platoonlab.sweep.figures import distributions

    df = pd.DataFrame(
        {
            "controller": ["super_twisting"] * 4 + ["standard"] * 4,
            "status": ["ok"] * 8,
            "mean_rms_pos": np.linspace(0.1, 0.2, 8),
            "mean_rms_gap": np.linspace(0.05, 0.1, 8),
        }
    )
    hist = distributions(df).axes[0].containers
    got = [tuple(round(v, 6) for v in to_rgb(c.patches[0].get_facecolor())) for c in hist]
    assert got == [tuple(round(v, 6) for v in controller_colour(c)) for c in ("super_twisting", "standard")]


def test_a_plugin_label_gets_a_stable_colour_and_two_plugins_differ():
    from platoonlab.report.palette import FIXED, colours, controller_colour

    assert controller_colour("super_twisting") == controller_colour("super_twisting")
    assert controller_colour("super_twisting") not in {to_rgb(c) for c in FIXED.values()}
    many = colours([f"law{i}" for i in range(8)])
    assert len(set(many.values())) == 8


# ------------------------------------------------------------------ gap error


def test_time_headway_gap_error_figure_and_parquet_match_table_ii(tmp_path):
    """The plotted and recorded gap error use the spacing policy's gap: their RMS is Table II's."""
    import pandas as pd

    from platoonlab.report.timeseries import write_timeseries

    world = _short(4.0, spacing="time_headway", gap=0.5, headway=0.25)
    res = {"proposed": embedded.run(world, "proposed")}
    pairs = summarize(res["proposed"])["pairs"]
    fig = plots.gap_error_figure(res, world)
    whole = [ax for ax in fig.axes if ax.get_title().endswith("whole run")]
    for k, ax in enumerate(whole):
        line = next(ln for ln in ax.lines if ln.get_label() == "proposed, along the path")
        rms = float(np.sqrt(np.mean(np.asarray(line.get_ydata()) ** 2)))
        assert rms == pytest.approx(pairs[k]["rms_gap"], rel=1e-9, abs=1e-12)
        straight = next(ln for ln in ax.lines if ln.get_label() == "proposed, straight line")
        assert float(np.sqrt(np.mean(np.asarray(straight.get_ydata()) ** 2))) == pytest.approx(
            pairs[k]["rms_gap_euclid"], rel=1e-9, abs=1e-12
        )
    df = pd.read_parquet(write_timeseries(res, world, tmp_path / "ts.parquet"))
    for k, pair in enumerate(pairs):
        col = df.loc[df["robot"] == world.names[k + 1], "gap_error"].to_numpy()
        assert float(np.sqrt(np.mean(col**2))) == pytest.approx(pair["rms_gap"], rel=1e-9, abs=1e-12)
    assert max(p["rms_gap"] for p in pairs) < 0.3  # not the 0.5 m offset of the constant gap


# ------------------------------------------------------------------ headings


def test_ratio_fraction_and_chattering_headings_carry_their_own_units(run_dir):
    from platoonlab.report import tables
    from platoonlab.report.html import report_sections

    metrics = json.loads((run_dir / "metrics.json").read_text())
    tbl = {
        "table1_tracking": tables.table1(metrics, with_paper=True),
        "table2_gap": tables.table2(metrics, with_paper=True),
        "sliding": tables.sliding_table(metrics),
    }
    tsec = report_sections(metrics, tbl, {}, "")[0]
    blocks = {t.title: t for t in tsec.tables}
    for (key, df), t in zip(tbl.items(), tsec.tables, strict=True):
        for c, name in zip(t.columns, df.columns, strict=True):
            if "/" in str(name):
                assert c.label.endswith("(–)"), (key, c.label)
    sliding = next(t for title, t in blocks.items() if "Sliding" in title)
    labels = [c.label for c in sliding.columns]
    raw = [k for k in tbl["sliding"].columns if "_" in k]
    assert raw and not [h for h in labels if any(h.startswith(k) for k in raw)], labels
    assert not [h for h in labels if h.endswith("(m)")], labels
    by_key = dict(zip(tbl["sliding"].columns, labels, strict=True))
    assert by_key["in_layer_v"].endswith("(–)") and by_key["reaching_w_steady"].endswith("(–)")
    assert by_key["tv_F"].endswith("(N/s)") and by_key["tv_tau"].endswith("(N·m/s)")
    assert sliding.note and "boundary layer" in sliding.note
    table2 = next(t for title, t in blocks.items() if title.startswith("Table II"))
    assert "ratio" in table2.note


# ------------------------------------------------------------------ bounds page


def _gains(cc):
    from platoonlab.analysis.bounds_plots import gains_figure

    return gains_figure(cc)


def test_bounds_figures_draw_what_they_promise_in_the_controller_colour(checks):
    from platoonlab.analysis.bounds_plots import lyapunov_figure
    from platoonlab.report.palette import controller_colour

    for cc in checks[1]:
        fig = _gains(cc)
        want = {tuple(round(v, 6) for v in controller_colour(cc.controller))}
        assert {_rgb(ln) for ax in fig.axes for ln in ax.lines if ln.get_label().startswith("K̂")} == want
        for ax in fig.axes:
            if not ax.get_visible():
                continue
            stars = [
                ln
                for ln in ax.lines
                if ln.get_label() == "a-priori K*"
                or (ln.get_linestyle() == "--" and not ln.get_label().startswith("K̂"))
            ]
            promised = "K*" in ax.get_title() and "no a-priori K*" not in ax.get_title()
            assert promised == bool(stars), (cc.controller, ax.get_title())
            lo, hi = ax.get_ylim()
            assert lo >= 0.0, "an empty negative half of the symlog axis"
            for ln in stars:
                assert lo <= ln.get_ydata()[0] <= hi
        if cc.robots[0].V is not None:
            ax = lyapunov_figure(cc).axes[0]
            assert ax.get_ylabel().strip()


def test_bounds_page_states_the_verdict_with_its_limits_before_the_table(run_dir, checks, tmp_path):
    from platoonlab.analysis import bounds_report

    world, results = checks
    out = bounds_report.write_bounds(run_dir, world, results, plots=False, out=tmp_path / "b")
    page = (out / "report.html").read_text()
    verdict = page.index("the bounds hold")
    caveat = page.index(results[0].notes[0][:40].replace("'", "&#39;"))
    table = page.index("<table")
    assert verdict < caveat < table


# ------------------------------------------------------------------ check-bounds --out


def test_check_bounds_out_writes_there_and_leaves_the_run_folder_alone(run_dir, tmp_path, capsys):
    before = sorted(p.name for p in run_dir.iterdir())
    out = tmp_path / "elsewhere" / "bounds"
    assert cli_exit("check-bounds", str(run_dir), "-c", "proposed", "--no-plots", "--out", str(out)) == 0
    assert (out / "bounds.json").is_file() and (out / "report.html").is_file()
    assert sorted(p.name for p in run_dir.iterdir()) == before


@pytest.mark.parametrize("case", ["file", "under-file", "foreign", "run"])
def test_check_bounds_bad_out_is_one_line_exit_2_and_deletes_nothing(case, run_dir, tmp_path, capsys):
    target = {
        "file": tmp_path / "a-file",
        "under-file": tmp_path / "a-file" / "sub",
        "foreign": tmp_path / "mine",
        "run": run_dir,
    }[case]
    if case in ("file", "under-file"):
        (tmp_path / "a-file").write_text("keep")
    if case == "foreign":
        target.mkdir()
        (target / "notes.txt").write_text("keep")
    before = sorted(p.name for p in run_dir.iterdir())
    capsys.readouterr()
    assert cli_exit("check-bounds", str(run_dir), "-c", "proposed", "--no-plots", "--out", str(target)) == 2
    err = capsys.readouterr().err.strip().splitlines()
    errors = [ln for ln in err if ln.startswith("error")]
    assert len(errors) == 1 and err[-1] == errors[0] and "--out" in errors[0], err
    assert sorted(p.name for p in run_dir.iterdir()) == before
    if case in ("file", "under-file"):
        assert (tmp_path / "a-file").read_text() == "keep"
    if case == "foreign":
        assert (target / "notes.txt").read_text() == "keep" and len(list(target.iterdir())) == 1


# ------------------------------------------------------------------ compare zoom


@pytest.mark.parametrize("shape", ["paper", "tall"])
def test_compare_zoom_panel_is_narrower_than_the_arena_panel(world, runs, shape):
    from platoonlab.platoon.path import from_waypoints

    w = world
    if shape == "tall":  # an arena much taller than wide
        w = dataclasses.replace(
            world,
            path=from_waypoints(np.array([[0, 0], [0, 30.0], [2, 30.0], [2, 0]]), closed=True, spacing=0.05),
        )
    both = {(e, c): r for c, r in runs.items() for e in ("embedded", "mujoco")}
    fig = compare.trajectories_figure(w, both, list(runs))
    fig.canvas.draw()
    for row in range(len(runs)):
        main, zoom = fig.axes[2 * row], fig.axes[2 * row + 1]
        assert zoom.get_title().startswith("zoom")
        assert zoom.get_window_extent().width < main.get_window_extent().width

"""Figures and the HTML report: files, data behind the figures, self-containment."""

from __future__ import annotations

import base64
import html
import re
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest
from matplotlib.image import imread

from platoonlab.engine import embedded
from platoonlab.engine.layout import CH, NCH
from platoonlab.engine.result import RunResult
from platoonlab.metrics import summarize
from platoonlab.report import plots
from platoonlab.report.html import PAPER_MARK, write_report
from platoonlab.report.tables import table1, table2
from platoonlab.scenario import builtin, to_toml
from platoonlab.scenario.compile import compile_scenario

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
CONTROLLERS = ("proposed", "standard")


@pytest.fixture(scope="module")
def world():
    return compile_scenario(builtin("paper-short"))


@pytest.fixture(scope="module")
def results(world):
    return {name: embedded.run(world, name) for name in CONTROLLERS}


@pytest.fixture(scope="module")
def figures(results, world, tmp_path_factory):
    return plots.write_figures(results, world, tmp_path_factory.mktemp("figs"))


def _synthetic(log: np.ndarray, t: np.ndarray, gap: float = 1.0) -> RunResult:
    R = log.shape[0]
    return RunResult(
        scenario="synthetic",
        controller="none",
        engine="embedded",
        robots=[f"robot{i + 1}" for i in range(R)],
        t=t,
        log=log,
        acc=np.zeros((R, 1)),
        zone_names=["Q1", "Q2", "Q3", "Q4"],
        n_bumps=0,
        state_names=(),
        gap=gap,
        duration=float(t[-1]),
    )


# ----------------------------------------------------------------------------- figures


def test_every_figure_is_written_as_a_readable_png(figures, world):
    robots = world.names
    expected = {"arena", "gap_error", "adaptive_gains", "wheel_torques", "zone_rms"}
    expected |= {f"trajectory_{r}" for r in robots} | {f"tracking_error_{r}" for r in robots}
    assert set(figures) == expected
    for key, path in figures.items():
        assert path.suffix == ".png", key
        assert path.read_bytes()[:8] == PNG_SIGNATURE, key
        img = imread(path)
        assert img.shape[0] > 200 and img.shape[1] > 200, (key, img.shape)
        # A blank canvas would mean nothing was drawn.
        assert img[..., :3].std() > 0.01, key


def test_gap_error_series_matches_a_hand_made_two_robot_log():
    # Closed path of length 10: the follower 1.2 m behind, across the wrap-around point.
    L, K = 10.0, 5
    t = np.arange(K) * 0.01
    log = np.zeros((2, K, NCH))
    log[0, :, CH["s_path"]] = [0.1, 0.2, 0.3, 9.9, 0.0]
    log[1, :, CH["s_path"]] = [8.9, 9.0, 9.1, 8.7, 8.8]
    res = _synthetic(log, t)

    class _Path:
        length, closed = L, True

    class _World:
        path = _Path()
        plat_p = np.zeros(6)  # constant spacing: no headway

    got = plots.gap_error_series(res, _World())
    assert got.shape == (1, K)
    # actual gaps along the path: 1.2 each sample (wrapped), so error = 1 - 1.2
    np.testing.assert_allclose(got[0], np.full(K, -0.2), atol=1e-12)
    _Path.closed = False  # open path: no wrapping
    np.testing.assert_allclose(
        plots.gap_error_series(res, _World())[0], 1.0 - (log[0, :, CH["s_path"]] - log[1, :, CH["s_path"]])
    )


def test_wrap_arc_keeps_half_open_interval():
    d = np.array([-5.0, 5.0, 6.0, -6.0, 0.0, 15.0])
    np.testing.assert_allclose(plots.wrap_arc(d, 10.0), [5.0, 5.0, -4.0, 4.0, 0.0, 5.0])
    np.testing.assert_allclose(plots.wrap_arc(d, None), d)


def test_gap_error_figure_plots_the_along_path_gap_error_of_the_log(results, world):
    fig = plots.gap_error_figure(results, world)
    axes = [ax for ax in fig.axes if ax.get_title().endswith("whole run")]
    assert len(axes) == len(world.names) - 1
    L = world.path.length
    for k, ax in enumerate(axes):
        lines = {ln.get_label(): ln for ln in ax.lines}
        for name, r in results.items():
            s = r.channel("s_path")
            d = np.mod(s[k] - s[k + 1], L)
            d[d > L / 2] -= L
            expected = r.gap - d
            np.testing.assert_allclose(lines[f"{name}, along the path"].get_ydata(), expected)
            x, y = r.channel("x"), r.channel("y")
            straight = r.gap - np.hypot(x[k] - x[k + 1], y[k] - y[k + 1])
            np.testing.assert_allclose(lines[f"{name}, straight line"].get_ydata(), straight)


def test_zone_intervals_on_a_synthetic_log():
    t = np.arange(40) * 0.01
    zone = np.zeros(40)
    zone[10:20] = 2  # Q3
    zone[30:] = 2
    assert plots.zone_intervals(t, zone, 2) == [(t[10], t[19]), (t[30], t[39])]
    assert plots.zone_intervals(t, zone, 1) == []
    assert plots.zone_intervals(t, zone, 0) == [(t[0], t[9]), (t[20], t[29])]


def test_distinct_zones_are_those_whose_mu_differs_from_default(world):
    assert [world.zone_names[k] for k in plots.distinct_zones(world)] == ["Q3"]


def test_near_bump_mask_uses_the_axis_segment():
    bump = np.array([0.0, 0.0, 1.0, 0.0, 1.0, 0.015, 2.0])  # axis along x, |along| ≤ 2
    x = np.array([0.0, 1.9, 3.0, 3.6, 0.0, 0.0])
    y = np.array([1.4, -1.4, 0.0, 0.0, 1.6, 0.0])
    assert plots.near_bump_mask(x, y, bump, 1.5).tolist() == [True, True, True, False, False, True]


def test_bump_footprint_is_the_chord_of_the_cylinder(world):
    r, h = 1.0, 0.015
    corners = plots.bump_footprint(np.array([0.0, 0.0, 0.0, 1.0, r, h, 2.75]))
    width = 2 * np.sqrt(r**2 - (r - h) ** 2)
    np.testing.assert_allclose(np.ptp(corners[:, 0]), width)  # axis along y: width in x
    np.testing.assert_allclose(np.ptp(corners[:, 1]), 5.5)


def test_tracking_error_figure_shades_time_in_q3_from_the_log(results, world):
    fig = plots.tracking_error_figure(results, world, 0)
    r = next(iter(results.values()))
    spans = plots.zone_intervals(r.t, r.channel("zone")[0], 2)
    assert spans, "paper-short's leader reaches Q3 within 10 s"
    ax = fig.axes[0]
    lines = {ln.get_label(): ln for ln in ax.lines}
    for name, res in results.items():
        np.testing.assert_allclose(lines[name].get_ydata(), res.channel("x_ref")[0] - res.channel("x")[0])
    shaded = [p for p in ax.patches if p.get_label().startswith("in Q3")]
    assert len(shaded) == 1 and len(spans) == 1
    patch = shaded[0]  # a Rectangle since matplotlib 3.9, a Polygon before
    if hasattr(patch, "get_width"):
        xs = np.array([patch.get_x(), patch.get_x() + patch.get_width()])
    else:
        xs = np.asarray(patch.get_xy())[:, 0]
    np.testing.assert_allclose([xs.min(), xs.max()], spans[0])


def test_pooled_region_rms_weights_by_samples(results):
    s = summarize(next(iter(results.values())))
    pooled = plots.pooled_region_rms(s, "x")
    rows = s["zones"]["Q1"]["robots"]
    n = np.array([r["n"] for r in rows], dtype=float)
    expected = np.sqrt(sum(r["n"] * r["rms_x"] ** 2 for r in rows if r["n"]) / n.sum())
    assert pooled["Q1"] == pytest.approx(expected)
    assert all(np.isfinite(v) for v in pooled.values())
    assert "default" not in pooled  # the quadrants cover the arena: no default samples


# ----------------------------------------------------------------------------- HTML


def test_write_report_is_self_contained(tmp_path, results, world, figures):
    metrics = {
        "scenario": "paper-short",
        "engine": "embedded",
        "controllers": {n: summarize(r) for n, r in results.items()},
    }
    tables = {"Table I": table1(metrics), "Table II": table2(metrics)}
    toml = to_toml(world.scenario) + '\n# <script>alert("x")</script> & more\n'
    notes = ["Gap error is desired − actual <along the path>."]
    out = write_report(tmp_path / "rep", "Paper & short", metrics, tables, figures, toml, notes)
    assert out == tmp_path / "rep" / "report.html"
    page = out.read_text(encoding="utf-8")

    for df in tables.values():
        for col in df.columns:
            for v in df[col]:
                if isinstance(v, float) and np.isfinite(v):
                    assert f"{v:.4f}" in page, (col, v)
    assert page.count(PAPER_MARK) >= 4  # both controllers' paper columns, two tables
    assert "paper standard" not in page

    imgs = re.findall(r'<img src="data:image/png;base64,([A-Za-z0-9+/=]+)"', page)
    assert len(imgs) == len(figures)
    assert base64.b64decode(imgs[0])[:8] == PNG_SIGNATURE
    assert "http://" not in page and "https://" not in page
    assert "<script" not in page

    assert html.unescape(page).count(toml) == 1  # escaped in the page, verbatim once unescaped
    assert '<script>alert("x")' not in page
    assert "<details>" in page
    assert html.escape(notes[0], quote=False) in page
    assert "Paper &amp; short" in page
    assert "paper-short" in page and "embedded" in page
    assert not list((tmp_path / "rep").glob(".report.html.*"))  # no temporary left


def test_write_report_formats_floats_and_marks_paper_columns(tmp_path):
    df = pd.DataFrame({"robot": ["a", "b"], "ours": [0.123456, 2.0], "paper ours": [0.081, None]})
    out = write_report(tmp_path, "t", {"controllers": {}}, {"T": df}, {}, "x = 1")
    page = out.read_text(encoding="utf-8")
    assert "0.1235" in page and "2.0000" in page and "0.0810" in page
    assert "0.123456" not in page
    assert f"ours — {PAPER_MARK}" in page
    assert "<img" not in page


def test_write_report_rejects_unknown_figure_types(tmp_path):
    bad = tmp_path / "fig.gif"
    bad.write_bytes(b"GIF89a")
    with pytest.raises(ValueError, match="unsupported image type"):
        write_report(tmp_path, "t", {}, {}, {"f": bad}, "")
    assert not (tmp_path / "report.html").exists()


def test_write_figures_needs_runs(world, tmp_path):
    with pytest.raises(ValueError):
        plots.write_figures({}, world, tmp_path)


def test_figure_paths_live_in_fig_dir(figures):
    dirs = {Path(p).parent for p in figures.values()}
    assert len(dirs) == 1


# ----------------------------------------------------------------------------- time series


def test_timeseries_parquet_has_units_zone_names_and_gap_errors(results, world, tmp_path):
    import json

    import pyarrow.parquet as pq

    from platoonlab.report.timeseries import write_timeseries

    path = write_timeseries(results, world, tmp_path / "ts.parquet")
    schema = pq.read_schema(path)
    for f in schema:
        assert f.metadata[b"unit"] and f.metadata[b"unit"] != b"?", f.name
        assert f.metadata[b"description"] and f.metadata[b"description"] != b"?", f.name
    cols = json.loads(schema.metadata[b"platoonlab.columns"])
    assert cols["t"]["unit"] == "s" and cols["tau_r"]["unit"] == "N·m" and cols["gap_error"]["unit"] == "m"
    df = pd.read_parquet(path)
    r = results["proposed"]
    sub = df[df["controller"] == "proposed"]
    names = [*world.zone_names, "default"]
    np.testing.assert_array_equal(
        sub["zone_name"].astype(str).to_numpy(), np.array(names)[sub["zone"].to_numpy()]
    )
    assert "Q3" in set(sub["zone_name"].astype(str))
    K = r.t.size
    lead = sub["gap_error"].to_numpy()[:K]
    assert np.isnan(lead).all()
    along = sub["gap_error"].to_numpy()[K:].reshape(-1, K)
    np.testing.assert_allclose(along, plots.gap_error_series(r, world))
    np.testing.assert_allclose(
        sub["gap_error_line"].to_numpy()[K:].reshape(-1, K), plots.straight_gap_error_series(r, world)
    )


def test_figures_in_svg_and_pdf_with_a_png_for_the_page(results, world, tmp_path):
    from platoonlab.report.figstyle import embeddable

    figs = plots.write_figures({"proposed": results["proposed"]}, world, tmp_path, fmt="pdf", dpi=60)
    assert all(p.suffix == ".pdf" and p.read_bytes()[:5] == b"%PDF-" for p in figs.values())
    assert all(embeddable(p).read_bytes()[:8] == PNG_SIGNATURE for p in figs.values())
    svg = plots.write_figures({"proposed": results["proposed"]}, world, tmp_path / "s", fmt="svg")
    assert b"<svg" in svg["arena"].read_bytes()[:500]
    with pytest.raises(ValueError, match="figure format"):
        plots.write_figures(results, world, tmp_path, fmt="gif")
    with pytest.raises(ValueError, match="dpi"):
        plots.write_figures(results, world, tmp_path, dpi=5)


def test_steady_zoom_panel_shows_the_steady_error_not_the_start_up_peak(results, world):
    fig = plots.tracking_error_figure(results, world, 0)
    full, zoom = fig.axes[2], fig.axes[3]  # the y row: whole run, steady state
    t0 = world.scenario.timing.steady_after
    errs = [r.channel("y_ref")[0] - r.channel("y")[0] for r in results.values()]
    peak = max(np.abs(e).max() for e in errs)
    steady = max(np.abs(e[r.t >= t0]).max() for e, r in zip(errs, results.values(), strict=True))
    assert peak > 5 * steady  # the start-up transient dwarfs the steady error
    lo, hi = zoom.get_ylim()
    assert hi - lo < 3 * steady and full.get_ylim()[1] >= peak * 0.99
    assert zoom.get_xlim()[0] == pytest.approx(t0)


def test_compare_engines_and_paper_report_bump_tables_use_the_same_window():
    from platoonlab.metrics.engines import bump_region, contact_summary
    from platoonlab.platoon.geometry import near_bump_mask
    from platoonlab.scenario.load import validate

    data = builtin("paper-short").model_dump(mode="json")
    data["timing"]["duration"], data["timing"]["steady_after"] = 3.0, 1.0
    data["arena"]["bump_window"] = 12.0  # wide enough that the robots get near a bump in 3 s
    w = compile_scenario(validate(data))
    r = embedded.run(w, "proposed")
    r.extra = {
        k: np.zeros_like(r.channel("x")) for k in ("lateral_slip", "wheel_slip_r", "wheel_slip_l", "pitch")
    }
    x, y = r.channel("x"), r.channel("y")
    paper = summarize(r)["bumps"]  # what the paper report's bump table is built from
    for b, bump in enumerate(w.bumps):
        counts = near_bump_mask(x, y, bump, w.scenario.arena.bump_window).sum(axis=1)
        assert [rb["n"] for rb in paper[f"bump{b + 1}"]["robots"]] == counts.tolist()
    near = bump_region(x, y, w)
    assert near.any() and (near != bump_region(x, y, compile_scenario(builtin("paper-short")))).any()
    speed = np.abs(r.channel("v") - r.channel("v_c"))
    rows = contact_summary(r, w)
    for i, row in enumerate(rows):
        expected = speed[i][near[i]].max() if near[i].any() else np.nan
        np.testing.assert_allclose(row["bump_speed_transient"], expected)


def test_moving_mean_keeps_the_length_and_averages():
    v = np.array([0.0, 3.0, 0.0, 3.0, 0.0, 3.0])
    np.testing.assert_allclose(plots.moving_mean(v, 3)[1:-1], [1.0, 2.0, 1.0, 2.0])
    np.testing.assert_allclose(plots.moving_mean(v, 3)[[0, -1]], [1.5, 1.5])  # shorter windows at the ends
    assert plots.moving_mean(v, 25).shape == v.shape  # window longer than the run
    np.testing.assert_allclose(plots.moving_mean(v, 25)[3], 1.5)  # the whole run's mean mid-run


# ----------------------------------------------------------------------------- compare-engines flags


def _stopped_mujoco_stand_in() -> tuple[Any, dict, dict]:
    """A 3 s embedded run and a copy cut at 2 s posing as a MuJoCo run that diverged there,
    with robot2 slipping at 100 m/s from 1.2 s and pitched 60° from 1.5 s, and robot1 just
    under both limits (15 m/s against 10 × 2 m/s, 40° against 45°)."""
    from platoonlab.scenario.load import validate

    data = builtin("paper-short").model_dump(mode="json")
    data["timing"]["duration"], data["timing"]["steady_after"] = 3.0, 1.0
    w = compile_scenario(validate(data))
    emb = embedded.run(w, "proposed")
    muj = emb.head(200)
    t = muj.t
    zero = np.zeros((3, t.size))
    slip, pitch = zero.copy(), zero.copy()
    slip[1, t >= 1.2], pitch[1, t >= 1.5] = 100.0, -60.0
    slip[0, :], pitch[0, :] = 15.0, 40.0
    muj.extra = {"lateral_slip": zero, "wheel_slip_r": slip, "wheel_slip_l": -slip, "pitch": pitch, "z": zero}
    end = float(emb.t[-1])
    info = {
        ("embedded", "proposed"): {
            "wall_s": 1.0,
            "simulated_s": end,
            "real_time_factor": 3.0,
            "diverged": None,
            "diverged_at_s": None,
        },
        ("mujoco", "proposed"): {
            "wall_s": 1.0,
            "simulated_s": float(t[-1]),
            "real_time_factor": 2.0,
            "diverged": "simulation diverged: robot2 at t = 2.000 s: speed",
            "diverged_at_s": 2.0,
        },
    }
    return w, {("embedded", "proposed"): emb, ("mujoco", "proposed"): muj}, info


def test_compare_flags_the_run_that_stopped_early_and_the_flipped_robot():
    from platoonlab.metrics.engines import CONTACT_LIMITS, build_comparison

    w, results, info = _stopped_mujoco_stand_in()
    assert CONTACT_LIMITS.slip_speed_factor * w.scenario.platoon.speed == 20.0
    cmp = build_comparison(w, ["proposed"], results, info)
    assert cmp["flags"] == {"proposed mujoco": "diverged at 2.00 s"}
    assert list(cmp["runs"]["status"]) == ["completed (3.00 s)", "diverged at 2.00 s"]
    contact = cmp["contact"].set_index("robot")
    assert (contact["status"] == "diverged at 2.00 s").all()
    assert contact.loc["robot1", "contact"] == "ok" and np.isnan(contact.loc["robot1", "flipped_at_s"])
    assert contact.loc["robot2", "contact"] == (
        "lost at 1.20 s (wheel slip 100 m/s > 20 m/s), flipped at 1.50 s (pitch 60° > 45°)"
    )
    assert contact.loc["robot2", ["lost_at_s", "flipped_at_s"]].tolist() == pytest.approx([1.2, 1.5])
    assert contact.loc["robot3", "contact"] == "ok"
    warned = " | ".join(cmp["warnings"])
    assert "proposed on mujoco diverged at 2.00 s" in warned and "0–1.99 s" in warned
    assert "robot2 lost at 1.20 s" in warned and "robot1" not in warned
    assert cmp["headline"].startswith("1 of 2 runs stopped early (diverged); 1 of 3 MuJoCo robots flipped")


def test_compare_engines_page_and_printout_carry_the_flags(tmp_path, monkeypatch, capsys):
    from platoonlab.cli import compare_cmds, engine_runs

    w, results, info = _stopped_mujoco_stand_in()
    spec = tmp_path / "short3.toml"
    spec.write_text(to_toml(w.scenario))
    # The runner takes the engines since compare-engines compares any two or three of them.
    monkeypatch.setattr(engine_runs, "run_engines", lambda *a, **k: (results, info))
    report = compare_cmds.compare_engines(
        str(spec), ["proposed"], tmp_path / "cmp", engines="embedded,mujoco"
    )
    printed = capsys.readouterr().out
    assert printed.index("proposed on mujoco diverged at 2.00 s") < printed.index("Table I")
    assert "proposed mujoco [diverged at 2.00 s]" in printed and "flipped at 1.50 s" in printed
    page = html.unescape((tmp_path / "cmp" / "report.html").read_text())
    head = page[: page.index("<main>")]
    assert "1 of 2 runs stopped early" in head and "1 of 3 MuJoCo robots flipped or were lost" in head
    tables = page[page.index('id="tables"') : page.index('id="table-i')]
    assert "proposed on mujoco diverged at 2.00 s" in tables  # above Table I
    assert page.count("proposed mujoco (m) — diverged at 2.00 s") == 2  # Tables I and II
    notes = page[page.index('id="notes"') :]
    assert "flipped at 1.50 s" in notes
    runs = pd.read_csv(tmp_path / "cmp" / "runs.csv")
    assert list(runs["status"]) == ["completed (3.00 s)", "diverged at 2.00 s"]
    contact = pd.read_csv(tmp_path / "cmp" / "contact.csv").set_index("robot")
    assert contact.loc["robot2", "flipped_at_s"] == pytest.approx(1.5)
    assert [r["contact"] for r in report["contact"]] == ["ok", contact.loc["robot2", "contact"], "ok"]

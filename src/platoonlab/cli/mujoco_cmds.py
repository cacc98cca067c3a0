"""Commands of the MuJoCo engine: ``compare-engines`` (sim-to-sim report) and ``render``."""

from __future__ import annotations

import base64
import html
import io
import json
import time
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import pandas as pd
import typer
from rich.table import Table

from platoonlab.cli.common import (
    ControllersOpt,
    ForceOpt,
    OutOpt,
    console,
    exit_if_diverged,
    load_world,
    out_dir,
)
from platoonlab.engine import get_engine
from platoonlab.engine.result import RunResult
from platoonlab.errors import ScenarioError
from platoonlab.io import atomic_dir
from platoonlab.metrics import summarize
from platoonlab.pipeline import run_keeping_divergence
from platoonlab.scenario.compile import CompiledScenario

ENGINES = ("embedded", "mujoco")


def run_both(
    world: CompiledScenario, controllers: list[str], status: Any = None
) -> tuple[dict[tuple[str, str], RunResult], dict[tuple[str, str], dict[str, Any]]]:
    """Run each controller on both engines; a diverged run keeps its samples up to then."""
    results: dict[tuple[str, str], RunResult] = {}
    info: dict[tuple[str, str], dict[str, Any]] = {}
    for eng in ENGINES:
        get_engine(eng)
        for c in controllers:
            if status is not None:
                status.update(f"running {world.scenario.name} with {c} ({eng})")
            t0 = time.perf_counter()
            res, err = run_keeping_divergence(world, world.controller(c), eng)
            diverged = None if err is None else str(err)
            if err is not None and res.t.size < 2:
                raise err
            wall = time.perf_counter() - t0
            results[(eng, c)] = res
            info[(eng, c)] = {"wall_s": wall, "simulated_s": float(res.t[-1]),
                              "real_time_factor": float(res.t[-1]) / wall if wall > 0 else None,
                              "diverged": diverged}  # fmt: skip
    return results, info


def comparison_tables(
    metrics: dict[tuple[str, str], dict[str, Any]], controllers: list[str]
) -> dict[str, pd.DataFrame]:
    """Table I and II with one column per (controller, engine)."""
    first = metrics[(ENGINES[0], controllers[0])]
    t1, t2 = [], []
    for i, rb in enumerate(first["robots"]):
        for axis in ("x", "y"):
            row: dict[str, Any] = {"robot": rb["name"], "position": axis}
            for c in controllers:
                for e in ENGINES:
                    row[f"{c} {e}"] = metrics[(e, c)]["robots"][i][f"rms_{axis}"]
            t1.append(row)
    for i, pr in enumerate(first["pairs"]):
        row = {"pair": pr["name"]}
        for c in controllers:
            for e in ENGINES:
                row[f"{c} {e}"] = metrics[(e, c)]["pairs"][i]["rms_gap"]
        t2.append(row)
    return {"table1_tracking": pd.DataFrame(t1), "table2_gap": pd.DataFrame(t2)}


def contact_summary(res: RunResult, world: CompiledScenario) -> list[dict[str, Any]]:
    """What only contact physics shows, per robot: slip speeds and bump transients."""
    out = []
    x, y, v = res.channel("x"), res.channel("y"), res.channel("v")
    near = np.zeros_like(x, dtype=bool)
    for cx, cy, ax, ay, _r, _h, half in world.bumps:
        dx, dy = x - cx, y - cy
        along = np.clip(dx * ax + dy * ay, -half, half)
        near |= (dx - along * ax) ** 2 + (dy - along * ay) ** 2 <= 0.5**2
    for i, name in enumerate(res.robots):
        lat = res.extra["lateral_slip"][i]
        ws = np.maximum(np.abs(res.extra["wheel_slip_r"][i]), np.abs(res.extra["wheel_slip_l"][i]))
        vc = res.channel("v_c")[i]
        rec = {"robot": name, "lateral_slip_rms": float(np.sqrt(np.mean(lat**2))),
               "lateral_slip_max": float(np.abs(lat).max()),
               "wheel_slip_rms": float(np.sqrt(np.mean(ws**2))), "wheel_slip_max": float(ws.max()),
               "pitch_max_deg": float(np.abs(res.extra["pitch"][i]).max())}  # fmt: skip
        rec["bump_speed_transient"] = float(np.abs(v[i] - vc)[near[i]].max()) if near[i].any() else None
        out.append(rec)
    return out


def _png(fig: Any) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    return buf.getvalue()


def comparison_figures(world: CompiledScenario, results: dict[tuple[str, str], RunResult],
                       controllers: list[str]) -> dict[str, bytes]:  # fmt: skip
    """Overlaid trajectories, tracking and gap errors per engine, MuJoCo contact series."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figs: dict[str, bytes] = {}
    style = {"embedded": "-", "mujoco": "--"}
    fig, axes = plt.subplots(1, len(controllers), figsize=(6.5 * len(controllers), 4), squeeze=False)
    for ax, c in zip(axes[0], controllers, strict=True):
        ax.plot(world.path.x, world.path.y, color="0.8", lw=3, label="path")
        for e in ENGINES:
            r = results[(e, c)]
            for i, n in enumerate(r.robots):
                ax.plot(r.channel("x")[i], r.channel("y")[i], style[e], lw=0.9, label=f"{n} {e}")
        ax.set_aspect("equal")
        ax.set_title(f"trajectories — {c}")
    axes[0][0].legend(fontsize=7, ncol=2)
    figs["trajectories.png"] = _png(fig)
    plt.close(fig)
    fig, axes = plt.subplots(2, len(controllers), figsize=(6.5 * len(controllers), 6), squeeze=False)
    for j, c in enumerate(controllers):
        for e in ENGINES:
            r = results[(e, c)]
            err = np.hypot(r.channel("x_ref") - r.channel("x"), r.channel("y_ref") - r.channel("y"))
            for i, n in enumerate(r.robots):
                axes[0][j].plot(r.t, err[i], style[e], lw=0.8, label=f"{n} {e}")
            sp = r.channel("s_path")
            L = world.path.length
            for i in range(1, len(r.robots)):
                g = np.mod(sp[i - 1] - sp[i], L) if world.path.closed else sp[i - 1] - sp[i]
                if world.path.closed:
                    g = np.where(g > L / 2, g - L, g)
                axes[1][j].plot(r.t, r.gap - g, style[e], lw=0.8,
                                label=f"{r.robots[i - 1]}-{r.robots[i]} {e}")  # fmt: skip
        axes[0][j].set_title(f"position error (m) — {c}")
        axes[1][j].set_title(f"gap error along the path (m) — {c}")
        axes[1][j].set_xlabel("t (s)")
        axes[0][j].legend(fontsize=7, ncol=2)
        axes[1][j].legend(fontsize=7)
    figs["errors.png"] = _png(fig)
    plt.close(fig)
    fig, axes = plt.subplots(3, len(controllers), figsize=(6.5 * len(controllers), 7.5), squeeze=False,
                             sharex=True)  # fmt: skip
    for j, c in enumerate(controllers):
        r = results[("mujoco", c)]
        x, y = r.channel("x"), r.channel("y")
        for i, n in enumerate(r.robots):
            axes[0][j].plot(r.t, r.extra["lateral_slip"][i], lw=0.8, label=n)
            axes[1][j].plot(r.t, r.extra["wheel_slip_r"][i], lw=0.8, label=f"{n} right")
            axes[1][j].plot(r.t, r.extra["wheel_slip_l"][i], lw=0.8, ls=":", label=f"{n} left")
            axes[2][j].plot(r.t, r.channel("v")[i], lw=0.8, label=n)
            for cx, cy, *_ in world.bumps:
                on = np.hypot(x[i] - cx, y[i] - cy) < 0.5
                if on.any():
                    axes[2][j].fill_between(r.t, 0, 1, where=on, color="gold", alpha=0.3,
                                            transform=axes[2][j].get_xaxis_transform())  # fmt: skip
        axes[0][j].set_title(f"MuJoCo lateral slip (m/s) — {c}")
        axes[1][j].set_title("wheel slip: rim speed − ground speed (m/s)")
        axes[2][j].set_title("speed (m/s); shaded: on a bump")
        axes[2][j].set_xlabel("t (s)")
        for a in axes[:, j]:
            a.legend(fontsize=7, ncol=3)
    figs["contact.png"] = _png(fig)
    plt.close(fig)
    return figs


def _html(title: str, tables: dict[str, pd.DataFrame], contact: pd.DataFrame, info: list[dict[str, Any]],
          figs: dict[str, bytes], notes: list[str]) -> str:  # fmt: skip
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>",
             "<style>body{font-family:sans-serif;max-width:1400px;margin:auto}"
             "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 8px}"
             "img{max-width:100%}</style></head><body>", f"<h1>{html.escape(title)}</h1>"]  # fmt: skip
    parts += [f"<p>{html.escape(n)}</p>" for n in notes]
    parts.append("<h2>Runs</h2>" + pd.DataFrame(info).to_html(index=False, float_format="%.3f"))
    for name, df in tables.items():
        parts.append(f"<h2>{html.escape(name)}</h2>" + df.to_html(index=False, float_format="%.4f"))
    parts.append("<h2>Contact physics (MuJoCo only)</h2>" + contact.to_html(index=False, float_format="%.4f"))
    for name, png in figs.items():
        b64 = base64.b64encode(png).decode()
        parts.append(f"<h3>{html.escape(name)}</h3><img src='data:image/png;base64,{b64}'>")
    parts.append("</body></html>")
    return "\n".join(parts)


def _print(df: pd.DataFrame, title: str) -> None:
    t = Table(title=title, title_justify="left")
    for col in df.columns:
        t.add_column(col, justify="left" if df[col].dtype == object else "right")
    for _, row in df.iterrows():
        t.add_row(*[f"{v:.4f}" if isinstance(v, float) else str(v) for v in row])
    console.print(t)


def compare_engines(spec: str, controllers: list[str] | None, out: Path) -> dict[str, Any]:
    """Run a scenario on both engines and write the sim-to-sim report to ``out``."""
    from platoonlab.engine.mjcf import lateral_mu_mismatch

    world = load_world(spec)
    names = list(controllers) if controllers else list(world.scenario.controllers)
    for n in names:
        world.controller(n)  # validates the names before running anything
    with console.status("running…") as status:
        results, info = run_both(world, names, status)
        metrics = {k: summarize(r) for k, r in results.items()}
        tables = comparison_tables(metrics, names)
        contact_rows = [dict(controller=c, **row) for c in names
                        for row in contact_summary(results[("mujoco", c)], world)]  # fmt: skip
        contact = pd.DataFrame(contact_rows)
        status.update("writing the report…")
        figs = comparison_figures(world, results, names)
    _print(tables["table1_tracking"], "Table I — RMS tracking error (m), embedded vs MuJoCo")
    _print(tables["table2_gap"], "Table II — RMS gap error along the path (m), embedded vs MuJoCo")
    short = {"controller": "ctrl", "lateral_slip_rms": "lat rms", "lateral_slip_max": "lat max",
             "wheel_slip_rms": "wheel rms", "wheel_slip_max": "wheel max", "pitch_max_deg": "pitch max",
             "bump_speed_transient": "bump |v-v_c|"}  # fmt: skip
    _print(contact.rename(columns=short),
           "MuJoCo contact physics: slip (m/s), pitch (deg), bump transient |v − v_c| (m/s)")
    info_rows = [dict(engine=e, controller=c, **v) for (e, c), v in info.items()]
    for row in info_rows:
        if row["diverged"]:
            msg = f"{row['engine']}/{row['controller']}: {row['diverged']}"
            console.print(f"[yellow]{msg}[/]", soft_wrap=True)
    mism = lateral_mu_mismatch(world)
    notes = [
        f"Scenario {world.scenario.name}; embedded engine = DESIGN.md §1 model, MuJoCo = contact physics.",
        "MuJoCo contact friction is isotropic: lateral friction equals the tile's μ"
        + (f"; it differs from arena.lateral_mu = {world.scenario.arena.lateral_mu:g} on: {', '.join(mism)}."
           if mism else "."),  # fmt: skip
        "A diverged run is reported over the samples before its divergence.",
    ]
    report = {
        "scenario": world.scenario.name,
        "status": "diverged" if any(r["diverged"] for r in info_rows) else "completed",
        "controllers": names,
        "runs": info_rows,
        "metrics": {f"{e}/{c}": m for (e, c), m in metrics.items()},
        "contact": contact_rows,
        "notes": notes,
    }
    with atomic_dir(out) as tmp:
        (tmp / "compare.json").write_text(json.dumps(report, indent=2, allow_nan=True))
        for name, df in tables.items():
            df.to_csv(tmp / f"{name}.csv", index=False)
        contact.to_csv(tmp / "contact.csv", index=False)
        # The series of every run, a diverged one up to its divergence.
        pd.concat([r.to_frame().assign(engine=e) for (e, _), r in results.items()],
                  ignore_index=True).to_parquet(tmp / "timeseries.parquet", index=False)  # fmt: skip
        pd.DataFrame(info_rows).to_csv(tmp / "runs.csv", index=False)
        (tmp / "figures").mkdir()
        for name, png in figs.items():
            (tmp / "figures" / name).write_bytes(png)
        (tmp / "report.html").write_text(
            _html(("DIVERGED — " if report["status"] == "diverged" else "")
                  + f"{world.scenario.name}: embedded vs MuJoCo", tables, contact, info_rows, figs, notes)
        )
    console.print(f"wrote {out}/ (compare.json, tables CSV, figures, report.html)")
    return report


def render_run(run_dir: Path, video: Path, follow: str | None, fps: float, duration: float | None,
               controller: str | None, backend: str) -> int:  # fmt: skip
    """Render RUN_DIR's recorded run to ``video``; returns the number of frames."""
    from platoonlab.engine import render

    run_dir = Path(run_dir)
    scen = run_dir / "scenario.toml"
    if not scen.is_file():
        raise ScenarioError(f"RUN_DIR: {str(run_dir)!r} has no scenario.toml (not a run folder)")
    if fps <= 0:
        raise ScenarioError(f"--fps: must be > 0, got {fps:g}")
    if duration is not None and duration <= 0:
        raise ScenarioError(f"--duration: must be > 0 s, got {duration:g}")
    if backend == "auto":
        engine = "embedded"
        mfile = run_dir / "metrics.json"
        if mfile.is_file():
            engine = json.loads(mfile.read_text()).get("engine", "embedded")
        backend = "mujoco" if engine == "mujoco" else "matplotlib"
    if backend not in ("mujoco", "matplotlib"):
        raise ScenarioError(f"--backend: unknown {backend!r}, accepted: auto, mujoco, matplotlib")
    world = load_world(str(scen))
    _, poses = render.load_poses(run_dir, controller)
    if list(poses) != list(world.names):
        raise ScenarioError("RUN_DIR: the robots of timeseries.parquet do not match scenario.toml")
    fn = render.render_mujoco if backend == "mujoco" else render.render_matplotlib
    if backend == "mujoco":
        render.choose_gl_backend()  # before mujoco is imported: it reads MUJOCO_GL once
        try:
            import mujoco  # noqa: F401
        except ModuleNotFoundError:
            raise ScenarioError(
                "--backend mujoco needs the package 'mujoco': pip install 'platoonlab[mujoco]'"
            ) from None
    with console.status(f"rendering with {backend}…"):
        n = fn(world, poses, video, follow=follow, fps=fps, duration=duration)
    console.print(f"wrote {video} ({n} frames at {fps:g} fps, {backend})")
    return n


def register(app: typer.Typer) -> None:
    """Add ``compare-engines`` and ``render`` to ``app``."""

    @app.command("compare-engines")
    def compare_cmd(
        scenario: Annotated[str, typer.Argument(help="A scenario TOML file or built-in name.")],
        controller: ControllersOpt = None,
        out: OutOpt = None,
        force: ForceOpt = False,
    ) -> None:
        """Run a scenario on the embedded and MuJoCo engines and write a sim-to-sim report.

        Exit code 3 when any run diverged (the report is written either way).
        """
        from platoonlab.io import claim_output

        name = Path(scenario).stem if scenario.endswith(".toml") else Path(scenario).name
        target = out_dir(out, f"{name}-compare")
        with claim_output(target, force=force):
            report = compare_engines(scenario, controller, target)
        runs = report["runs"]
        exit_if_diverged(sum(1 for r in runs if r["diverged"]), len(runs))

    @app.command("render")
    def render_cmd(
        run_dir: Annotated[Path, typer.Argument(help="A run folder (platoonlab run/paper output).")],
        video: Annotated[Path, typer.Option("--video", help="Output video: .mp4 or .gif.")],
        follow: Annotated[str | None, typer.Option("--follow", help="Robot to follow.")] = None,
        fps: Annotated[float, typer.Option("--fps", help="Frames per second.")] = 30.0,
        duration: Annotated[float | None, typer.Option("--duration", help="Seconds of the run.")] = None,
        controller: Annotated[str | None, typer.Option("--controller", "-c", help="Which run.")] = None,
        backend: Annotated[str, typer.Option("--backend", help="auto, mujoco or matplotlib.")] = "auto",
    ) -> None:
        """Render a recorded run: MuJoCo offscreen (EGL/OSMesa) or a matplotlib animation."""
        render_run(run_dir, video, follow, fps, duration, controller, backend)

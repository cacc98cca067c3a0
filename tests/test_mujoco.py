"""The MuJoCo engine on real MuJoCo: model generation, contact physics, a full run."""

from __future__ import annotations

import copy
import importlib
import math

import numpy as np
import pytest

from platoonlab.engine.render import RenderBackendError, choose_gl_backend  # noqa: E402

try:  # before mujoco is first imported: it reads MUJOCO_GL once (render tests need it)
    choose_gl_backend()
except RenderBackendError:
    pass
mujoco = pytest.importorskip("mujoco")

from platoonlab.engine import get_engine  # noqa: E402
from platoonlab.engine.mjcf import build_mjcf, floor_tiles, lateral_mu_mismatch  # noqa: E402
from platoonlab.engine.mujoco_engine import MujocoWorld, run  # noqa: E402
from platoonlab.errors import ScenarioError  # noqa: E402
from platoonlab.metrics import summarize  # noqa: E402
from platoonlab.scenario.builtins import BUILTINS  # noqa: E402
from platoonlab.scenario.compile import compile_scenario  # noqa: E402
from platoonlab.scenario.load import builtin, validate  # noqa: E402


def _world(**changes):
    """The paper scenario with top-level sections replaced (a dict per section)."""
    data = copy.deepcopy(BUILTINS["paper"][0]())
    for key, value in changes.items():
        if isinstance(value, dict) and isinstance(data.get(key), dict):
            data[key].update(value)
        else:
            data[key] = value
    return compile_scenario(validate(data))


def _straight_world(zones=(), bumps=(), speed=0.5, duration=10.0):
    return _world(
        path={"kind": "points", "points": [[-5.0, 0.0], [30.0, 0.0]], "closed": False, "spacing": 0.05},
        platoon={"n_robots": 1, "start_s": 2.0, "speed": speed},
        arena={"zones": list(zones), "bumps": list(bumps)},
        timing={"duration": duration},
    )


def _yaw(mw: MujocoWorld) -> float:
    return mw.pose(0)[2]


def test_paper_mjcf_tiles_and_bumps():
    w = compile_scenario(builtin("paper"))
    m = mujoco.MjModel.from_xml_string(build_mjcf(w))
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, i) or "" for i in range(m.ngeom)]
    tiles = [n for n in names if n.startswith("tile_")]
    for z in w.zone_names:  # exactly one tile per zone
        assert tiles.count(f"tile_{z}") == 1
    default = [n for n in tiles if n.startswith("tile_default_")]
    # The four quadrants cover [-20, 20] x [-10, 10]; a 3 m frame of default surface is
    # one strip below, one above and two per row of quadrants at the sides: 6 tiles.
    assert len(default) == 6
    assert len(tiles) == len(w.zone_names) + 6
    assert len([n for n in names if n.startswith("bump_")]) == len(w.bumps) == 2
    assert not any(m.geom_type[i] == mujoco.mjtGeom.mjGEOM_PLANE for i in range(m.ngeom))
    # Tiles have priority over the wheels, so the tile's friction is the contact's.
    q3 = names.index("tile_Q3")
    wheel = names.index("robot1_wheel_r")
    assert m.geom_priority[q3] > m.geom_priority[wheel]
    assert m.geom_friction[q3, 0] == pytest.approx(0.13)
    # Bump top protrudes `height` above the road.
    b = names.index("bump_0")
    assert m.geom_pos[b, 2] + m.geom_size[b, 0] == pytest.approx(0.015)
    assert lateral_mu_mismatch(w) == ["Q3"]


def test_tiles_cover_without_overlap():
    w = compile_scenario(builtin("paper"))
    tiles = floor_tiles(w)
    area = sum((t.xmax - t.xmin) * (t.ymax - t.ymin) for t in tiles)
    x0 = min(t.xmin for t in tiles)
    x1 = max(t.xmax for t in tiles)
    y0 = min(t.ymin for t in tiles)
    y1 = max(t.ymax for t in tiles)
    assert area == pytest.approx((x1 - x0) * (y1 - y0))


def test_straight_command_drives_straight():
    w = _straight_world()
    mw = MujocoWorld(w)
    m, d = mw.model, mw.data
    R = w.robots[0].wheel_radius
    m.dof_damping[mw.wheel_dof[0]] = w.surface0[1] * R * R
    th0 = _yaw(mw)
    x0 = mw.pose(0)[0]
    d.ctrl[mw.act[0]] = 0.015  # equal wheel torques, under the traction limit
    for _ in range(60):
        mujoco.mj_step(m, d, nstep=500)
        if mw.pose(0)[0] - x0 >= 10.0:
            break
    x, y = mw.pose(0)[:2]
    assert x - x0 >= 10.0
    assert abs(math.degrees(_yaw(mw) - th0)) < 0.5
    assert abs(y) < 0.05


def _braking_deceleration(mu_zone_point: tuple[float, float]) -> float:
    """Deceleration of a robot sliding with locked wheels at the given point."""
    w = compile_scenario(builtin("paper"))
    mw = MujocoWorld(w)
    m, d = mw.model, mw.data
    a, b = mw.qadr[0], mw.vadr[0]
    for r in range(1, w.n_robots):  # park the others far away
        d.qpos[mw.qadr[r]] = 16.0
        d.qpos[mw.qadr[r] + 1] = 8.0 - r
    d.qpos[a : a + 2] = mu_zone_point
    d.qpos[a + 3 : a + 7] = (1.0, 0.0, 0.0, 0.0)  # heading +x
    m.dof_damping[mw.wheel_dof[0]] = 1e3  # wheels locked
    mujoco.mj_forward(m, d)
    d.qvel[b] = 1.5
    ts, vs = [], []
    for _ in range(400):
        mujoco.mj_step(m, d, nstep=5)
        v = mw.pose(0)[3]
        if 0.2 < v < 1.2:
            ts.append(d.time)
            vs.append(v)
    slope = np.polyfit(ts, vs, 1)[0]
    return -slope


def test_traction_limit_scales_with_tile_mu():
    dec_q1 = _braking_deceleration((10.0, 6.0))  # Q1, mu 0.10
    dec_q3 = _braking_deceleration((-10.0, -6.0))  # Q3, mu 0.13
    # Locked wheels slide: deceleration = mu g (share of weight on the wheels).
    assert dec_q1 == pytest.approx(0.10 * 9.81, rel=0.1)
    assert dec_q3 / dec_q1 == pytest.approx(0.13 / 0.10, rel=0.05)


def test_bump_gives_velocity_transient():
    bump = {"center": [4.0, 0.0], "axis": [0.0, 1.0], "radius": 1.0, "height": 0.015, "length": 3.0}
    flat = run(_straight_world(duration=20.0), "proposed")
    bumpy = run(_straight_world(bumps=[bump], duration=20.0), "proposed")
    v0, v1 = flat.channel("v")[0], bumpy.channel("v")[0]
    x = bumpy.channel("x")[0]
    near = np.abs(x - 4.0) < 0.6
    assert near.any()
    dv = np.abs(v1 - v0)[near].max()
    # Measured 0.33 m/s at 0.5 m/s (the wheels climb 1.5 cm over 17 cm and drop off the
    # far side; the chassis pitches 6.5 deg); away from the bump the runs differ < 0.01 m/s.
    assert dv > 0.1
    far = np.abs(x - 4.0) > 3.0
    assert np.abs(v1 - v0)[far & (bumpy.t > 5.0)].max() < 0.02
    assert np.abs(bumpy.extra["pitch"][0][near]).max() > 1.0


def _paper_cut(duration: float):
    return _world(timing={"duration": duration, "steady_after": min(5.0, duration / 2)})


def test_paper_step_start_is_grip_limited_on_mujoco():
    # Same first command on both engines (F = 6.0 N: 0.20 N·m on each right wheel, 8x the
    # 0.025 N·m a wheel transmits on mu = 0.1): the embedded plant, which has no grip
    # limit (docs/model.md §3.1), accelerates at 3.4 m/s², MuJoCo's at 0.66-0.69 m/s²
    # (< mu·g), its right wheels slipping by 0.43 m/s after one period (§10.5).
    w = _paper_cut(0.02)
    emb, mj = get_engine("embedded")(w, "proposed"), run(w, "proposed")
    assert emb.log[:, 0] == pytest.approx(mj.log[:, 0], abs=1e-6)  # same start (after settling), same command
    tc = w.scenario.timing.control_period
    mu_g = 0.10 * w.scenario.arena.gravity
    a_emb, a_mj = emb.channel("v")[:, 1] / tc, mj.channel("v")[:, 1] / tc
    assert (a_emb > 3.0 * mu_g).all()
    assert (a_mj < 1.05 * mu_g).all()
    assert (mj.extra["wheel_slip_r"][:, 1] > 0.1).all()  # the right wheel spins from the start


def test_paper_on_mujoco_tracks_like_embedded_once_the_grip_suffices(monkeypatch):
    # The paper's step start asks for a grip of 0.8-1.0 in its first second with this law
    # (the embedded trajectory's force per wheel, m·a and m·v·ω averaged over 0.1 s, over
    # its normal force), so on mu = 0.1 tiles MuJoCo loses robot1 at 6.6 s. With every
    # ground geom's grip raised to 2 and nothing else changed, the MuJoCo plant (masses,
    # inertia, wheel mapping, zones, read-back) runs the same 8 s as the embedded one
    # (RMS 1.02-1.28x): the divergence is the grip, not the model (docs/model.md §10.5).
    from platoonlab.engine import mujoco_engine

    class Grippy(MujocoWorld):
        def __init__(self, world, **kwargs):
            super().__init__(world, **kwargs)
            m = self.model
            for g in range(m.ngeom):
                if (mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or "").startswith(("tile_", "bump_")):
                    m.geom_friction[g, 0] = 2.0

    w = _paper_cut(8.0)
    emb = summarize(get_engine("embedded")(w, "proposed"))
    monkeypatch.setattr(mujoco_engine, "MujocoWorld", Grippy)
    mj = summarize(run(w, "proposed"))  # raises SimulationDiverged on the paper's grip
    for re_, rm in zip(emb["robots"], mj["robots"], strict=True):
        for key in ("rms_x", "rms_y"):
            assert re_[key] / 1.5 < rm[key] < 1.5 * re_[key], key


def test_run_short_slow_paper_has_finite_metrics():
    # paper-slow cut to 10 s, in predecessor_target mode (in predecessor_position robot 3
    # falls behind on MuJoCo and the run diverges at 23-30 s)
    w = _world(platoon={"speed": 0.5, "reference": "predecessor_target"}, timing={"duration": 10.0})
    res = get_engine("mujoco")(w, "proposed")
    assert res.engine == "mujoco"
    assert res.log.shape == (3, 1001, 31)
    s = summarize(res)
    vals = [r["rms_x"] for r in s["robots"]] + [p["rms_gap"] for p in s["pairs"]]
    assert np.all(np.isfinite(vals))
    assert max(vals) < 0.5
    for key in ("lateral_slip", "wheel_slip_r", "wheel_slip_l"):
        assert res.extra[key].shape == (3, 1001)
        assert np.isfinite(res.extra[key]).all()
    frame = res.to_frame()
    assert "lateral_slip" in frame.columns


def test_missing_mujoco_gives_install_hint(monkeypatch):
    real = importlib.import_module

    def fake(name, *args, **kwargs):
        if name == "platoonlab.engine.mujoco_engine":
            raise ModuleNotFoundError("No module named 'mujoco'", name="mujoco")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(importlib, "import_module", fake)
    with pytest.raises(ScenarioError, match=r"pip install 'platoonlab\[mujoco\]'"):
        get_engine("mujoco")


@pytest.mark.parametrize("name", ["slope", "wet-patch", "lugre", "tyre-wear", "rough-road"])
def test_features_the_mujoco_engine_does_not_model_are_refused(name: str) -> None:
    with pytest.raises(ScenarioError, match="engine mujoco: the scenario sets .* --engine embedded"):
        get_engine("mujoco")(compile_scenario(builtin(name)), "proposed")


def test_constant_disturbance_force_lowers_the_open_loop_speed_by_d_over_2c():
    # No Coulomb drag on contact physics: steady v = (F - d) / (2c) with the viscous c·R² damping.
    def steady_speed(d: float) -> float:
        w = _world(
            path={"kind": "points", "points": [[-5.0, 0.0], [60.0, 0.0]], "closed": False, "spacing": 0.05},
            platoon={"n_robots": 1, "start_s": 2.0},
            arena={"zones": [], "bumps": []},
            timing={"duration": 20.0},
            disturbance={"force": d},
            limits={"max_tracking_error": 1e6},
            controllers={"open": {"type": "constant", "force": 0.6}},
        )
        return float(run(w, "open").channel("v")[0, -1])

    free, pushed = steady_speed(0.0), steady_speed(0.3)
    c = 0.3  # the default surface's viscous coefficient per wheel
    assert free == pytest.approx(0.6 / (2 * c), rel=0.05)
    assert free - pushed == pytest.approx(0.3 / (2 * c), rel=0.05)


def _open_loop(**changes):
    base = {
        "path": {"kind": "points", "points": [[-5.0, 0.0], [60.0, 0.0]], "closed": False, "spacing": 0.05},
        "platoon": {"n_robots": 1, "start_s": 2.0},
        "arena": {"zones": [], "bumps": []},
        "timing": {"duration": 20.0},
        "limits": {"max_tracking_error": 1e6},
        "controllers": {"open": {"type": "constant", "force": 0.6}},
    }
    for key, value in changes.items():
        base[key] = {**base.get(key, {}), **value} if isinstance(value, dict) else value
    return _world(**base)


def test_payload_event_changes_the_chassis_mass_on_mujoco():
    # +1 kg at t = 1 s: no Coulomb drag on contact physics, so the steady speed F/(2c)
    # stays, but the speed rise (time constant m/(2c)) slows down.
    event = {"robot": "all", "at": 1.0, "delta_mass": 1.0, "delta_inertia": 0.01}
    light = run(_open_loop(), "open").channel("v")[0]
    heavy = run(_open_loop(platoon={"payload_events": [event]}), "open").channel("v")[0]
    k = 300  # t = 3 s
    assert light[:100] == pytest.approx(heavy[:100], abs=1e-9)  # identical before the event
    assert heavy[k] < light[k] - 0.02
    assert heavy[-1] == pytest.approx(light[-1], rel=0.03)


def test_seeded_sensing_noise_on_mujoco_is_reproducible():
    w = _straight_world(duration=6.0)
    noisy = compile_scenario(
        validate(
            {**w.scenario.model_dump(mode="json"), "sensing": {"position": 0.01, "speed": 0.02, "seed": 3}}
        )
    )
    a, b = run(noisy, "proposed"), run(noisy, "proposed")
    clean = run(w, "proposed")
    assert np.array_equal(a.log, b.log)
    assert not np.array_equal(a.log, clean.log)


def test_lossy_channel_on_mujoco_changes_only_the_followers():
    base = _straight_world(duration=6.0).scenario.model_dump(mode="json")
    base["platoon"].update(n_robots=2, start_s=3.0, reference="predecessor_position")
    clean = run(compile_scenario(validate(base)), "proposed")
    lossy = run(
        compile_scenario(validate({**base, "communication": {"delay": 5, "loss": 0.3, "seed": 2}})),
        "proposed",
    )
    assert np.array_equal(clean.channel("x")[0], lossy.channel("x")[0])  # the leader has no channel
    assert not np.array_equal(clean.channel("s_ref")[1], lossy.channel("s_ref")[1])

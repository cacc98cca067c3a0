"""The control loop's timing: sensing rate, odometry, actuator delay (docs/model.md §5.5, §5.6)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import cli_exit, scenario_dict, straight_world, world_from

from platoonlab.engine import embedded
from platoonlab.engine.batch import OB_THM, OB_VM, OB_XM, OB_YM
from platoonlab.model.robot import wheel_torques


def _paper(duration: float = 1.0, **tables) -> dict:
    return scenario_dict("paper-short", timing__duration=duration, timing__steady_after=0.5) | tables


def _stepped(world, controller: str) -> dict[str, np.ndarray]:
    """Step a world period by period: the true state, what the law saw, output and applied torques."""
    eb = embedded.EmbeddedBatch([world], [world.controller(controller)], log=True)
    b = eb.batch
    rows: dict[str, list] = {
        k: [] for k in ("x", "y", "theta", "v", "xm", "ym", "thm", "vm", "F", "tau", "tq_r", "tq_l")
    }
    while not eb.done:
        st = b.state
        for key, arr in (("x", st.x), ("y", st.y), ("theta", st.theta), ("v", st.v)):
            rows[key].append(arr[:, 0].copy())
        eb.advance(1)
        obs = b.rec.obs[0]
        for key, col in (("xm", OB_XM), ("ym", OB_YM), ("thm", OB_THM), ("vm", OB_VM)):
            rows[key].append(obs[:, col].copy())
        rows["F"].append(b.rec.out[0, :, 0].copy())
        rows["tau"].append(b.rec.out[0, :, 1].copy())
        rows["tq_r"].append(b.mem.tq_r[:, 0].copy())
        rows["tq_l"].append(b.mem.tq_l[:, 0].copy())
    return {k: np.array(v) for k, v in rows.items()}  # (K, R)


def test_defaults_and_neutral_values_build_no_loop_and_change_no_bit() -> None:
    plain = embedded.run(world_from(_paper()), "proposed")
    neutral = world_from(_paper(sensing={"rate": 100.0}, actuation={"delay": 0}))
    from platoonlab.engine.packing import pack

    assert pack([neutral], [neutral.controller("proposed")], log=False)[0].loop is None
    assert np.array_equal(embedded.run(neutral, "proposed").log, plain.log)


def test_actuator_delay_shifts_the_commanded_torques_by_d_periods() -> None:
    """τ_applied(t_k) = τ_cmd(t_{k−D}), 0 before t_D, in closed loop (docs/model.md §5.6).

    D = 1: at the paper's gains the proposed law runs away within 0.35 s with D = 2 or 3.
    """
    D = 1
    world = world_from(_paper(actuation={"delay": D}))
    s = _stepped(world, "proposed")
    R = s["F"].shape[1]
    cmd = np.zeros((s["F"].shape[0], R, 2))
    for k in range(cmd.shape[0]):
        for r in range(R):
            rob = world.robots[r]
            cmd[k, r] = wheel_torques(
                s["F"][k, r], s["tau"][k, r], rob.wheel_radius, rob.half_track, rob.torque_limit
            )
    applied = np.stack([s["tq_r"], s["tq_l"]], axis=-1)
    assert np.all(applied[:D] == 0.0)
    assert np.array_equal(applied[D:], cmd[:-D])
    assert np.any(cmd[:-D] != cmd[D:])  # the law's output does change over D periods


def test_sensing_rate_holds_the_measurement_between_refreshes() -> None:
    """30 Hz at T_c = 10 ms: M = 3, the measured state is the true one of t_{3⌊k/3⌋} (§5.5)."""
    world = world_from(_paper(sensing={"rate": 30.0}))
    assert world.scenario.sensing.hold_periods(0.01) == 3
    s = _stepped(world, "proposed")
    k = np.arange(s["x"].shape[0])
    src = 3 * (k // 3)
    for meas, true in (("xm", "x"), ("ym", "y"), ("thm", "theta"), ("vm", "v")):
        assert np.array_equal(s[meas], s[true][src]), meas
    assert np.any(s["x"][1:] != s["x"][:-1])
    # the rate is snapped to whole periods: 40 Hz → M = round(2.5) = 2, 1 Hz at 10 ms → 100
    data = _paper(sensing={"rate": 40.0})
    assert world_from(data).scenario.sensing.hold_periods(0.01) == 2


def test_odometry_without_error_is_the_true_pose_to_integration_accuracy() -> None:
    world = world_from(_paper(duration=3.0, sensing={"odometry": {}}))
    s = _stepped(world, "proposed")
    err = np.hypot(s["xm"] - s["x"], s["ym"] - s["y"])
    assert err.max() < 2e-4
    assert np.abs(s["thm"] - s["theta"]).max() < 2e-4
    assert np.abs(s["vm"] - s["v"]).max() < 1e-12


@pytest.mark.parametrize("eps", [0.02, -0.01])
def test_odometry_radius_error_grows_linearly_with_distance(eps: float) -> None:
    """ε_r = ε_l = ε on a straight roll: x̂ − x_0 = (1 + ε)(x̂⁰ − x_0), an error ε·s (§5.5)."""
    exact = _stepped(straight_world(duration=2.0, sensing={"odometry": {}}), "open")
    world = straight_world(
        duration=2.0, sensing={"odometry": {"right_radius_error": eps, "left_radius_error": eps}}
    )
    s = _stepped(world, "open")
    x0 = s["x"][0, 0]
    dist = s["x"][:, 0] - x0
    assert dist[-1] > 1.0
    # the same plant (open loop): the odometry is the error-free one scaled by 1 + ε
    assert np.array_equal(s["x"], exact["x"])
    np.testing.assert_allclose(
        s["xm"][:, 0] - x0, (1 + eps) * (exact["xm"][:, 0] - x0), rtol=1e-12, atol=1e-12
    )
    # and the error-free one is the true position to the trapezoid's accuracy
    assert np.abs(exact["xm"][:, 0] - s["x"][:, 0]).max() < 5e-5
    err = s["xm"][:, 0] - s["x"][:, 0]
    np.testing.assert_allclose(err[50:], eps * dist[50:], rtol=0.01)
    np.testing.assert_allclose(s["vm"][:, 0], (1 + eps) * s["v"][:, 0], rtol=1e-12, atol=1e-15)


def test_odometry_radius_mismatch_drifts_the_heading_with_distance() -> None:
    """ε_r = −ε_l = ε straight: θ̂ − θ = 2ε s / (2L(1 + ε_b)) = ε s / (L (1 + ε_b)) (§5.5)."""
    eps, eb = 0.01, 0.05
    world = straight_world(
        duration=2.0,
        sensing={"odometry": {"right_radius_error": eps, "left_radius_error": -eps, "track_error": eb}},
    )
    s = _stepped(world, "open")
    dist = s["x"][:, 0] - s["x"][0, 0]
    L = world.robots[0].half_track
    np.testing.assert_allclose(s["thm"][:, 0] - s["theta"][:, 0], eps * dist / (L * (1 + eb)), atol=1e-6)


@pytest.mark.parametrize(
    ("table", "field"),
    [
        ({"sensing": {"rate": 150.0}}, "sensing.rate"),
        ({"sensing": {"rate": 0.0}}, "sensing.rate"),
        ({"sensing": {"odometry": {"track_error": 0.9}}}, "sensing.odometry.track_error"),
        ({"sensing": {"odometry": {"radius": 0.1}}}, "sensing.odometry.radius"),
        ({"actuation": {"delay": -1}}, "actuation.delay"),
        ({"actuation": {"delay": 1.5}}, "actuation.delay"),
    ],
)
def test_bad_values_name_the_field_and_exit_2(table: dict, field: str, tmp_path, capsys) -> None:
    from platoonlab.scenario import to_toml, validate

    good = to_toml(validate(_paper()))
    extra = "\n".join(_toml_table(k, v) for k, v in table.items())
    path = tmp_path / "bad.toml"
    path.write_text(good + "\n" + extra + "\n", encoding="utf-8")
    assert cli_exit("run", str(path), "--out", str(tmp_path / "out"), "--no-figures") == 2
    err = capsys.readouterr().err.strip()
    assert field in err and len(err.splitlines()) == 1, err


def _toml_table(name: str, body: dict) -> str:
    lines = [f"[{name}]"]
    subs = []
    for key, value in body.items():
        if isinstance(value, dict):
            subs.append(_toml_table(f"{name}.{key}", value))
        else:
            lines.append(f"{key} = {value!r}")
    return "\n".join(lines + subs)


def test_scenario_show_prints_the_new_fields(capsys) -> None:
    assert cli_exit("scenario", "show", "paper-short") == 0
    out = capsys.readouterr().out
    assert "[actuation]" in out and "delay = 0" in out
    for field in ("rate", "right_radius_error", "left_radius_error", "track_error"):
        assert field in out, field


@pytest.mark.parametrize(("engine", "needs"), [("mujoco_engine", "mujoco"), ("dart_engine", "dartpy")])
def test_contact_engine_delay_hold_and_odometry(engine: str, needs: str) -> None:
    """On MuJoCo (and DART where it is installed) the same step: the applied torque is the
    command D periods late, and v_m = e_v + v_c is the odometry's (1 + ε) v, held M periods."""
    pytest.importorskip(needs)
    eng = pytest.importorskip(f"platoonlab.engine.{engine}")
    D = 5
    plain = eng.run(straight_world(duration=0.3), "open")
    late = eng.run(straight_world(duration=0.3, actuation={"delay": D}), "open")
    tq = plain.channel("tau_r")[0]
    assert np.all(late.channel("tau_r")[0, :D] == 0.0)
    assert np.array_equal(late.channel("tau_r")[0, D:], tq[:-D])
    # the robot starts D periods later and then moves as the undelayed one did
    np.testing.assert_allclose(late.channel("x")[0, D:], plain.channel("x")[0, :-D], atol=2e-4)
    eps = 0.02
    held = eng.run(
        straight_world(
            duration=0.3,
            sensing={"rate": 25.0, "odometry": {"right_radius_error": eps, "left_radius_error": eps}},
        ),
        "open",
    )
    vm = held.channel("e_v")[0] + held.channel("v_c")[0]
    k = np.arange(vm.shape[0])
    np.testing.assert_allclose(vm, (1 + eps) * held.channel("v")[0][4 * (k // 4)], rtol=1e-9, atol=1e-12)

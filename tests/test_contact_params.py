"""The ``[contact]`` table on MuJoCo and DART, and the TurtleBot3 presets (docs/model.md §2.5, §10.7)."""

from __future__ import annotations

import copy
import math
import warnings

import numpy as np
import pytest

from platoonlab.errors import PlatoonlabNote, ScenarioError
from platoonlab.model.robot import PRESETS
from platoonlab.scenario.builtins import BUILTINS
from platoonlab.scenario.compile import compile_scenario
from platoonlab.scenario.contact import ContactConfig, resolve_contact
from platoonlab.scenario.load import validate


def _data(contact=None, mu=None, heading=0.0, duration=2.0, preset=None):
    """The paper robot alone on a straight path, one zone of μ ``mu`` under everything."""
    data = copy.deepcopy(BUILTINS["paper"][0]())
    c, s = math.cos(heading), math.sin(heading)
    data["path"] = {
        "kind": "points",
        "points": [[-5.0 * c, -5.0 * s], [30.0 * c, 30.0 * s]],
        "closed": False,
        "spacing": 0.05,
    }
    data["platoon"].update({"n_robots": 1, "start_s": 2.0, "speed": 0.5})
    if preset is not None:
        data["platoon"]["robot"] = {"preset": preset, "payload": 0.0}
    zones = [] if mu is None else [{"name": "Z", "x": [-40, 40], "y": [-40, 40], "mu": mu, "c": 0.3}]
    data["arena"].update({"zones": zones, "bumps": []})
    data["timing"].update({"duration": duration, "steady_after": duration / 2})
    if contact is not None:
        data["contact"] = contact
    return data


def _world(contact=None, **kw):
    return compile_scenario(validate(_data(contact, **kw)))


# --- the table ------------------------------------------------------------------------------


def test_turtlebot3_profile_resolves_to_gazebos_five_values_and_fields_override_it():
    # turtlebot3_description's wheel <gazebo> blocks: mu1 = mu2 = 0.1, kp 5e5, kd 10, minDepth 1 mm,
    # maxVel 0.1 m/s; an explicit field wins; "default" and no table leave every value unset.
    tb3 = resolve_contact(ContactConfig(profile="turtlebot3"))
    assert (tb3.wheel_mu, tb3.stiffness, tb3.damping, tb3.min_depth, tb3.max_velocity) == (
        0.1,
        5e5,
        10.0,
        0.001,
        0.1,
    )
    assert tb3.cone == "pyramid" and tb3.explicit == frozenset()
    over = resolve_contact(ContactConfig(profile="turtlebot3", wheel_mu=0.2, cone="round"))
    assert (over.wheel_mu, over.stiffness, over.cone) == (0.2, 5e5, "round")
    assert over.explicit == {"wheel_mu", "cone"}
    for none in (resolve_contact(None), resolve_contact(ContactConfig())):
        assert (none.wheel_mu, none.stiffness, none.damping, none.min_depth, none.max_velocity) == (None,) * 5


@pytest.mark.parametrize(
    ("table", "field", "accepts"),
    [
        ({"stiffness": -5e5}, "contact.stiffness", "greater than 0"),
        ({"cone": "elliptic"}, "contact.cone", "'pyramid' or 'round'"),
        ({"profile": "turtlebot"}, "contact.profile", "'default' or 'turtlebot3'"),
        ({"wheel_mu": 0.0}, "contact.wheel_mu", "greater than 0"),
        ({"damping": -1.0}, "contact.damping", "greater than or equal to 0"),
        ({"kp": 5e5}, "contact.kp", "unknown key; accepted keys: cone, damping"),
    ],
)
def test_bad_contact_values_are_one_line_naming_the_field(table, field, accepts):
    with pytest.raises(ScenarioError) as info:
        validate(_data(table))
    msg = str(info.value)
    assert f"{field}: " in msg and accepts in msg and "\n" not in msg


def test_presets_are_the_urdf_totals():
    # ROBOTIS' turtlebot3_description (noetic): base, two wheels, caster(s) and the LDS, parallel
    # axis to the axle centre; the Waffle's camera has no inertial. Summed by hand here.
    w_mass, w_yaw = 2.8498940e-02, 1.1192413e-05
    burger_m = 8.2573504e-01 + 2 * w_mass + 0.005 + 0.114
    burger_j = (
        2.0064271e-03 + 2 * (w_yaw + w_mass * 0.08**2) + 0.001 + 0.005 * 0.081**2 + 0.001 + 0.114 * 0.032**2
    )
    waffle_m = 1.3729096 + 2 * w_mass + 2 * 0.005 + 0.114
    waffle_j = (
        1.4612727e-02
        + 2 * (w_yaw + w_mass * 0.144**2)
        + 2 * (0.001 + 0.005 * (0.177**2 + 0.064**2))
        + 0.001
        + 0.114 * 0.064**2
    )
    b, w = PRESETS["burger"], PRESETS["waffle"]
    urdf = {"burger": (burger_m, burger_j, 0.080), "waffle": (waffle_m, waffle_j, 0.144)}
    for name, (mass, inertia, half_track) in urdf.items():
        p = PRESETS[name]
        assert (p.mass, p.inertia, p.half_track, p.wheel_radius) == pytest.approx(
            (mass, inertia, half_track, 0.033)
        )
    assert b.mass == pytest.approx(1.00173, abs=1e-5) and b.inertia == pytest.approx(0.0045431, abs=1e-7)
    assert w.mass == pytest.approx(1.55391, abs=1e-5) and w.inertia == pytest.approx(0.0196382, abs=1e-7)
    p = PRESETS["paper"]
    assert (p.mass, p.inertia, p.wheel_radius, p.half_track) == (1.64, 0.024, 0.033, 0.1435)


def test_sweep_dotted_overrides_reach_an_absent_contact_table():
    from platoonlab.sweep import expand, parse_sweep

    spec = parse_sweep(
        {
            "base": "soft-start",
            "controllers": ["proposed"],
            "engine": "embedded",
            "fixed": {"contact.profile": "turtlebot3"},
            "factors": {"contact.wheel_mu": {"values": [0.1, 0.2]}},
        }
    )
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        runs = expand(spec).runs
    assert [r.scenario["contact"]["wheel_mu"] for r in runs] == [0.1, 0.2]
    assert {r.scenario["contact"]["profile"] for r in runs} == {"turtlebot3"}
    notes = [str(x.message) for x in seen if issubclass(x.category, PlatoonlabNote)]
    assert len(notes) == 1 and "embedded engine has no contact model" in notes[0]  # once, not per run


def test_embedded_engine_ignores_the_table_with_one_note():
    from platoonlab.cli.compare_cmds import _notes
    from platoonlab.pipeline import run_experiment

    w = _world({"profile": "turtlebot3"}, duration=0.1)
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        run_experiment(w, ["proposed"], ensemble=1)
    notes = [str(x.message) for x in seen if issubclass(x.category, PlatoonlabNote)]
    assert len(notes) == 1 and "\n" not in notes[0]
    assert notes[0].startswith("contact: ") and "embedded engine has no contact model" in notes[0]
    assert any("ignores it" in n for n in _notes(w, ["embedded", "mujoco"], [], []))
    assert not any("contact:" in n for n in _notes(_world(), ["embedded", "mujoco"], [], []))


# --- MuJoCo ---------------------------------------------------------------------------------


def _mj_slip(w, tau: float, steps: int = 500) -> float:
    """Right-wheel slip (rim speed − ground speed, m/s) after ``steps`` ms of equal held torques."""
    mujoco = pytest.importorskip("mujoco")
    from platoonlab.engine.mujoco_engine import MujocoWorld

    mw = MujocoWorld(w)
    m, d = mw.model, mw.data
    for j in range(2):
        d.ctrl[mw.act[0, j]] = tau
        m.dof_damping[mw.wheel_dof[0, j]] = 0.0
    mujoco.mj_step(m, d, nstep=steps)
    return float(d.qvel[mw.wheel_dof[0, 0]] * w.robots[0].wheel_radius - mw.pose(0)[3])


def _threshold(spin: float, mu: float = 0.1) -> float:
    """τ* = μ N_w R m_eff / (2 m'), N_w lightened by the pitch moments (as tests/test_dart.py)."""
    from platoonlab.engine.mjcf import CASTER_ARM, CASTER_LOAD, COM_HEIGHT, WHEEL_MASS

    p = PRESETS["paper"]
    R, g = p.wheel_radius, 9.81
    m_eff = p.mass + 2 * spin / R**2
    h = R + COM_HEIGHT * (p.mass - 2 * WHEEL_MASS) / p.mass
    lighter = mu * (p.mass * h + 2 * spin / R) / CASTER_ARM
    return mu * p.mass * g * (1 - CASTER_LOAD) * R * m_eff / (2 * (p.mass + lighter))


def test_mujoco_wheel_mu_on_a_013_tile_grips_at_01():
    # min(0.1, 0.13) = 0.1: the switch from rolling to slipping sits at τ* = 0.0278 N·m (μ 0.1),
    # not at the 0.13 tile's 0.036 (measured: creep 2.6e-3 m/s at 0.027, slip 0.046 at 0.028;
    # the same numbers to the last bit as a μ 0.1 tile).
    from platoonlab.engine.mjcf import WHEEL_ARMATURE, WHEEL_MASS

    tau = _threshold(0.4 * WHEEL_MASS * 0.033**2 + WHEEL_ARMATURE)
    assert 0.027 < tau < 0.029
    worn = _world({"wheel_mu": 0.1}, mu=0.13)
    below, above = _mj_slip(worn, 0.95 * tau), _mj_slip(worn, 1.05 * tau)
    assert abs(below) < 0.005 and above > 0.05
    assert above == _mj_slip(_world(mu=0.1), 1.05 * tau)
    assert abs(_mj_slip(_world(mu=0.13), 1.05 * tau)) < 0.005  # the tile alone still grips


def _wheel_penetration(w, steps: int = 3000) -> tuple[float, float]:
    """Mean and spread of the wheels' penetration (m) over the last second of 3 s at rest."""
    mujoco = pytest.importorskip("mujoco")
    from platoonlab.engine.mujoco_engine import MujocoWorld

    mw = MujocoWorld(w, settle=False)
    m, d = mw.model, mw.data
    wheels = {mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"robot1_wheel_{s}") for s in "rl"}
    pen = []
    for k in range(steps):
        mujoco.mj_step(m, d)
        if k >= steps - 1000:
            pen.append(np.mean([-c.dist for c in d.contact[: d.ncon] if {c.geom1, c.geom2} & wheels]))
    return float(np.mean(pen)), float(np.std(pen))


def test_mujoco_stiffness_sets_the_static_penetration_per_unit_mass():
    # solref "-kp -kd" is MuJoCo's direct form, a reference acceleration: at rest a contact
    # sinks by (1 − d)·dmax²·a/(kp·d²) (d = 0.9, dmax = 0.95, a ≈ g), the same for any mass,
    # not Gazebo's N/kp. Measured 1.150e-5 m at kp 1e5 (paper robot, 1.64 kg), 1.145e-5 on the
    # burger (1.00 kg), 2.874e-6 at 4e5; N/kp would be 7.6e-5 m.
    d, dmax, g = 0.9, 0.95, 9.81
    pen1, spread = _wheel_penetration(_world({"stiffness": 1e5, "damping": 1000.0}))
    pen4, _ = _wheel_penetration(_world({"stiffness": 4e5, "damping": 1000.0}))
    light, _ = _wheel_penetration(_world({"stiffness": 1e5, "damping": 1000.0}, preset="burger"))
    assert spread < 1e-9
    assert pen1 / pen4 == pytest.approx(4.0, rel=1e-3)
    assert pen1 == pytest.approx((1 - d) * dmax**2 * g / (1e5 * d**2), rel=0.1)
    assert light == pytest.approx(pen1, rel=0.01)  # m·g/kp would be 1.64x apart
    n_wheel = 0.95 * PRESETS["paper"].mass * g / 2
    assert pen1 < n_wheel / 1e5 / 5


def test_mujoco_refuses_min_depth_set_explicitly_and_leaves_the_profiles_out():
    from platoonlab.engine.mjcf import build_mjcf

    with pytest.raises(ScenarioError) as info:
        build_mjcf(_world({"min_depth": 0.001}))
    assert str(info.value).startswith("engine mujoco: contact.min_depth: ") and "\n" not in str(info.value)
    # the profile's kp/kd bounce in MuJoCo's per-unit-mass solref: left out, the wheel μ kept
    xml = build_mjcf(_world({"profile": "turtlebot3"}, mu=0.13))
    assert "solref" not in xml and 'friction="0.1 0.0001' in xml and 'friction="0.13' not in xml
    assert xml == build_mjcf(_world({"wheel_mu": 0.1}, mu=0.13))
    # set in the table itself, kp and kd are mapped
    xml = build_mjcf(_world({"profile": "turtlebot3", "stiffness": 5e5, "damping": 10.0}, mu=0.13))
    assert 'solref="-500000 -10"' in xml


def test_mujoco_default_contact_is_bit_identical():
    pytest.importorskip("mujoco")
    from platoonlab.engine.mjcf import build_mjcf
    from platoonlab.engine.mujoco_engine import run

    paper = copy.deepcopy(BUILTINS["paper"][0]())
    plain = compile_scenario(validate(paper))
    default = compile_scenario(validate({**paper, "contact": {"profile": "default", "cone": "round"}}))
    assert build_mjcf(default) == build_mjcf(plain)
    a, b = _world(duration=0.5), _world({"profile": "default"}, duration=0.5)
    ra, rb = run(a, "proposed"), run(b, "proposed")
    assert ra.log.tobytes() == rb.log.tobytes()


# --- DART -----------------------------------------------------------------------------------


def _dart_slip(w, tau: float, steps: int = 500) -> float:
    pytest.importorskip("dartpy")
    from platoonlab.engine.dart_engine import DartWorld

    dw = DartWorld(w)
    rb = dw.robots[0]
    for j in rb.wheels:
        j.setForce(0, tau)
        j.setDampingCoefficient(0, 0.0)
    dw.step(steps)
    return float(rb.wheels[0].getVelocity(0) * w.robots[0].wheel_radius - rb.pose()[3])


def test_dart_wheel_mu_on_a_013_tile_grips_at_01():
    # DART takes the smaller of the two shapes' μ: a 0.1 wheel on the 0.13 tile switches at
    # τ* = 0.0278 N·m (measured slip 4e-8 m/s at 0.027, 8.8e-3 at 0.028, as a μ 0.1 tile).
    from platoonlab.engine.mjcf import WHEEL_ARMATURE, WHEEL_MASS

    tau = _threshold(0.5 * WHEEL_MASS * 0.033**2 + WHEEL_ARMATURE)
    worn = _world({"wheel_mu": 0.1}, mu=0.13)
    below, above = _dart_slip(worn, 0.95 * tau), _dart_slip(worn, 1.05 * tau)
    assert abs(below) < 1e-4 and above > 0.05
    assert above == _dart_slip(_world(mu=0.1), 1.05 * tau)
    assert abs(_dart_slip(_world(mu=0.13), 1.05 * tau)) < 1e-4


def _dart_slip_acceleration(contact, heading: float) -> float:
    pytest.importorskip("dartpy")
    from platoonlab.engine.dart_engine import DartWorld

    dw = DartWorld(_world(contact, heading=heading))  # the cone from the scenario only
    rb = dw.robots[0]
    for j in rb.wheels:
        j.setForce(0, 0.1)
    dw.step(100)
    v0 = rb.pose()[3]
    dw.step(500)
    return (rb.pose()[3] - v0) / 0.5


def test_dart_cone_from_the_scenario():
    # Slipping wheels at 45° against 0°: the pyramid grips √2 more (1.414x), the round cone of
    # contact.cone = "round" the same (to 1e-3).
    round_ = {"cone": "round"}
    pyr = _dart_slip_acceleration(None, math.pi / 4) / _dart_slip_acceleration(None, 0.0)
    rnd = _dart_slip_acceleration(round_, math.pi / 4) / _dart_slip_acceleration(round_, 0.0)
    assert pyr == pytest.approx(math.sqrt(2.0), rel=0.01)
    assert rnd == pytest.approx(1.0, abs=1e-3)


def test_dart_refuses_stiffness_set_explicitly_and_runs_the_profile():
    pytest.importorskip("dartpy")
    from platoonlab.engine.dart_engine import run

    with pytest.raises(ScenarioError) as info:
        run(_world({"stiffness": 5e5}, duration=0.1), "proposed")
    assert str(info.value).startswith("engine dart: contact.stiffness: ") and "\n" not in str(info.value)
    res = run(_world({"profile": "turtlebot3"}, duration=0.1), "proposed")
    assert res.log.shape[1] == 11


def test_dart_cli_exit_2_on_a_field_it_cannot_honour(tmp_path, capsys):
    pytest.importorskip("dartpy")
    from platoonlab.cli import app
    from platoonlab.cli.common import run_app
    from platoonlab.scenario import to_toml

    f = tmp_path / "kp.toml"
    f.write_text(to_toml(validate(_data({"damping": 10.0}, duration=0.1))))
    rc = run_app(app, ["run", str(f), "--engine", "dart", "--no-figures", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 2 and "contact.damping" in err and "engine dart" in err


def test_dart_default_contact_is_bit_identical():
    pytest.importorskip("dartpy")
    from platoonlab.engine.dart_engine import run

    ra = run(_world(duration=0.5), "proposed")
    rb = run(_world({"profile": "default", "cone": "pyramid"}, duration=0.5), "proposed")
    assert ra.log.tobytes() == rb.log.tobytes()
    assert all(ra.extra[k].tobytes() == rb.extra[k].tobytes() for k in ra.extra)

"""An arena-wide slope on MuJoCo and DART as tilted gravity (docs/model.md §4.3, §10.5)."""

from __future__ import annotations

import copy
import hashlib
import math

import numpy as np
import pytest

pytest.importorskip("mujoco")
pytest.importorskip("dartpy")

from conftest import cli_exit  # noqa: E402

from platoonlab.engine import get_engine  # noqa: E402
from platoonlab.engine.contact_model import WHEEL_ARMATURE, WHEEL_MASS  # noqa: E402
from platoonlab.engine.dart_model import dart_world  # noqa: E402
from platoonlab.engine.mjcf import build_mjcf  # noqa: E402
from platoonlab.errors import ScenarioError  # noqa: E402
from platoonlab.scenario.builtins import BUILTINS  # noqa: E402
from platoonlab.scenario.compile import compile_scenario  # noqa: E402
from platoonlab.scenario.load import builtin, to_toml, validate  # noqa: E402

BETA = math.radians(5.0)
G = 9.81


def _data(direction=(1.0, 0.0), mu=1.0, slopes=None, duration=1.0):
    """The paper robot alone at rest on a straight path along x, zero torque, one 5° slope.

    The default surface has μ = ``mu`` and no viscous term (c = 0); the slope is the
    default 1000 m × 1000 m rectangle, rising along ``direction``, unless ``slopes`` is given.
    """
    d = copy.deepcopy(BUILTINS["paper"][0]())
    d["path"] = {"kind": "points", "points": [[-5.0, 0.0], [30.0, 0.0]], "closed": False, "spacing": 0.05}
    d["platoon"].update({"n_robots": 1, "start_s": 2.0})
    if slopes is None:
        slopes = [{"direction": list(direction), "angle_deg": math.degrees(BETA)}]
    d["arena"].update(
        {"zones": [], "bumps": [], "default": {"mu": mu, "c": 0.0}, "lateral_mu": mu, "slopes": slopes}
    )
    d["timing"].update({"duration": duration, "steady_after": duration / 2})
    d["limits"] = {"max_tracking_error": 1e6}
    d["controllers"] = {"open": {"type": "constant", "force": 0.0}}
    return d


def _run(engine: str, **kw):
    return get_engine(engine)(compile_scenario(validate(_data(**kw))), "open")


def _m_ratio() -> float:
    """m / m_eff of the contact engines' rolling robot, m_eff = m + 2 I_w/R² (wheel spin + armature)."""
    p = compile_scenario(builtin("paper")).robots[0]
    spin = 0.5 * WHEEL_MASS * p.wheel_radius**2 + WHEEL_ARMATURE
    return p.mass / (p.mass + 2 * spin / p.wheel_radius**2)


@pytest.mark.parametrize("engine", ["mujoco", "dart"])
def test_frictionless_robot_slides_down_at_the_embedded_engines_g_sin_beta(engine):
    # μ = c = 0: no grip, no drag on any engine; the embedded plant's v' = -g sin β exactly
    # (docs/model.md §4.1), the contact engines' along-surface speed under the tilted gravity.
    # Measured at 1 s: embedded -0.854998, DART -0.854998, MuJoCo -0.854905 (1.1e-4 rel).
    emb = _run("embedded", mu=0.0).channel("v")[0, -1]
    v = _run(engine, mu=0.0).channel("v")[0, -1]
    assert emb == pytest.approx(-G * math.sin(BETA), rel=1e-6)
    assert v == pytest.approx(emb, rel=0.002)


@pytest.mark.parametrize("engine", ["mujoco", "dart"])
def test_robot_rolls_down_a_slope_along_its_heading_as_m_g_sin_beta_over_m_eff(engine):
    # With grip (μ = 1) the wheels roll: (m + 2I_w/R²) v' = -m g sin β, v(1 s) = -0.7484 m/s.
    # Measured: DART -0.748375 (2e-6 rel), MuJoCo -0.751347 (+0.4 %). The embedded plant has no
    # wheel spin inertia and its Coulomb term is a drag, not a grip: μ N > m g sin β holds it.
    r = _run(engine)
    v = r.channel("v")[0]
    pred = -G * math.sin(BETA) * _m_ratio()
    assert v[-1] == pytest.approx(pred, rel=0.01)
    assert np.abs(r.extra["wheel_slip_r"][0]).max() < 0.01 * abs(pred)  # rolling, not sliding
    assert np.abs(r.channel("y")[0]).max() < 1e-9


@pytest.mark.parametrize("engine", ["mujoco", "dart"])
def test_across_the_slope_the_robot_does_not_accelerate_along_its_heading(engine):
    # u ⟂ heading: no gravity along the heading (the embedded plant's v stays 0 exactly). The
    # COM sits 6 mm behind the axle (the caster's 5 %), so on MuJoCo (no torsional friction) the
    # rear swings downhill, θ(1 s) = 0.147 rad, and only then does gravity act along the heading,
    # v' = -(m/m_eff) g sin β (u · t̂(θ)); DART's line contacts hold the yaw (θ 3e-6 rad).
    assert np.all(_run("embedded", direction=(0.0, 1.0)).channel("v")[0] == 0.0)
    r = _run(engine, direction=(0.0, 1.0))
    v, th = r.channel("v")[0], r.channel("theta")[0]
    dt = float(r.t[1] - r.t[0])
    a = -G * math.sin(BETA) * _m_ratio() * np.sin(th)  # u · t̂ = sin θ for u = (0, 1)
    pred = np.concatenate([[0.0], np.cumsum((a[1:] + a[:-1]) / 2) * dt])
    downhill = G * math.sin(BETA) * _m_ratio() * r.t
    assert np.abs(v[:21]).max() < 0.01 * downhill[20]  # the first 0.2 s: < 1 % of rolling downhill
    assert np.abs(v - pred).max() < 0.1 * np.abs(pred).max() + 1e-4


@pytest.mark.parametrize(
    "slopes",
    [
        [{"direction": [1.0, 0.0], "angle_deg": 5.0, "length": 1.0, "width": 1.0}],
        [{"direction": [1.0, 0.0], "angle_deg": 5.0}, {"direction": [0.0, 1.0], "angle_deg": 2.0}],
    ],
)
@pytest.mark.parametrize("engine", ["mujoco", "dart"])
def test_a_partial_slope_or_two_slopes_are_refused_in_one_line(engine, slopes):
    with pytest.raises(ScenarioError, match=f"engine {engine}: the scenario sets arena.slopes") as info:
        get_engine(engine)(compile_scenario(validate(_data(slopes=slopes))), "open")
    assert "tilted geometry with edges" in str(info.value) and "\n" not in str(info.value)


def test_cli_refuses_a_partial_slope_with_exit_2_and_writes_nothing(tmp_path, capsys):
    scen = tmp_path / "partial.toml"
    scen.write_text(to_toml(validate(_data(slopes=[{"angle_deg": 5.0, "length": 1.0, "width": 1.0}]))))
    out = tmp_path / "out"
    assert cli_exit("run", str(scen), "--engine", "mujoco", "--out", str(out)) == 2
    assert "the scenario sets arena.slopes" in capsys.readouterr().err
    assert not out.exists()


def test_the_slope_tilts_both_engines_gravity_and_no_slope_leaves_it_bit_identical():
    w = compile_scenario(validate(_data(direction=(3.0, 4.0))))
    sb, cb = G * math.sin(BETA), G * math.cos(BETA)
    gd = dart_world(w)[0].getGravity()
    assert gd == pytest.approx([-0.6 * sb, -0.8 * sb, -cb], abs=1e-12)
    assert f'gravity="{-0.6 * sb:.9g} {-0.8 * sb:.9g} {-cb:.9g}"' in build_mjcf(w)
    # Without slopes: the MJCF text of before (sha256 measured on main before this change).
    digests = {
        "paper": "d7ba0c0d7f31e5c86137492b285bcdccc4c6270fcaecf0e0d15cafbc9e59b1bf",
        "soft-start": "3deba7151af0a01237aa0bc3478e1deafa209d82d1967ff8a15e6a7880ab194a",
    }
    for name, digest in digests.items():
        flat = compile_scenario(builtin(name))
        assert hashlib.sha256(build_mjcf(flat).encode()).hexdigest() == digest
        assert list(dart_world(flat)[0].getGravity()) == [0.0, 0.0, -G]

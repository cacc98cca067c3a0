"""Controllers: the kinematic law and the adaptive laws against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from platoonlab.control.asmc import adapt, proposed_asmc_law, standard_asmc_law
from platoonlab.control.base import ProposedASMCConfig, StandardASMCConfig, build_controller
from platoonlab.control.kinematic import kinematic_control, posture_error, wrap_angle


def test_zero_tracking_error_gives_the_reference_velocities() -> None:
    vc, wc = kinematic_control(0.0, 0.0, 0.0, 2.0, 0.37, 5.0, 3.0, 2.0)
    assert vc == 2.0
    assert wc == 0.37


def test_kinematic_law_values() -> None:
    e1, e2, e3 = 0.1, -0.2, 0.3
    vc, wc = kinematic_control(e1, e2, e3, 2.0, 0.5, 5.0, 3.0, 2.0)
    assert vc == pytest.approx(2.0 * math.cos(0.3) + 5.0 * 0.1, rel=1e-15)
    assert wc == pytest.approx(0.5 + 3.0 * 2.0 * -0.2 + 2.0 * 2.0 * math.sin(0.3), rel=1e-15)


def test_posture_error_is_in_the_robot_frame() -> None:
    # Robot at the origin heading +y; reference 1 m ahead (+y) -> e1 = 1, e2 = 0.
    e1, e2, e3 = posture_error(0.0, 0.0, math.pi / 2, 0.0, 1.0, math.pi / 2)
    assert (e1, e2, e3) == pytest.approx((1.0, 0.0, 0.0), abs=1e-15)
    # Reference to the robot's left -> e2 > 0.
    _, e2, _ = posture_error(0.0, 0.0, 0.0, 0.0, 0.5, 0.0)
    assert e2 == pytest.approx(0.5)
    assert wrap_angle(3 * math.pi) == pytest.approx(math.pi)
    assert wrap_angle(-math.pi) == pytest.approx(math.pi)
    assert wrap_angle(0.1 - 2 * math.pi) == pytest.approx(0.1)


def test_adaptive_gain_update_matches_closed_form_for_constant_s() -> None:
    # K' = S - alpha K  ->  K(t) = S/alpha + (K0 - S/alpha) exp(-alpha t)
    S, alpha, K0, dt = 0.8, 2.5, 0.01, 0.01
    k = K0
    for n in range(1, 501):
        k = adapt(k, S, alpha, dt, 1e-9, math.inf)
        t = n * dt
        assert k == pytest.approx(S / alpha + (K0 - S / alpha) * math.exp(-alpha * t), rel=1e-12)


def test_proposed_law_adapts_its_six_gains_as_printed() -> None:
    # phi tiny: s = e constant, so each gain follows its closed form with its own drive.
    cfg = ProposedASMCConfig(phi_v=1e-12, phi_w=1e-12)
    c = build_controller("p", cfg)
    z = c.state0.copy()
    ev, ew, dt = 0.3, -0.2, 0.01
    inp = np.array([ev, ew, 0, 0, 0, 0, 0, 0], float)
    out = np.zeros(6)
    n = 300
    for _ in range(n):
        proposed_asmc_law(c.params, z, inp, dt, out)
    t = n * dt

    def closed(drive: float, alpha: float) -> float:
        return drive / alpha + (0.01 - drive / alpha) * math.exp(-alpha * t)

    assert z[2] == pytest.approx(closed(abs(ev), cfg.alpha_v0), rel=1e-9)  # K_v0 driven by |s_v|
    assert z[5] == pytest.approx(closed(abs(ew), cfg.alpha_w0), rel=1e-9)  # K_w0 driven by |s_w|
    # integrals are left Riemann sums of e
    assert z[0] == pytest.approx(n * ev * dt, rel=1e-12)
    assert z[1] == pytest.approx(n * ew * dt, rel=1e-12)


def test_proposed_force_law_structure() -> None:
    cfg = ProposedASMCConfig()
    c = build_controller("p", cfg)
    z = c.state0.copy()
    z[0], z[1] = 0.4, -0.3  # integrals
    z[2:] = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    ev, ew = 0.2, 0.1
    out = np.zeros(6)
    proposed_asmc_law(c.params, z.copy(), np.array([ev, ew, 0, 0, 0, 0, 0, 0.0]), 0.01, out)
    sv = ev + cfg.phi_v * 0.4
    sw = ew + cfg.phi_w * -0.3
    xi_v, xi_w = math.hypot(ev, 0.4), math.hypot(ew, -0.3)
    rho_v = 1.0 + 2.0 * xi_v + 3.0 * xi_w
    rho_w = 4.0 + 5.0 * xi_w + 6.0 * xi_v
    sat = lambda s, e: max(-1.0, min(1.0, s / e))  # noqa: E731
    assert out[0] == pytest.approx(-cfg.lambda_v * sv - rho_v * sat(sv, cfg.eps_v), rel=1e-14)
    assert out[1] == pytest.approx(-cfg.lambda_w * sw - rho_w * sat(sw, cfg.eps_w), rel=1e-14)
    assert (out[2], out[3], out[4], out[5]) == pytest.approx((sv, sw, rho_v, rho_w), rel=1e-14)


@pytest.mark.parametrize("cross", ["paper", "lyapunov"])
def test_cross_adaptation_drives(cross: str) -> None:
    cfg = ProposedASMCConfig(cross_adaptation=cross, phi_v=1e-12, phi_w=1e-12)
    c = build_controller("p", cfg)
    z = c.state0.copy()
    ev, ew, dt = 0.5, 0.1, 0.01
    proposed_asmc_law(c.params, z, np.array([ev, ew, 0, 0, 0, 0, 0, 0.0]), dt, np.zeros(6))
    # first step: xi = |e| (integral 0), s = e
    drive_w2 = (abs(ew) if cross == "paper" else abs(ev)) * abs(ew)
    drive_v2 = (abs(ev) if cross == "paper" else abs(ew)) * abs(ev)
    assert z[4] == pytest.approx(adapt(0.01, drive_w2, cfg.alpha_w2, dt, 1e-6, math.inf), rel=1e-14)
    assert z[7] == pytest.approx(adapt(0.01, drive_v2, cfg.alpha_v2, dt, 1e-6, math.inf), rel=1e-14)


def test_sign_switching_is_the_pure_law() -> None:
    c = build_controller("p", ProposedASMCConfig(switching="sign"))
    out = np.zeros(6)
    proposed_asmc_law(c.params, c.state0.copy(), np.array([1e-6, -1e-6, 0, 0, 0, 0, 0, 0.0]), 0.01, out)
    # tiny s: the switching term is the full gain, not a fraction of it
    assert out[0] < -0.01 + 1e-4 and out[0] < -3e-6
    assert out[1] > 0.01 - 1e-4


def test_standard_law_single_gain_per_channel() -> None:
    cfg = StandardASMCConfig()
    c = build_controller("s", cfg)
    z = c.state0.copy()
    out = np.zeros(6)
    standard_asmc_law(c.params, z, np.array([0.02, -0.01, 0, 0, 0, 0, 0, 0.0]), 0.01, out)
    assert out[0] == pytest.approx(-3.0 * 0.02 - 0.01 * (0.02 / 0.05), rel=1e-14)
    assert out[1] == pytest.approx(-2.0 * -0.01 - 0.01 * (-0.01 / 0.05), rel=1e-14)
    assert z[2] == pytest.approx(adapt(0.01, 0.02, 2.5, 0.01, 1e-6, math.inf), rel=1e-14)


@pytest.mark.parametrize("cross", ["paper", "lyapunov"])
def test_all_six_proposed_gains_follow_the_held_input_closed_form(cross: str) -> None:
    """Over N periods with held inputs, each K̂ solves K̇ = drive − αK exactly (ZOH).

    The drives are recomputed here from the paper's laws (adaptivelaw_force/torque),
    with the integrals advancing by e·T each period, and the solution is the closed
    form K(t+T) = K e^{−αT} + (drive/α)(1 − e^{−αT}), applied period by period.
    """
    # distinct α (the paper's repeat 2.5 and 5.0) so that a swapped α shows
    cfg = ProposedASMCConfig(
        cross_adaptation=cross,
        alpha_v0=1.1,
        alpha_v1=2.2,
        alpha_w2=3.3,
        alpha_w0=4.4,
        alpha_w1=5.5,
        alpha_v2=6.6,
    )
    c = build_controller("p", cfg)
    z = c.state0.copy()
    z[:2] = (0.3, -0.2)  # integrals of e_v, e_ω
    z[2:] = (0.5, 1.5, 2.5, 3.5, 4.5, 5.5)
    alphas = (cfg.alpha_v0, cfg.alpha_v1, cfg.alpha_w2, cfg.alpha_w0, cfg.alpha_w1, cfg.alpha_v2)
    ev, ew, T = 0.4, -0.15, 0.01
    want = list(z[2:])
    iv, iw = z[0], z[1]
    for _ in range(25):
        proposed_asmc_law(c.params, z, np.array([ev, ew, 0, 0, 0, 0, 0, 0.0]), T, np.zeros(6))
        sv, sw = abs(ev + cfg.phi_v * iv), abs(ew + cfg.phi_w * iw)
        xv, xw = math.hypot(ev, iv), math.hypot(ew, iw)
        cross_w2, cross_v2 = (sw, sv) if cross == "paper" else (sv, sw)
        drives = (sv, sv * xv, cross_w2 * xw, sw, sw * xw, cross_v2 * xv)
        want = [
            k * math.exp(-a * T) + u / a * (1 - math.exp(-a * T))
            for k, u, a in zip(want, drives, alphas, strict=True)
        ]
        iv, iw = iv + ev * T, iw + ew * T
        assert z[2:] == pytest.approx(want, rel=1e-13)
    assert (z[0], z[1]) == pytest.approx((iv, iw), rel=1e-13)

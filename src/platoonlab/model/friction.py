"""Per-wheel friction: Coulomb + viscous (paper eq. friction_eq), Stribeck and LuGre.

See docs/model.md §3. The Stribeck and LuGre models are alternatives to the paper's
Coulomb + viscous law; both take the surface's μ as the Coulomb level μ_c and
``μ_s = static_ratio · μ_c``, and the surface's c as the viscous term (σ2 in LuGre).
"""

from __future__ import annotations

import math

from platoonlab.engine.jit import njit


@njit(cache=True, forceinline=True)
def coulomb_viscous(mu: float, normal: float, sign: float, c: float, v_wheel: float) -> float:
    """The Coulomb + viscous law of one wheel with its sign given, paper eq. friction_eq.

    ``f = μ N sgn + c v`` (docs/model.md §3.1), in this order of operations, with ``sign``
    the smooth sign tanh(v/ε) (or ±1 where the block plant knows tanh is saturated, §10.4).
    Every plant computes the law here: :func:`wheel_friction`, :func:`stribeck_friction`
    (μ its Stribeck level), the block plant's ``wheel_forces`` (numba inlines it) and the
    analyses' numpy plant, which call ``coulomb_viscous.py_func`` on arrays.

    Parameters
    ----------
    mu : float
        Coulomb coefficient μ (–) of the surface under the wheel.
    normal : float
        Normal force N on the wheel (N).
    sign : float
        The (smooth) sign of the rim speed, in [−1, 1].
    c : float
        Viscous coefficient (N·s/m).
    v_wheel : float
        Rim speed of the wheel, v ± ωL (m/s).
    """
    return mu * normal * sign + c * v_wheel


@njit(cache=True)
def wheel_friction(v_wheel: float, mu: float, c: float, normal: float, eps: float) -> float:
    """Friction force of one wheel, paper eq. friction_eq (docs/model.md §3.1).

    ``f = mu * N * sgn_eps(v) + c * v`` with the smooth sign ``tanh(v / eps)`` so the
    plant stays integrable at a 1 ms step.

    Parameters
    ----------
    v_wheel : float
        Rim speed of the wheel, v ± ωL (m/s).
    mu, c : float
        Coulomb coefficient (-) and viscous coefficient (N·s/m) of the surface under it.
    normal : float
        Normal force on the wheel (N).
    eps : float
        Smoothing speed of the sign function (m/s).
    """
    return coulomb_viscous(mu, normal, math.tanh(v_wheel / eps), c, v_wheel)


@njit(cache=True)
def body_friction(f_right: float, f_left: float, half_track: float) -> tuple[float, float]:
    """Friction force and torque on the body, paper eq. friction_eq (a) and (b).

    ``f_v = f_r + f_l`` and ``f_w = (f_r - f_l) L`` (docs/model.md §3.2: the paper's
    ``f_w = f_r + f_l`` under eq. dyn is a typo).

    Parameters
    ----------
    f_right, f_left : float
        Friction force of the right and the left wheel (N).
    half_track : float
        Half the track width, L (m).

    Returns
    -------
    f_v, f_w : float
        Force (N) and yaw torque (N·m) on the body.
    """
    return f_right + f_left, (f_right - f_left) * half_track


@njit(cache=True)
def stribeck_friction(
    v_wheel: float, mu_c: float, mu_s: float, v_s: float, c: float, normal: float, eps: float
) -> float:
    """Stribeck friction of one wheel (static + Coulomb + viscous), docs/model.md §3.4.

    ``f = (μ_c + (μ_s − μ_c) exp(−(v/v_s)²)) N sgn_ε(v) + c v``; with μ_s = μ_c it is
    :func:`wheel_friction` exactly (bit for bit).

    Parameters
    ----------
    v_wheel : float
        Rim speed of the wheel (m/s).
    mu_c, mu_s : float
        Coulomb and static friction coefficients (-).
    v_s : float
        Stribeck speed (m/s).
    c : float
        Viscous coefficient (N·s/m).
    normal : float
        Normal force on the wheel (N).
    eps : float
        Smoothing speed of the sign function (m/s).
    """
    e = math.exp(-((v_wheel / v_s) ** 2))
    return coulomb_viscous(mu_c + (mu_s - mu_c) * e, normal, math.tanh(v_wheel / eps), c, v_wheel)


@njit(cache=True)
def lugre_level(v_wheel: float, f_c: float, f_s: float, v_s: float) -> float:
    """The LuGre Stribeck level g(v) = F_c + (F_s − F_c) exp(−(v/v_s)²) (N), docs/model.md §3.5.

    Parameters
    ----------
    v_wheel : float
        Rim speed of the wheel (m/s).
    f_c, f_s : float
        Coulomb and static friction force levels μ_c N and μ_s N (N).
    v_s : float
        Stribeck speed (m/s).
    """
    return f_c + (f_s - f_c) * math.exp(-((v_wheel / v_s) ** 2))


@njit(cache=True)
def lugre_force(
    v_wheel: float,
    z: float,
    f_c: float,
    f_s: float,
    v_s: float,
    sigma0: float,
    sigma1: float,
    sigma2: float,
) -> float:
    """LuGre friction of one wheel (Canudas de Wit et al. 1995), docs/model.md §3.5.

    ``ż = v − σ0 |v| z / g(v)``, ``f = σ0 z + σ1 ż + σ2 v``, g from :func:`lugre_level`
    with F_c = μ_c N and F_s = μ_s N. At constant sliding speed ż → 0 and
    f → g(v) sgn(v) + σ2 v, the Stribeck curve.

    Parameters
    ----------
    v_wheel : float
        Rim speed of the wheel (m/s).
    z : float
        Bristle deflection (m).
    f_c, f_s : float
        Coulomb and static friction force levels (N).
    v_s : float
        Stribeck speed (m/s).
    sigma0 : float
        Bristle stiffness σ0 (N/m).
    sigma1 : float
        Bristle damping σ1 (N·s/m).
    sigma2 : float
        Viscous coefficient σ2 (N·s/m), the surface's c.
    """
    g = lugre_level(v_wheel, f_c, f_s, v_s)
    if g <= 1e-12:
        return sigma2 * v_wheel
    zdot = v_wheel - sigma0 * abs(v_wheel) * z / g
    return sigma0 * z + sigma1 * zdot + sigma2 * v_wheel


@njit(cache=True)
def lugre_advance(
    z: float, v_wheel: float, f_c: float, f_s: float, v_s: float, sigma0: float, h: float
) -> float:
    """Bristle deflection after a step h with the wheel speed frozen (exact solution).

    ``ż = v − a z`` with a = σ0 |v| / g(v) is linear in z for frozen v:
    ``z(h) = z_ss + (z − z_ss) e^{−a h}``, z_ss = v / a. Exact, so stable however stiff
    the bristles (a h ≫ 1 at sliding speeds); docs/model.md §3.5.

    Parameters
    ----------
    z : float
        Bristle deflection at the start of the step (m).
    v_wheel : float
        Rim speed of the wheel, held over the step (m/s).
    f_c, f_s : float
        Coulomb and static friction force levels (N).
    v_s : float
        Stribeck speed (m/s).
    sigma0 : float
        Bristle stiffness σ0 (N/m).
    h : float
        Step length (s).
    """
    g = lugre_level(v_wheel, f_c, f_s, v_s)
    if g <= 1e-12:
        return 0.0
    a = sigma0 * abs(v_wheel) / g
    if a * h < 1e-12:
        return z + v_wheel * h
    z_ss = v_wheel / a
    return z_ss + (z - z_ss) * math.exp(-a * h)

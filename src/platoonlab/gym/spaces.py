"""What the Gymnasium envs observe and how an action becomes wheel torques.

**Observation.** Per robot, the 8 law inputs then the control step's observation
(:data:`OBSERVATION_NAMES`, units :data:`OBSERVATION_UNITS`), each as
``clip((value − offset)/scale, −1, 1)`` in float32 (non-finite values, which only a
diverged robot shows, read as 0 or ±1). The offsets and scales come from the scenario
(:func:`observation_normalisation`):

========================================  =========================================
features                                  scale (offset 0 unless said)
========================================  =========================================
speeds e_v, v, v_c, v_meas, v_ref         V = 2 v_d (m/s)
yaw rates e_omega, omega, omega_c, …      Ω = V · max(κ_max, 0.1 m⁻¹) (rad/s)
dv_c, domega_c                            V / 0.4 s, Ω / 0.4 s
e1, e2, gap_error, gap_error_euclid       1 m
e3; theta_meas, theta_ref (wrapped)       π rad
x_meas, x_ref (y likewise)                offset: the centre of the path's bounding box;
                                          scale: its half width + 1 m
s_path, s_ref                             offset and scale ℓ/2 (ℓ the path's length)
kappa_ref                                 max(κ_max, 0.1 m⁻¹)
========================================  =========================================

with v_d the reference speed (docs/model.md §6.2), κ_max the largest |κ| of the path
(§8.1). The quantities are defined in docs/model.md §6.1 (posture errors e1–e3),
§6.3 (speed errors e = measured − commanded), §8 (references, arc lengths) and §9.4
(gap errors).

**Action.** Wheel torques (τ_r, τ_l) per controlled robot in units of
``action_scale · τ_μ``, with τ_μ = μ_max (m g/2) R the *traction-limited torque* of a
wheel (:func:`traction_torque`): the torque whose rim force equals the Coulomb
friction of the grippiest surface of the scenario (μ_max over its zones and default
surface, the wheel load m g/2 and radius R of docs/model.md §2.4, §3.1).
"""

from __future__ import annotations

import math

import numpy as np

from platoonlab.engine.batch import LAW_INPUTS, OBSERVATION
from platoonlab.model import robot as rb
from platoonlab.scenario.compile import CompiledScenario

#: Names of one robot's observation features, in order.
OBSERVATION_NAMES: tuple[str, ...] = LAW_INPUTS + OBSERVATION
#: Unit of each feature before normalisation (aligned with :data:`OBSERVATION_NAMES`).
OBSERVATION_UNITS: tuple[str, ...] = (
    "m/s",
    "rad/s",
    "m/s",
    "rad/s",
    "m/s",
    "rad/s",
    "m/s²",
    "rad/s²",  # law inputs
    "m",
    "m",
    "rad",
    "m",
    "m",
    "rad",
    "m/s",
    "rad/s",  # e1 e2 e3, measured pose and speeds
    "m",
    "m",
    "rad",
    "m/s",
    "rad/s",
    "m",
    "m",
    "m",
    "m",
    "1/m",  # reference, arcs, gaps, κ
)
N_FEATURES = len(OBSERVATION_NAMES)
#: Features that are angles, wrapped to (−π, π] before scaling (e3 already is).
_WRAPPED_AT = tuple(OBSERVATION_NAMES.index(n) for n in ("theta_meas", "theta_ref"))
#: Default ``action_scale`` (multiples of τ_μ) of direct and of residual actions.
DIRECT_SCALE, RESIDUAL_SCALE = 8.0, 1.0


def observation_normalisation(w: CompiledScenario) -> tuple[np.ndarray, np.ndarray]:
    """Offset and scale of each feature for a scenario (see the module's table).

    Parameters
    ----------
    w : CompiledScenario
        The scenario (its reference speed and path).

    Returns
    -------
    (ndarray, ndarray)
        ``offset`` and ``scale``, shape (:data:`N_FEATURES`,), in the units of
        :data:`OBSERVATION_UNITS`.
    """
    p = w.path
    vd = float(w.kin_p[3])
    speed = 2.0 * vd if vd > 0.0 else 1.0
    kappa = max(float(np.abs(p.curvature).max(initial=0.0)), 0.1)
    yaw = speed * kappa
    cx, cy = 0.5 * (p.x.max() + p.x.min()), 0.5 * (p.y.max() + p.y.min())
    hx, hy = 0.5 * np.ptp(p.x) + 1.0, 0.5 * np.ptp(p.y) + 1.0
    half = 0.5 * p.length
    by_unit = {
        "m/s": speed,
        "rad/s": yaw,
        "m/s²": speed / 0.4,
        "rad/s²": yaw / 0.4,
        "m": 1.0,
        "rad": math.pi,
        "1/m": kappa,
    }
    scale = np.array([by_unit[u] for u in OBSERVATION_UNITS])
    offset = np.zeros(N_FEATURES)
    for names, c, h in (
        (("x_meas", "x_ref"), cx, hx),
        (("y_meas", "y_ref"), cy, hy),
        (("s_path", "s_ref"), half, half),
    ):
        for n in names:
            i = OBSERVATION_NAMES.index(n)
            offset[i], scale[i] = c, h
    return offset, scale


def normalise(raw: np.ndarray, offset: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Raw features (…, N_FEATURES) to the bounded observation in [−1, 1] (float32).

    Parameters
    ----------
    raw : ndarray, shape (..., N_FEATURES)
        Features in the units of :data:`OBSERVATION_UNITS`.
    offset, scale : ndarray, shape (N_FEATURES,)
        From :func:`observation_normalisation`.
    """
    x = raw - offset  # a new array (every wrapped angle has offset 0)
    for i in _WRAPPED_AT:
        x[..., i] = np.pi - np.mod(np.pi - x[..., i], 2.0 * np.pi)  # to (−π, π]
    x /= scale
    np.clip(x, -1.0, 1.0, out=x)  # ±inf to ±1
    x[np.isnan(x)] = 0.0
    return x.astype(np.float32)


def traction_torque(w: CompiledScenario) -> np.ndarray:
    """τ_μ = μ_max (m g/2) R per robot (N·m): the wheel torque that equals the Coulomb grip.

    Parameters
    ----------
    w : CompiledScenario
        The scenario: μ_max is the largest Coulomb coefficient of its zones and default
        surface, m and R each robot's mass (payload at t = 0 included) and wheel radius,
        g the arena's gravity (docs/model.md §2.4, §3.1).

    Returns
    -------
    ndarray, shape (R,)
        One torque per robot, leader first.
    """
    mu = max(float(w.surface0[0]), float(w.zones[:, 4].max(initial=0.0)))
    g = float(w.env_p[0])
    return mu * 0.5 * w.robot_p[:, rb.MASS] * g * w.robot_p[:, rb.WHEEL_RADIUS]

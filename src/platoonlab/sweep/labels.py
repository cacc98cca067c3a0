"""Axis labels of sweep factors: a name and a unit read from the factor's dotted path.

A factor is a dotted path into the scenario (``arena.zones.Q3.mu``,
``platoon.robot.payload``); its unit is the one of the scenario field it names
(docs/model.md §2.5 robot, §3.1 friction, §5.1 disturbances, §6.2 kinematic gains,
§7.2–§7.6 sliding gains, §8.2 reference speed, §9.10 divergence limits). One lookup,
:data:`FIELDS`, holds the known fields; any other path is shown as it is.
"""

from __future__ import annotations

from typing import Any

#: Dotted-path suffix -> (name, unit) of the known scenario fields; ``"–"`` marks a
#: dimensionless number, ``""`` a field whose unit the scenario does not state. The
#: longest matching suffix wins (``sensing.speed`` before ``speed``).
FIELDS: dict[str, tuple[str, str]] = {
    "mu": ("Coulomb μ", "–"),
    "c": ("viscous c", "N·s/m"),
    "lateral_mu": ("lateral μ", "–"),
    "payload": ("payload", "kg"),
    "mass": ("mass", "kg"),
    "inertia": ("yaw inertia J", "kg·m²"),
    "wheel_radius": ("wheel radius R", "m"),
    "half_track": ("half track L", "m"),
    "torque_limit": ("wheel torque limit", "N·m"),
    "n_robots": ("robots", "–"),
    "platoon.speed": ("reference speed v_d", "m/s"),
    "gap": ("desired gap d", "m"),
    "headway": ("time headway h", "s"),
    "ramp_up": ("ramp-up time", "s"),
    "k1": ("kinematic gain k1", "1/s"),
    "k2": ("kinematic gain k2", "rad/m²"),
    "k3": ("kinematic gain k3", "rad/m"),
    "phi_v": ("φ_v", "1/s"),
    "phi_w": ("φ_ω", "1/s"),
    "lambda_v": ("Λ_v", ""),
    "lambda_w": ("Λ_ω", ""),
    "eps_v": ("boundary layer ε_v", "m/s"),
    "eps_w": ("boundary layer ε_ω", "rad/s"),
    "alpha_v": ("leakage α_v", "1/s"),
    "alpha_w": ("leakage α_ω", "1/s"),
    "alpha_v0": ("leakage α_v0", "1/s"),
    "alpha_v1": ("leakage α_v1", "1/s"),
    "alpha_v2": ("leakage α_v2", "1/s"),
    "alpha_w0": ("leakage α_ω0", "1/s"),
    "alpha_w1": ("leakage α_ω1", "1/s"),
    "alpha_w2": ("leakage α_ω2", "1/s"),
    "disturbance.force": ("constant force d_v", "N"),
    "disturbance.torque": ("constant torque d_ω", "N·m"),
    "force_amplitude": ("force amplitude", "N"),
    "torque_amplitude": ("torque amplitude", "N·m"),
    "frequency": ("disturbance frequency", "Hz"),
    "force_noise": ("force noise", "N"),
    "torque_noise": ("torque noise", "N·m"),
    "sensing.position": ("position noise", "m"),
    "sensing.speed": ("speed noise", "m/s"),
    "communication.loss": ("message loss", "–"),
    "communication.delay": ("message delay", "periods"),
    "duration": ("duration", "s"),
    "dt": ("time step dt", "s"),
    "control_period": ("control period T_c", "s"),
    "max_tracking_error": ("divergence limit on tracking error", "m"),
    "max_speed": ("divergence limit on speed", "m/s"),
    "seed": ("seed", "–"),
}

#: Path parts that only say where a field lives, never which one of several it is.
_SECTIONS = frozenset(
    {
        "arena",
        "platoon",
        "robot",
        "timing",
        "limits",
        "kinematic",
        "disturbance",
        "sensing",
        "communication",
        "zones",
        "controllers",
        "default",
        "uncertainty",
        "initial_gains",
        "stribeck",
        "lugre",
        "wear",
    }
)


def factor_name_unit(path: str) -> tuple[str, str]:
    """The name and unit of a factor from its dotted path.

    The name is the :data:`FIELDS` name of the path's longest known suffix, preceded by
    the item the field belongs to when the path names one (``arena.zones.Q3.mu`` ->
    ``"Q3 Coulomb μ"``, ``controllers.proposed.lambda_v`` -> ``"proposed Λ_v"``).

    Parameters
    ----------
    path : str
        The factor's dotted path, as in the sweep file's ``[factors]``.

    Returns
    -------
    (str, str)
        Name and unit; an unknown field gives ``(path, "")``.
    """
    parts = path.split(".")
    for k in range(min(2, len(parts)), 0, -1):
        key = ".".join(parts[-k:])
        if key in FIELDS:
            name, unit = FIELDS[key]
            owners = [p for p in parts[:-k] if p not in _SECTIONS]
            return (f"{' '.join(owners)} {name}" if owners else name), unit
    return path, ""


def factor_label(path: str) -> str:
    """An axis label with the unit in parentheses: ``"payload (kg)"``, ``"Q3 Coulomb μ (–)"``.

    Parameters
    ----------
    path : str
        The factor's dotted path.
    """
    name, unit = factor_name_unit(path)
    return f"{name} ({unit})" if unit else name


def factor_value(path: str, value: Any) -> str:
    """A factor's value with its unit: ``"0.1 kg"``; dimensionless values bare (``"0.25"``).

    Parameters
    ----------
    path : str
        The factor's dotted path.
    value : object
        One of its values (floats shown to 4 significant digits).
    """
    _, unit = factor_name_unit(path)
    text = f"{value:.4g}" if isinstance(value, float) else str(value)
    return f"{text} {unit}" if unit and unit != "–" else text

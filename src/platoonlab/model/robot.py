"""Robot presets, the packed parameter layout used by the engines, wheel torques.

See docs/model.md §2.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from platoonlab.engine.jit import njit

# Column layout of the packed (worlds, robots, ROBOT_NP) parameter array.
MASS, INERTIA, WHEEL_RADIUS, HALF_TRACK, TORQUE_LIMIT = range(5)
ROBOT_NP = 5


@dataclass(frozen=True)
class RobotParams:
    """Physical parameters of one differential-drive robot (docs/model.md §2).

    Parameters
    ----------
    mass : float
        Total mass m (kg).
    inertia : float
        Yaw moment of inertia J about the axle centre (kg·m²).
    wheel_radius : float
        Wheel radius R (m).
    half_track : float
        Half the track width, L (m): wheel rim speeds are v ± ωL.
    torque_limit : float
        Saturation of each wheel torque (N·m).
    """

    mass: float
    inertia: float
    wheel_radius: float
    half_track: float
    torque_limit: float = 10.5

    def packed(self) -> np.ndarray:
        """Return the parameters as a float64 vector in the engine's layout."""
        return np.array(
            [self.mass, self.inertia, self.wheel_radius, self.half_track, self.torque_limit],
            dtype=np.float64,
        )


# TurtleBot3 descriptions (noetic branch), totals of base, wheels and casters.
PRESETS: dict[str, RobotParams] = {
    "burger": RobotParams(mass=1.00, inertia=0.0045, wheel_radius=0.033, half_track=0.080),
    "waffle": RobotParams(mass=1.55, inertia=0.019, wheel_radius=0.033, half_track=0.1435),
    # Waffle Pi with its sensors removed and a 0.2 kg payload, as in the paper.
    "paper": RobotParams(mass=1.64, inertia=0.024, wheel_radius=0.033, half_track=0.1435),
}


@njit(cache=True)
def wheel_torques(
    force: float, torque: float, wheel_radius: float, half_track: float, limit: float
) -> tuple[float, float]:
    """Saturated wheel torques for a body force and torque (paper eq. wheeltorque).

    Inverts ``F = (τ_r + τ_l)/R``, ``τ = (τ_r − τ_l)L/R``, then clips each to ±limit
    (docs/model.md §2.4).

    Parameters
    ----------
    force : float
        Body force F asked for by the dynamic law (N).
    torque : float
        Yaw torque τ asked for by the dynamic law (N·m).
    wheel_radius : float
        Wheel radius R (m).
    half_track : float
        Half the track width, L (m).
    limit : float
        Motor torque limit of each wheel (N·m).

    Returns
    -------
    tau_r, tau_l : float
        Right and left wheel torques, each within ±limit (N·m).
    """
    tq_r = 0.5 * wheel_radius * (force + torque / half_track)
    tq_l = 0.5 * wheel_radius * (force - torque / half_track)
    return min(limit, max(-limit, tq_r)), min(limit, max(-limit, tq_l))

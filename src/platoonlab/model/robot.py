"""Robot presets, the packed parameter layout used by the engines, the wheel-torque maps.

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


#: Links of ROBOTIS' TurtleBot3 descriptions with an inertial (turtlebot3_description/urdf/
#: turtlebot3_burger.urdf.xacro and turtlebot3_waffle.urdf.xacro, repository ROBOTIS-GIT/turtlebot3,
#: noetic branch; docs/model.md §2.5): (link, mass kg, x, y of its origin from the axle centre m,
#: its own inertia about the body's vertical kg·m²). The Waffle's camera has no inertial (its
#: block is commented out); the wheel's vertical is its link's y axis (iyy).
URDF_LINKS: dict[str, tuple[tuple[str, float, float, float, float], ...]] = {
    "burger": (
        ("base_link", 8.2573504e-01, 0.0, 0.0, 2.0064271e-03),
        ("wheel_left_link", 2.8498940e-02, 0.0, 0.080, 1.1192413e-05),
        ("wheel_right_link", 2.8498940e-02, 0.0, -0.080, 1.1192413e-05),
        ("caster_back_link", 0.005, -0.081, 0.0, 0.001),
        ("base_scan", 0.114, -0.032, 0.0, 0.001),
    ),
    "waffle": (
        ("base_link", 1.3729096e00, 0.0, 0.0, 1.4612727e-02),
        ("wheel_left_link", 2.8498940e-02, 0.0, 0.144, 1.1192413e-05),
        ("wheel_right_link", 2.8498940e-02, 0.0, -0.144, 1.1192413e-05),
        ("caster_back_right_link", 0.005, -0.177, -0.064, 0.001),
        ("caster_back_left_link", 0.005, -0.177, 0.064, 0.001),
        ("base_scan", 0.114, -0.064, 0.0, 0.001),
    ),
}


def _from_urdf(name: str) -> RobotParams:
    """Total mass, yaw inertia about the axle centre (parallel axis) and half track of a URDF."""
    links = URDF_LINKS[name]
    mass = sum(m for _, m, _, _, _ in links)
    inertia = sum(izz + m * (x * x + y * y) for _, m, x, y, izz in links)
    half_track = max(abs(y) for link, _, _, y, _ in links if link.startswith("wheel"))
    return RobotParams(mass=mass, inertia=inertia, wheel_radius=0.033, half_track=half_track)


PRESETS: dict[str, RobotParams] = {
    # burger: m 1.00173 kg, J 0.0045431 kg·m², L 0.080 m; waffle: 1.55391, 0.0196382, 0.144.
    "burger": _from_urdf("burger"),
    "waffle": _from_urdf("waffle"),
    # Waffle Pi with its sensors removed and a 0.2 kg payload, as in the paper.
    "paper": RobotParams(mass=1.64, inertia=0.024, wheel_radius=0.033, half_track=0.1435),
}


@njit(cache=True)
def wheel_map_inverse(
    force: float, torque: float, wheel_radius: float, half_track: float
) -> tuple[float, float]:
    """Wheel torques for a body force and torque: the inverse of :func:`body_wrench`.

    ``τ_r = R (F + τ/L)/2``, ``τ_l = R (F − τ/L)/2`` (docs/model.md §2.4), unsaturated.
    Plain arithmetic: its ``py_func`` takes numpy arrays element by element.

    Parameters
    ----------
    force : float
        Body force F (N).
    torque : float
        Yaw torque τ (N·m).
    wheel_radius : float
        Wheel radius R (m).
    half_track : float
        Half the track width, L (m).

    Returns
    -------
    tau_r, tau_l : float
        Right and left wheel torques (N·m).
    """
    return 0.5 * wheel_radius * (force + torque / half_track), 0.5 * wheel_radius * (
        force - torque / half_track
    )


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
    tq_r, tq_l = wheel_map_inverse(force, torque, wheel_radius, half_track)
    return min(limit, max(-limit, tq_r)), min(limit, max(-limit, tq_l))


@njit(cache=True, forceinline=True, error_model="numpy")
def body_wrench(tau_r: float, tau_l: float, wheel_radius: float, half_track: float) -> tuple[float, float]:
    """Body force and yaw torque that two wheel torques apply (paper eq. wheeltorque).

    ``F = (τ_r + τ_l)/R``, ``τ = (τ_r − τ_l)·L/R`` (docs/model.md §2.4), in this order of
    operations: every engine, the step API and the log compute it here (numba inlines it,
    so compiled callers keep their bits).

    Parameters
    ----------
    tau_r, tau_l : float
        Right and left wheel torque (N·m), as applied (clipped).
    wheel_radius : float
        Wheel radius R (m).
    half_track : float
        Half the track width, L (m).

    Returns
    -------
    force, torque : float
        Body force F (N) and yaw torque τ (N·m).
    """
    return (tau_r + tau_l) / wheel_radius, (tau_r - tau_l) * half_track / wheel_radius

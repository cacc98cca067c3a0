"""The ``[sensing]`` and ``[actuation]`` tables: what the controllers measure and when they act.

Sensing noise (docs/model.md §5.3), a sensing rate below the control rate and wheel-encoder
odometry with a calibration drift (§5.5), the actuator delay and jitter (§5.6): the timing of a
ROS/Gazebo control loop, as features of the shared control step, each off by default.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

from platoonlab.validation import NonNegFloat, StrictModel

#: Largest sensing rate (Hz) and actuator delay (control periods) a scenario may set.
RATE_MAX = 1e6
DELAY_MAX = 10_000
#: Bound of a calibration error (a fraction of the true wheel radius or half track).
CALIBRATION_MAX = 0.5

_Fraction = Annotated[float, Field(ge=-CALIBRATION_MAX, le=CALIBRATION_MAX, allow_inf_nan=False)]


class Odometry(StrictModel):
    """Wheel-encoder odometry: the measured pose is dead reckoning with calibration errors (§5.5).

    The controller integrates the wheel speeds with the radii and half track it believes,
    R̂_r = R(1 + ε_r), R̂_l = R(1 + ε_l), L̂ = L(1 + ε_b), from the true pose at t = 0; the
    pose error then grows with the distance travelled (ε_r = ε_l = ε: an along-track error
    ε·s; ε_r ≠ ε_l: a heading drift (ε_r − ε_l) s / 2L). All zero: the true pose to the
    integration accuracy of the trapezoid rule over a control period.

    Attributes
    ----------
    right_radius_error : float
        ε_r, the calibration error of the right wheel's radius (a fraction), in [−0.5, 0.5].
    left_radius_error : float
        ε_l, the calibration error of the left wheel's radius (a fraction), in [−0.5, 0.5].
    track_error : float
        ε_b, the calibration error of the half track (a fraction), in [−0.5, 0.5].
    """

    right_radius_error: _Fraction = 0.0
    left_radius_error: _Fraction = 0.0
    track_error: _Fraction = 0.0


class Sensing(StrictModel):
    """What the controllers measure: seeded noise (§5.3), its rate and odometry (§5.5).

    Gaussian noise (standard deviations) on position (m, each of x and y), heading (rad),
    speed (m/s) and yaw rate (rad/s), drawn per robot and control instant from a
    counter-based generator, so batching does not change it; metrics use the true pose.

    Attributes
    ----------
    position : float
        Standard deviation of the noise on each of x and y (m), ≥ 0.
    heading : float
        Standard deviation of the noise on θ (rad), ≥ 0.
    speed : float
        Standard deviation of the noise on v (m/s), ≥ 0.
    yaw_rate : float
        Standard deviation of the noise on ω (rad/s), ≥ 0.
    seed : int
        Seed of the sensing noise, combined with the scenario's ``seed``; 0 ≤ seed < 2⁶³.
    rate : float or None
        Rate of the measurements (Hz), in (0, 1/timing.control_period]: the measured state
        is refreshed every M = max(1, round(1/(rate·T_c))) control periods and held in
        between (§5.5; 30 Hz at T_c = 10 ms gives M = 3, 33.3 Hz). None: every period.
    odometry : Odometry or None
        Wheel-encoder odometry instead of the true pose (§5.5); None: the true pose.
    """

    position: NonNegFloat = 0.0
    heading: NonNegFloat = 0.0
    speed: NonNegFloat = 0.0
    yaw_rate: NonNegFloat = 0.0
    seed: int = Field(default=0, ge=0, lt=2**63)
    rate: Annotated[float, Field(gt=0, le=RATE_MAX, allow_inf_nan=False)] | None = None
    odometry: Odometry | None = None

    def hold_periods(self, control_period: float) -> int:
        """M, the control periods a measurement is held: max(1, round(1/(rate·T_c))).

        Parameters
        ----------
        control_period : float
            The control period T_c (s).
        """
        if self.rate is None:
            return 1
        return max(1, int(round(1.0 / (self.rate * control_period))))


class Actuation(StrictModel):
    """The actuator delay and jitter: torques of t_k take effect at t_k + D·T_c + j_{k,r}·dt (§5.6).

    Until the first command arrives (t < D·T_c) the wheels get no torque, and within a
    period, until its j_{k,r} physics steps have passed, they keep the torques applied
    before. j_{k,r} is uniform on {0, …, J}, J = round(jitter/dt), drawn per robot and
    command from a counter-based generator (the same whatever the batch or the engine).
    D = 0 and jitter 0 is the undelayed loop, bit for bit.

    Attributes
    ----------
    delay : int
        D, the delay (control periods), 0 … 10 000.
    jitter : float
        The largest extra latency (s), ≥ 0 and below ``timing.control_period`` in whole
        physics steps (round(jitter/timing.dt) < control_period/dt); 0: off.
    seed : int
        Seed of the jitter's draws, combined with the scenario's ``seed``; 0 ≤ seed < 2⁶³.
    """

    delay: int = Field(default=0, ge=0, le=DELAY_MAX)
    jitter: NonNegFloat = 0.0
    seed: int = Field(default=0, ge=0, lt=2**63)

    def jitter_steps(self, dt: float) -> int:
        """J = round(jitter/dt), the largest jitter in physics steps.

        Parameters
        ----------
        dt : float
            The physics step ``timing.dt`` (s).
        """
        return int(round(self.jitter / dt))

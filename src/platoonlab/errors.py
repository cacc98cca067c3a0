"""Errors that reach the user: each names the field or the robot at fault."""


class PlatoonlabError(Exception):
    """Base class of every error platoonlab reports to a user."""


class ScenarioError(PlatoonlabError, ValueError):
    """A scenario, sweep or path input is invalid; the message names the field."""


class SimulationDiverged(PlatoonlabError, RuntimeError):
    """A simulation produced a non-finite or runaway state.

    Attributes
    ----------
    robot : str
        Name of the first robot found diverging.
    time : float
        Simulation time (s) of the control sample at which it was detected.
    cause : str
        Human readable cause (e.g. ``"speed 31.2 m/s exceeds the runaway limit 20 m/s"``).
    """

    def __init__(self, robot: str, time: float, cause: str, world: int = 0) -> None:
        self.robot = robot
        self.time = time
        self.cause = cause
        self.world = world
        super().__init__(f"simulation diverged: {robot} at t = {time:.3f} s: {cause}")


class OutputBusy(PlatoonlabError):
    """Another platoonlab process is writing the same output folder."""


class PlatoonlabNote(UserWarning):
    """Something the user should know that is not an error (the CLI prints ``note: …``)."""

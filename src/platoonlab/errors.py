"""Errors that reach the user: each names the field or the robot at fault."""


class PlatoonlabError(Exception):
    """Base class of every error platoonlab reports to a user."""


class ScenarioError(PlatoonlabError, ValueError):
    """A scenario, sweep or path input is invalid; the message names the field."""


class LawFailed(ScenarioError):
    """A user's controller law failed inside a run: it raised, could not be compiled into the
    engine, or wrote past its state. The message names the controller, its law, what
    failed and, when known, the robot and the time (docs/architecture.md)."""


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
    world : int
        Index of the world in its batch (0 for a run on its own, and on the MuJoCo
        engine, which runs one world at a time).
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


class DivergedWarning(RuntimeWarning):
    """A result of :func:`platoonlab.run` holds a run that diverged (cut at its divergence)."""


#: Optional packages and the extra of ``pyproject.toml`` that installs each.
EXTRAS = {
    "mujoco": "mujoco",
    "dartpy": "dart",
    "imageio": "mujoco",
    "imageio_ffmpeg": "mujoco",
    "dask": "sweep",
    "distributed": "sweep",
    "optuna": "tune",
    "control": "bench",
    "mcap": "export",
    "rosbags": "export",
    "zstandard": "export",
    "lz4": "export",
}


class MissingExtra(ScenarioError):
    """An optional package is not installed; the message names the extra that installs it.

    Parameters
    ----------
    package : str
        The top-level module that failed to import (a key of :data:`EXTRAS`).
    """

    def __init__(self, package: str) -> None:
        self.package = package
        self.extra = EXTRAS.get(package, package)
        super().__init__(
            f"this needs the package {package!r}, which is not installed:"
            f" pip install 'platoonlab[{self.extra}]'"
        )

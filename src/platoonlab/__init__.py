"""platoonlab: platoons of differential-drive robots under unknown wheel friction.

The package follows the paper (Yadav, "Adaptive Sliding Mode Control for Vehicle
Platoons with State-Dependent Friction Uncertainty"); docs/model.md in the repository
is the model it simulates, with the paper's equation labels and every correction and
choice, and docs/architecture.md how the package is put together.
"""

__version__ = "0.1.0"

from platoonlab.errors import ScenarioError, SimulationDiverged  # noqa: E402

#: The top-level API (:mod:`platoonlab.api`), imported on first use so that
#: ``import platoonlab`` stays light.
_API = (
    "load_scenario",
    "run",
    "load_run",
    "register_controller",
    "run_policy",
    "Result",
    "LoadedRun",
    "PolicyInput",
    "ControllerPlugin",
)


def __getattr__(name: str) -> object:
    if name == "ControllerPlugin":
        from platoonlab.control.base import ControllerPlugin

        return ControllerPlugin
    if name in _API:
        from platoonlab import api

        return getattr(api, name)
    raise AttributeError(f"module 'platoonlab' has no attribute {name!r}")


__all__ = ["ScenarioError", "SimulationDiverged", "__version__", *_API]

"""platoonlab: platoons of differential-drive robots under unknown wheel friction.

The package follows the paper (Yadav, "Adaptive Sliding Mode Control for Vehicle
Platoons with State-Dependent Friction Uncertainty"); docs/model.md in the repository
is the model it simulates, with the paper's equation labels and every correction and
choice, and docs/architecture.md how the package is put together.
"""

__version__ = "0.1.0"

from platoonlab.errors import ScenarioError, SimulationDiverged  # noqa: E402

__all__ = ["ScenarioError", "SimulationDiverged", "__version__"]

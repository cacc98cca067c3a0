"""platoonlab: platoons of differential-drive robots under unknown wheel friction.

The package follows the paper in ``shared/reference/asmc_platoon_paper.tex``
(Yadav, "Adaptive Sliding Mode Control for Vehicle Platoons with State-Dependent
Friction Uncertainty") and the project's DESIGN.md.
"""

__version__ = "0.1.0"

from platoonlab.errors import ScenarioError, SimulationDiverged  # noqa: E402

__all__ = ["ScenarioError", "SimulationDiverged", "__version__"]

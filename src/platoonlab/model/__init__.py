"""Robot model: presets, wheel friction, terrain (paper §System Representation)."""

from platoonlab.model.robot import PRESETS, RobotParams

__all__ = ["PRESETS", "RobotParams"]

"""Robot model: presets, wheel friction, terrain (paper §System Representation; docs/model.md §2–§4)."""

from platoonlab.model.robot import PRESETS, RobotParams

__all__ = ["PRESETS", "RobotParams"]

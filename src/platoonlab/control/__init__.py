"""Controllers: the kinematic backstepping law and the dynamic (force/torque) laws."""

from platoonlab.control.base import (
    CONTROLLER_TYPES,
    DynamicController,
    build_controller,
    register_controller,
)

__all__ = ["CONTROLLER_TYPES", "DynamicController", "build_controller", "register_controller"]

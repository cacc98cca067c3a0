"""Scenario files: schema, built-ins, loading and compiling to engine arrays."""

from platoonlab.scenario.load import builtin, load_scenario, to_toml, validate
from platoonlab.scenario.schema import Scenario

__all__ = ["Scenario", "builtin", "load_scenario", "to_toml", "validate"]

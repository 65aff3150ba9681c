"""Scripted experts that solve the registered tasks by reading the simulator state."""

from d2a_bench.experts.pick_place import PHASES, ExpertConfig, PickPlaceExpert

__all__ = ["PHASES", "ExpertConfig", "PickPlaceExpert"]

"""Rerun streaming of training (populations, Pareto ranks, objective space, curves, gaits)."""

from mol_torchrl.viz.blueprint import default_blueprint
from mol_torchrl.viz.recorder import TrackedStates
from mol_torchrl.viz.stream import RerunStream, parse_mode, rank_colors

__all__ = ["RerunStream", "TrackedStates", "default_blueprint", "parse_mode", "rank_colors"]

"""Command curricula: command and objective spaces, operators, NSGA-II, MOEA/D, ADR and Random."""

from mol_torchrl.curriculum.command_space import CommandSpace
from mol_torchrl.curriculum.objective_space import ObjectiveSpace, simplex_vertices

__all__ = ["CommandSpace", "ObjectiveSpace", "simplex_vertices"]

"""Command curricula: command and objective spaces, operators, NSGA-II, MOEA/D, NSGA-III, ADR and Random;
on a terrain, the terrain baselines (uniform tiles, legged_gym's levels)."""

from mol_torchrl.curriculum.adr import ADRCurriculum
from mol_torchrl.curriculum.archive import CommandArchive
from mol_torchrl.curriculum.base import Bounds, Curriculum, Immigrants, VariantValues
from mol_torchrl.curriculum.moead import MOEADCurriculum, das_dennis, partitions_for, tchebycheff
from mol_torchrl.curriculum.nsga2 import NSGA2Curriculum
from mol_torchrl.curriculum.nsga3 import NSGA3Curriculum
from mol_torchrl.curriculum.objective_space import (
    ObjectiveSpace,
    TerrainObjectiveSpace,
    objective_space_for,
    simplex_vertices,
)
from mol_torchrl.curriculum.operators import (
    PAPER_CROSSOVER,
    PAPER_MUTATION,
    PAPER_STRENGTH,
    Schedule,
    binary_tournament,
    gaussian_mutation,
    make_offspring,
    reflect_into,
    uniform_crossover,
)
from mol_torchrl.curriculum.pareto import (
    crowding_distance,
    dominates,
    fast_non_dominated_sort,
    front_order,
    rank_and_crowding,
)
from mol_torchrl.curriculum.reference_survival import HyperplaneNormalization, reference_direction_survival
from mol_torchrl.curriculum.terrain_levels import TerrainLevelsCurriculum, update_levels
from mol_torchrl.curriculum.terrain_uniform import TerrainUniformCurriculum
from mol_torchrl.curriculum.uniform import RandomCurriculum
from mol_torchrl.curriculum.variants import VARIANTS, Learnability, LearningProgress, MagnitudeFitness, parse_curriculum

CURRICULA = {
    "nsga2": NSGA2Curriculum,
    "moead": MOEADCurriculum,
    "nsga3": NSGA3Curriculum,
    "adr": ADRCurriculum,
    "random": RandomCurriculum,
}
# baselines that draw the terrain part of a task themselves: over a TaskSpace only (--scenario rough)
TERRAIN_CURRICULA = {
    "terrain-uniform": TerrainUniformCurriculum,
    "terrain-levels": TerrainLevelsCurriculum,
}

__all__ = [
    "ADRCurriculum",
    "Bounds",
    "Immigrants",
    "VariantValues",
    "CURRICULA",
    "TERRAIN_CURRICULA",
    "TerrainLevelsCurriculum",
    "TerrainObjectiveSpace",
    "TerrainUniformCurriculum",
    "CommandArchive",
    "Learnability",
    "LearningProgress",
    "MagnitudeFitness",
    "VARIANTS",
    "Curriculum",
    "MOEADCurriculum",
    "NSGA2Curriculum",
    "NSGA3Curriculum",
    "ObjectiveSpace",
    "PAPER_CROSSOVER",
    "PAPER_MUTATION",
    "PAPER_STRENGTH",
    "RandomCurriculum",
    "Schedule",
    "binary_tournament",
    "crowding_distance",
    "das_dennis",
    "dominates",
    "fast_non_dominated_sort",
    "front_order",
    "gaussian_mutation",
    "HyperplaneNormalization",
    "make_offspring",
    "objective_space_for",
    "parse_curriculum",
    "partitions_for",
    "rank_and_crowding",
    "reference_direction_survival",
    "reflect_into",
    "simplex_vertices",
    "tchebycheff",
    "uniform_crossover",
    "update_levels",
]


def __getattr__(name: str):
    if name == "CommandSpace":  # moved to mol_torchrl.task
        import warnings

        from mol_torchrl.task import CommandSpace

        warnings.warn("mol_torchrl.curriculum.CommandSpace is deprecated: import it from mol_torchrl.task.",
                      DeprecationWarning, stacklevel=2)
        return CommandSpace
    raise AttributeError(f"module 'mol_torchrl.curriculum' has no attribute {name!r}")

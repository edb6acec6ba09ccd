"""Deprecated (0.1's layout): the curriculum collector lives in :mod:`mol_torchrl.collectors`."""

import warnings

from mol_torchrl.collectors import CurriculumCollector, Rollout, rollout_fitness  # noqa: F401

warnings.warn("mol_torchrl.curriculum.collector is deprecated: import CurriculumCollector, Rollout and "
              "rollout_fitness from mol_torchrl.collectors.", DeprecationWarning, stacklevel=2)

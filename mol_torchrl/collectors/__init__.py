"""The TorchRL-facing glue between a curriculum and a collector."""

from mol_torchrl.collectors.curriculum_collector import CurriculumCollector, Rollout, rollout_fitness

__all__ = ["CurriculumCollector", "Rollout", "rollout_fitness"]

"""What a run records: one row per rollout (the logger's and the checkpointed history's) and the
final metrics (metrics.json), each a typed record; and the loop's timer.

``SCHEMA_VERSION`` is metrics.json's layout: 1 had one evaluation draw and no provenance; 2 adds
the draws (``*_draws``, ``*_over_draws``, ``eval_draw_seeds``), ``physics_s`` and the provenance.
Schema 2's terrain fields (``TERRAIN_FIELDS``) are optional: a run on a terrain scenario writes
them, any other leaves them out (absent, not null), so a flat run's record is what it was, every
record written before them reads as it did, and :func:`upgrade` passes them through. So is
``evaluation_unstable_resets`` (the evaluation envs' unstable simulations), absent from records
written before 2026-12-21.
"""

from __future__ import annotations

import dataclasses
import json
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

SCHEMA_VERSION = 2


@dataclass
class RolloutRecord:
    """One rollout: reward and its terms, falls, the policy's std, the PPO losses; at the end of a
    generation, the population's distance and density and the curriculum's diagnostics; at an
    evaluation, the grid's distance and falls."""

    rollout: int
    generation: int
    simulations: int
    mean_reward: float
    falls: int
    std: float
    reward_terms: dict[str, float]
    losses: dict[str, float]
    population_distance: float | None = None  # end of a generation only
    population_density: float | None = None
    curriculum: dict[str, float] = field(default_factory=dict)
    evaluation: dict[str, float] = field(default_factory=dict)  # grid_distance, grid_falls (terrain_*: on terrain)

    def row(self) -> dict[str, float]:
        """The flat row the logger and the history keep (``reward/...``, ``curriculum/...``, ``eval/...``)."""
        row = {"rollout": self.rollout, "generation": self.generation, "simulations": self.simulations,
               "mean_reward": self.mean_reward, "falls": self.falls, "std": self.std,
               **{f"reward/{k}": v for k, v in self.reward_terms.items()}, **self.losses}
        if self.population_distance is not None:
            row["population_distance"] = self.population_distance
            row["population_density"] = self.population_density
            row.update({f"curriculum/{k}": v for k, v in self.curriculum.items()})
        row.update({f"eval/{k}": v for k, v in self.evaluation.items()})
        return row


@dataclass
class FinalMetrics:
    """metrics.json: the final policy on the 125-command grid and on the final population, over
    the evaluation draws (draw 0 gives the single-draw figures of schema 1), the curves, the costs
    and the provenance."""

    # the primary figure of a comparison: the mean over the draws (each draw's kept below)
    grid_mean_distance_over_draws: float
    population_mean_distance_over_draws: float
    grid_mean_distance_draws: list[float]
    population_mean_distance_draws: list[float]
    grid_falls_draws: list[int]
    eval_draw_seeds: list[int]
    grid_mean_distance: float
    standing_still_distance: float
    population_mean_distance: float
    quadrant_density: float
    grid_falls: int
    # per command of the grid (command_grid order) and of the final population: where the error is
    grid_distance_per_command: list[float]
    grid_fell_per_command: list[bool]
    population_commands: list[list[float]]
    mean_reward_curve: list[float]
    eval_curve: list[dict]
    curriculum_curve: list[dict]
    simulations: int
    wall_time_s: float
    time_share: dict[str, float]
    # seconds inside MuJoCo's step (this process's; the training env and the evaluation envs'):
    # what of the wall time is physics
    physics_s: dict[str, float]
    unstable_resets: int  # the training env's (this process's: a resumed run's since its resume)
    peak_rss_mb: float  # this process's (a resumed run: since its resume)
    provenance: dict  # the process that finished the run
    provenance_start: dict | None  # the one that started it (config.json)
    provenance_resumed: list[dict]
    schema_version: int = SCHEMA_VERSION
    # a terrain scenario's only (TERRAIN_FIELDS): the 405 tasks of metrics.terrain_tasks (27 commands on
    # three levels of each type) over the draws, and per tile walked on (type, difficulty) its mean
    # distance over the draws, each draw's, its falls per draw and its task count
    terrain_mean_distance_over_draws: float | None = None
    terrain_mean_distance_draws: list[float] | None = None
    terrain_falls_draws: list[int] | None = None
    terrain_tiles: list[dict] | None = None
    # unstable simulations in evaluation (such an episode ends there, its remaining steps at zero
    # velocity, as a fall's): "draws", each final draw's measured episodes that ended so (grid,
    # population and terrain set); "curve_env", the training curve's env's resets (padding slots and
    # steps after an episode's end included: an upper bound; this process's only). Absent from
    # records written before 2026-12-21
    evaluation_unstable_resets: dict | None = None

    def as_dict(self) -> dict:
        """metrics.json's content, ``schema_version`` first; the terrain fields only when measured."""
        values = dataclasses.asdict(self)
        for name in (*TERRAIN_FIELDS, "evaluation_unstable_resets"):
            if values[name] is None:
                del values[name]
        return {"schema_version": values.pop("schema_version"), **values}

    def to_json(self) -> str:
        return json.dumps(self.as_dict(), indent=2)

    @classmethod
    def read(cls, path: str | Path) -> FinalMetrics:
        """A metrics.json of this schema (refused, naming the version, otherwise)."""
        values = json.loads(Path(path).read_text())
        version = values.get("schema_version", 1)
        if version != SCHEMA_VERSION:
            raise ValueError(f"{path}: metrics.json schema version {version}; this version reads {SCHEMA_VERSION}.")
        return cls(**values)


TERRAIN_FIELDS = ("terrain_mean_distance_over_draws", "terrain_mean_distance_draws", "terrain_falls_draws",
                  "terrain_tiles")
AGE_KEYS = ("curriculum/survivor_age_mean", "curriculum/survivor_age_max")


def upgrade(values: dict) -> dict:
    """A metrics.json of any schema, in this schema's terms (a copy): what an older record did
    not measure is absent, never a stand-in value. The report reads records through this, so it
    tests keys, not dates or code versions.

    Schema 1 -> 2: a trial whose survivors' age is 0 at every generation did not measure it (the
    diagnostics before 2026-12-14 logged 0 for populations without an ``age`` key: MOEA/D's kept
    solutions, Random's and ADR's archive selections; any population that keeps a command for a
    generation has a positive age): its age keys are dropped. The draws of schema 2 (``*_draws``)
    stay absent: a schema-1 trial had one draw, its ``grid_mean_distance``.
    """
    values = json.loads(json.dumps(values))  # a deep copy of JSON data
    version = values.get("schema_version", 1)
    if version > SCHEMA_VERSION:
        raise ValueError(f"metrics.json schema version {version}; this version reads up to {SCHEMA_VERSION}.")
    if version == 1:
        curve = values.get("curriculum_curve") or []
        if not any(row.get("curriculum/survivor_age_max", 0.0) for row in curve):
            for row in curve:
                for key in AGE_KEYS:
                    row.pop(key, None)
    return values


def peak_rss_mb() -> float:
    """The peak resident memory of this process, MiB (Linux reports KiB, macOS bytes)."""
    import resource  # Unix only: imported where it is used

    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return round(peak / (1024**2 if sys.platform == "darwin" else 1024), 1)


class Timer:
    """Wall time by phase of the loop."""

    PHASES = ("collect", "curriculum", "ppo", "eval", "checkpoint", "viewer")

    def __init__(self):
        self.seconds = dict.fromkeys(self.PHASES, 0.0)
        self.start = self.last = time.perf_counter()

    def lap(self, phase: str) -> None:
        now = time.perf_counter()
        self.seconds[phase] += now - self.last
        self.last = now

    def elapsed(self) -> float:
        return time.perf_counter() - self.start

    def shares(self) -> dict[str, float]:
        total = max(sum(self.seconds.values()), 1e-9)
        return {k: v / total for k, v in self.seconds.items()}

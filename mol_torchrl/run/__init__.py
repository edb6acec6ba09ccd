"""A training run as a library object: its config and command line, what it is built of, its
directory, what it measures and records, and what it shows. ``recipes/ppo_mol.py`` is the loop
that drives them::

    from mol_torchrl.run import RunDir, build, parse_config

    cfg = parse_config(["--preset", "smoke", "--out", "runs/smoke"])
    run_dir = RunDir.prepare(cfg)
    run = build(cfg)
    for rollout in run.collector:
        ...  # PPO on rollout.batch: see recipes/ppo_mol.py
"""

from mol_torchrl.run.build import EnvRNG, Progress, Run, build, make_curriculum, make_env, make_logger
from mol_torchrl.run.cli import PROG, parse_config
from mol_torchrl.run.config import (
    CHANGEABLE_ON_RESUME,
    LOGGERS,
    PRESETS,
    RECORDS,
    Config,
    CurriculumSettings,
    EnvSettings,
    IOSettings,
    PPOSettings,
    RewardSettings,
    validate,
)
from mol_torchrl.run.measure import eval_draw_seed, evaluate_grid, evaluation_due, final_metrics, rollout_record
from mol_torchrl.run.records import SCHEMA_VERSION, FinalMetrics, RolloutRecord, Timer, peak_rss_mb, upgrade
from mol_torchrl.run.run_dir import RunDir, write_atomically
from mol_torchrl.run.views import log_to_viewer, write_figures

__all__ = [
    "CHANGEABLE_ON_RESUME",
    "LOGGERS",
    "PRESETS",
    "PROG",
    "RECORDS",
    "SCHEMA_VERSION",
    "Config",
    "CurriculumSettings",
    "EnvSettings",
    "EnvRNG",
    "FinalMetrics",
    "IOSettings",
    "PPOSettings",
    "Progress",
    "RewardSettings",
    "RolloutRecord",
    "Run",
    "RunDir",
    "Timer",
    "build",
    "eval_draw_seed",
    "evaluate_grid",
    "evaluation_due",
    "final_metrics",
    "log_to_viewer",
    "make_curriculum",
    "make_env",
    "make_logger",
    "parse_config",
    "peak_rss_mb",
    "rollout_record",
    "upgrade",
    "validate",
    "write_atomically",
    "write_figures",
]

"""Reporting the comparison: its statistics (and, as the package grows, trials, tables and figures)."""

from mol_torchrl.reporting.statistics import (
    bootstrap_interval,
    holm,
    iqm,
    performance_profile,
    probability_of_improvement,
    probability_of_improvement_interval,
    stratified_iqm,
    welch,
    welch_interval,
)

__all__ = [
    "bootstrap_interval",
    "holm",
    "iqm",
    "performance_profile",
    "probability_of_improvement",
    "probability_of_improvement_interval",
    "stratified_iqm",
    "welch",
    "welch_interval",
]

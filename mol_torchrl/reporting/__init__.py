"""Reporting trials: which methods they ran (``trials``), the metric registry (``metrics``), the
statistics (``statistics``, ``pooling``), the comparison's tables and report (``comparison``), its
figures (``figures``) and the generated sections of a README (``sections``)."""

from mol_torchrl.reporting.comparison import report, summary, welch_tests
from mol_torchrl.reporting.figures import figures
from mol_torchrl.reporting.metrics import DIAGNOSTICS, FINAL, PREDICTORS, REGISTRY, Metric
from mol_torchrl.reporting.sections import write_section
from mol_torchrl.reporting.statistics import (
    bootstrap_interval,
    holm,
    iqm,
    performance_profile,
    performance_profile_interval,
    probability_of_improvement,
    probability_of_improvement_interval,
    stratified_iqm,
    welch,
    welch_interval,
)
from mol_torchrl.reporting.trials import BASELINES, MOL, algorithm, group, is_mol, methods_in

__all__ = [
    "BASELINES",
    "DIAGNOSTICS",
    "FINAL",
    "MOL",
    "PREDICTORS",
    "REGISTRY",
    "Metric",
    "algorithm",
    "bootstrap_interval",
    "figures",
    "group",
    "holm",
    "iqm",
    "is_mol",
    "methods_in",
    "performance_profile",
    "performance_profile_interval",
    "probability_of_improvement",
    "probability_of_improvement_interval",
    "report",
    "stratified_iqm",
    "summary",
    "welch",
    "welch_interval",
    "welch_tests",
    "write_section",
]

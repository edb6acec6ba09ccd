"""Deprecated: moved to :mod:`mol_torchrl.reporting` (``trials``: methods and grouping,
``comparison``: the tables and the report, ``figures``, ``metrics``: the registry). Kept for
existing scripts; importing it warns (see the deprecation policy in CHANGELOG.md)."""

import warnings

from mol_torchrl.reporting.comparison import (  # noqa: F401
    diagnostics_table,
    fast_and_slow,
    iqm_interval,
    planar_speed,
    predictors_table,
    report,
    second_half_mean,
    spearman,
    summary,
    trials_table,
    welch_tests,
)
from mol_torchrl.reporting.figures import FIGURES, coverage_points, figures, speed_profile  # noqa: F401
from mol_torchrl.reporting.metrics import DIAGNOSTICS as _DIAGNOSTICS
from mol_torchrl.reporting.metrics import FINAL as _FINAL
from mol_torchrl.reporting.metrics import PREDICTORS as _PREDICTORS
from mol_torchrl.reporting.statistics import welch  # noqa: F401
from mol_torchrl.reporting.trials import BASELINES, MOL, algorithm, group, is_mol, methods_in, values  # noqa: F401

warnings.warn("mol_torchrl.analysis is deprecated: import from mol_torchrl.reporting "
              "(.comparison, .figures, .trials, .metrics) instead.", DeprecationWarning, stacklevel=2)

# the registry's entries in the tuple shapes this module had
METRICS = tuple((m.key, m.label) for m in _FINAL)
LOWER_IS_BETTER = tuple(m.key for m in _FINAL if m.lower_is_better)
DIAGNOSTICS = tuple((m.key, m.label, m.decimals) for m in _DIAGNOSTICS)
PREDICTORS = tuple((m.key, m.label) for m in _PREDICTORS)

"""Deprecated: moved to :mod:`mol_torchrl.envs.physics` (``base``: the contract, ``cpu``: the
CPU backend). Kept for existing scripts; importing it warns."""

import warnings

from mol_torchrl.envs.physics import BACKENDS, make_simulator  # noqa: F401
from mol_torchrl.envs.physics.base import COLUMNS, FEATURES, Simulator  # noqa: F401
from mol_torchrl.envs.physics.cpu import SENSOR, QuadrupedSim  # noqa: F401

warnings.warn("mol_torchrl.envs.simulator is deprecated: import from mol_torchrl.envs.physics instead.",
              DeprecationWarning, stacklevel=2)

"""Deprecated: moved to :mod:`mol_torchrl.envs.physics.warp`. Kept for existing scripts; importing
it warns (and, as before, needs the warp extra only when a simulator is built)."""

import warnings

from mol_torchrl.envs.physics.warp import WarpQuadrupedSim, feature_parts, import_warp, rotation_matrices, warp_device  # noqa: F401

warnings.warn("mol_torchrl.envs.warp_simulator is deprecated: import from mol_torchrl.envs.physics.warp instead.",
              DeprecationWarning, stacklevel=2)

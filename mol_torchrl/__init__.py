"""mol_torchrl: Multi-Objective Learning (MOL) curricula for command-conditioned locomotion, in TorchRL."""

import os

# Headless machines have no display for MuJoCo's default GLFW renderer: render offscreen through
# EGL instead (Mesa's software EGL where there is no GPU). Must be set before mujoco is imported.
if "DISPLAY" not in os.environ:
    os.environ.setdefault("MUJOCO_GL", "egl")

from importlib.metadata import PackageNotFoundError, version  # noqa: E402

try:
    __version__ = version("mol_torchrl")  # the one place the version is written: pyproject.toml
except PackageNotFoundError:  # a source tree on sys.path, not installed
    __version__ = "0+unknown"

from mol_torchrl.registration import ENV_ID, register_envs  # noqa: E402

register_envs()

__all__ = ["ENV_ID", "__version__", "register_envs"]

"""The Rerun SDK, imported on first use: every training run imports the viewer's code, but one
with ``--rerun off`` never streams, and importing ``rerun`` costs about half a second of a
process's start (a recipe process, a compare trial, ``--help``)."""

from __future__ import annotations

import importlib
from types import ModuleType


class LazyModule:
    """Stands for the module ``name``, importing it at the first attribute asked for."""

    def __init__(self, name: str):
        self._name = name

    def __getattr__(self, attr: str):
        return getattr(self._module(), attr)

    def _module(self) -> ModuleType:
        return importlib.import_module(self._name)  # after the first call, a look-up in sys.modules


rr = LazyModule("rerun")
rrb = LazyModule("rerun.blueprint")

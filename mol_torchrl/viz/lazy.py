"""The Rerun SDK, imported on first use: every training run imports the viewer's code, but one
with ``--rerun off`` never streams, and importing ``rerun`` costs about half a second of a
process's start (a recipe process, a compare trial, ``--help``)."""

from __future__ import annotations

import importlib


class LazyModule:
    """Stands for the module ``name``, importing it at the first attribute asked for."""

    def __init__(self, name: str):
        self._name, self._module = name, None

    def __getattr__(self, attr: str):
        if self._module is None:
            self._module = importlib.import_module(self._name)
        value = getattr(self._module, attr)
        setattr(self, attr, value)  # the next look-up finds it on the instance, without this call
        return value


rr = LazyModule("rerun")
rrb = LazyModule("rerun.blueprint")

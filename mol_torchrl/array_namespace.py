"""One helper for code that runs on numpy arrays and torch tensors alike.

The per-step arithmetic of the CPU backend runs in numpy (on [N, 3] arrays an op costs a third of
torch's dispatch here) and, with the warp backend, in torch on the device. Written against what
both namespaces share (``axis``/``keepdims``, ``clip``, ``concatenate``, ``stack``, ``asarray`` with
``dtype`` and ``device``), one function serves both.
"""

from __future__ import annotations

import numpy as np
import torch


def xp(x):
    """The array namespace of ``x``: numpy for arrays, torch for tensors."""
    return np if isinstance(x, np.ndarray) else torch


def to_torch(x) -> torch.Tensor:
    """``x`` as a tensor without a copy (numpy arrays share their memory)."""
    return torch.from_numpy(x) if isinstance(x, np.ndarray) else x

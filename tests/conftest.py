import os

import pytest
import torch

os.environ.setdefault("MUJOCO_GL", "egl")
torch.set_num_threads(1)  # MuJoCo's pool owns the cores; torch ops here are tiny


@pytest.fixture
def rng():
    return torch.Generator().manual_seed(0)

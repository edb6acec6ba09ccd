"""Rendering on a headless machine whatever the import order: torchrl and mujoco imported before
mol_torchrl (so MuJoCo picked GLFW, which needs a display), then a frame through the gymnasium
env and an MP4 through play.py's video path, in a fresh process without DISPLAY."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

SCRIPT = """
import torchrl, mujoco                       # MuJoCo's GL backend is chosen here: GLFW
from mujoco.rendering.classic import gl_context
assert gl_context.GLContext.__module__ == "mujoco.glfw", gl_context.GLContext
import sys, gymnasium, numpy as np
import mol_torchrl
env = gymnasium.make("mol_torchrl/Quadruped-v0", render_mode="rgb_array")
env.reset(seed=0)
frame = env.render()
assert frame.shape == (240, 320, 3) and frame.std() > 5, (frame.shape, frame.std())   # a picture, not a blank
import importlib.util
spec = importlib.util.spec_from_file_location("play", sys.argv[2])   # the recipe, by its path
play = importlib.util.module_from_spec(spec)
spec.loader.exec_module(play)
write_video = play.write_video
qpos = np.tile(env.unwrapped.sim.qpos[0], (10, 1))
print(write_video(env.unwrapped.model.mj, qpos, sys.argv[1], fps=10))
"""


def test_headless_rendering_whatever_the_import_order(tmp_path):
    pytest.importorskip("av", reason="PyAV is not installed (the video extra)")
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "MUJOCO_GL")}
    video = tmp_path / "clip.mp4"
    result = subprocess.run([sys.executable, "-c", SCRIPT, str(video), str(ROOT / "recipes" / "play.py")], env=env,
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-3000:]
    assert f"saved {video}" in result.stdout and video.stat().st_size > 1000

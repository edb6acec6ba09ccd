"""Rendering on a headless machine whatever the import order: torchrl and mujoco imported before
mol_torchrl (so MuJoCo picked GLFW, which needs a display), then a frame through the gymnasium
env and an MP4 through play.py's video path, in a fresh process without DISPLAY."""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from scripts import load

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


def test_the_committed_policy_walks_and_play_draws_its_frame_strip(tmp_path, capsys):
    """The README's frame strip regenerates from the committed policy (docs/assets/walker): it
    tracks 1 m/s forward within 0.2 and the strip is 6 frames of 320 x 240 (play.py's main, in
    this process: the test above is the fresh process)."""
    strip = tmp_path / "walker.png"
    load("recipes/play.py").main(["--checkpoint", str(ROOT / "docs" / "assets" / "walker"), "--command", "1", "0", "0",
                                  "--steps", "100", "--rerun", "off", "--frames", str(strip)])
    out = capsys.readouterr().out
    achieved = re.search(r"mean achieved \[([-\d.]+),", out)
    assert achieved and abs(float(achieved.group(1)) - 1.0) < 0.2, out
    if "no frames" in out:
        pytest.skip(out.strip().splitlines()[-1])
    from matplotlib.image import imread

    assert imread(strip).shape[:2] == (240, 6 * 320)

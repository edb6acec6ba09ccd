"""A real browser: serve the Rerun web viewer on localhost, open it in headless Chromium, and
check the screenshot shows the population view (its Pareto-rank colours)."""

import shutil
import socket
from pathlib import Path

import numpy as np
import pytest
import torch

from mol_torchrl.curriculum import NSGA2Curriculum, ObjectiveSpace
from mol_torchrl.viz import RerunStream, rank_colors

CHROMIUM = shutil.which("chromium")
playwright = pytest.importorskip("playwright.sync_api", reason="playwright is not installed (pip install '.[dev]')")
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="Chromium is not installed (Debian package 'chromium')")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def screenshot(url: str, path: Path) -> Path:
    """Open ``url`` in headless Chromium, wait for the wasm viewer to load, capture the page."""
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(
            executable_path=CHROMIUM,
            args=["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run"],
        )
        page = browser.new_page(viewport={"width": 1600, "height": 900})
        page.goto(url)
        page.wait_for_timeout(45_000)  # the 43 MB wasm viewer loads for tens of seconds
        page.screenshot(path=str(path))
        browser.close()
    return path


def first_front_pixels(shot: Path) -> int:
    """Pixels of the first Pareto front's colour in the top-left (command-space) view of a
    rendered UI (not a blank loading screen)."""
    import matplotlib.image

    image = (matplotlib.image.imread(shot)[..., :3] * 255).astype(int)
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 500, f"not a rendered UI ({shot})"
    rank0 = rank_colors(np.array([0, 1]))[0]
    command_view = image[60:450, :580]
    return int((np.abs(command_view - rank0).sum(-1) < 60).sum())


def test_web_viewer_shows_the_population(tmp_path):
    stream = RerunStream("serve", web_port=free_port(), grpc_port=free_port())
    curriculum, objectives = NSGA2Curriculum(population_size=50, seed=0), ObjectiveSpace()
    for generation in range(3):
        pop = curriculum.ask()
        velocity = 0.6 * pop["command"]
        pop["objectives"] = objectives.fitness(velocity, torch.rand(50, generator=torch.Generator().manual_seed(0)))
        pop["velocity"] = velocity
        curriculum.tell(pop)
        stream.log_generation(generation, curriculum.population(), fitness=pop, simulations=50 * (generation + 1))
    stream.flush()
    shot = screenshot(stream.url, Path(tmp_path) / "viewer.png")
    assert first_front_pixels(shot) > 200, f"too few of the first front's pixels in the command-space view ({shot})"


def test_a_training_recording_replayed_opens_on_the_population(tmp_path):
    """A recording saved by an actual training run (the recipe's smoke preset), served from its
    .rrd file as a user replays it, opens on a timeline where the population shows."""
    import subprocess
    import sys
    import time

    recording = tmp_path / "run.rrd"
    root = Path(__file__).resolve().parents[1]
    subprocess.run([sys.executable, str(root / "recipes" / "ppo_mol.py"), "--preset", "smoke", "--episode-steps", "20",
                    "--out", str(tmp_path / "run"), "--rerun", f"save:{recording}"], check=True,
                   stdout=subprocess.DEVNULL)
    web, grpc = free_port(), free_port()
    rerun = Path(sys.executable).with_name("rerun")
    server = subprocess.Popen([str(rerun), "--serve-web", "--web-viewer-port", str(web), "--port", str(grpc),
                               str(recording)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        time.sleep(3)
        url = f"http://127.0.0.1:{web}/?url=rerun%2Bhttp://127.0.0.1:{grpc}/proxy"
        shot = screenshot(url, tmp_path / "replay.png")
    finally:
        server.kill()
    assert first_front_pixels(shot) > 100, f"the population does not show in the command-space view ({shot})"

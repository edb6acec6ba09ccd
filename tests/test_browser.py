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


def test_web_viewer_shows_the_population(tmp_path):
    stream = RerunStream("serve", web_port=free_port(), grpc_port=free_port())
    curriculum, objectives = NSGA2Curriculum(population_size=50, seed=0), ObjectiveSpace()
    for generation in range(3):
        pop = curriculum.ask()
        velocity = 0.6 * pop["command"]
        pop["objectives"] = objectives.fitness(velocity, torch.rand(50, generator=torch.Generator().manual_seed(0)))
        pop["velocity"] = velocity
        curriculum.tell(pop)
        stream.log_generation(generation, curriculum.population(), fitness=pop)
    stream.flush()
    shot = Path(tmp_path) / "viewer.png"
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(
            executable_path=CHROMIUM,
            args=["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run"],
        )
        page = browser.new_page(viewport={"width": 1600, "height": 900})
        page.goto(stream.url)
        page.wait_for_timeout(45_000)  # the 43 MB wasm viewer loads for tens of seconds
        page.screenshot(path=str(shot))
        browser.close()
    import matplotlib.image

    image = (matplotlib.image.imread(shot)[..., :3] * 255).astype(int)
    rank0 = rank_colors(np.array([0, 1]))[0]  # the first front's colour
    command_view = image[60:450, :580]  # the top-left view: command space
    close = (np.abs(command_view - rank0).sum(-1) < 60).sum()
    assert close > 200, f"only {close} pixels of the first front's colour in the command-space view ({shot})"
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 500  # a rendered UI, not a blank loading screen

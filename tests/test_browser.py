"""A real browser: serve the Rerun web viewer on localhost, open it in headless Chromium, and
check the screenshot shows the population view (its Pareto-rank colours)."""

import os
import shutil
import signal
import socket
import time
from pathlib import Path

import numpy as np
import pytest
import torch
from scripts import load

from mol_torchrl.curriculum import NSGA2Curriculum, ObjectiveSpace, front_order
from mol_torchrl.viz import RerunStream, rank_colors

CHROMIUM = shutil.which("chromium")
playwright = pytest.importorskip("playwright.sync_api", reason="playwright is not installed (pip install '.[dev]')")
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="Chromium is not installed (Debian package 'chromium')")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def screenshot(url: str, path: Path, shows=lambda shot: False, timeout_s: float = 120) -> Path:
    """Open ``url`` in headless Chromium and capture the page until ``shows`` (the screenshot's
    path) is true or ``timeout_s`` has passed; the last capture stays at ``path``. The 43 MB wasm
    viewer shows its canvas once it has started (the page's own ``show_canvas``), a few seconds to
    tens of seconds on a loaded machine; the data then streams in, and a capture of the
    software-rendered canvas takes up to 15 s here: captures go on until the deadline, so a slow
    machine gets more time, not a false failure."""
    deadline = time.monotonic() + timeout_s
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(
            executable_path=CHROMIUM,
            args=["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run",
                  # nothing beyond this machine (the page links web fonts, the viewer fetches examples)
                  "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE localhost, EXCLUDE 127.0.0.1"],
        )
        page = browser.new_page(viewport={"width": 1600, "height": 900})
        page.goto(url)
        page.wait_for_selector("#the_canvas_id.visible", state="attached", timeout=timeout_s * 1000)
        page.screenshot(path=str(path))
        while not shows(path) and time.monotonic() < deadline:
            page.wait_for_timeout(2_000)
            page.screenshot(path=str(path))
        browser.close()
    return path


def wait_for_port(port: int, timeout_s: float = 60) -> None:
    """Return once something listens on ``port`` on localhost (a server just started)."""
    deadline = time.monotonic() + timeout_s
    while True:
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        if time.monotonic() > deadline:
            raise TimeoutError(f"nothing listens on port {port} after {timeout_s} s")
        time.sleep(0.1)


def population_pixels(shot: Path, colours: np.ndarray) -> int:
    """Pixels of the population's colours (as logged: rank, then crowding within the front) in the
    top-left (command-space) view of a rendered UI (not a blank loading screen)."""
    import matplotlib.image

    image = (matplotlib.image.imread(shot)[..., :3] * 255).astype(int)
    if len(np.unique(image.reshape(-1, 3), axis=0)) <= 500:
        return 0  # not a rendered UI (a blank loading screen)
    command_view = image[60:450, :580]
    distance = np.abs(command_view[:, :, None, :] - np.unique(colours, axis=0)[None, None].astype(int)).sum(-1)
    return int((distance.min(-1) < 40).sum())


def logged_population_colours(recording: Path) -> np.ndarray:
    """The RGB colours of the last population a recording logged in command space."""
    from rerun.chunk import RrdReader

    packed = []
    for chunk in RrdReader(str(recording)).stream():
        if chunk.entity_path == "/command_space/population":
            batch = chunk.to_record_batch()
            if "Points3D:colors" in batch.schema.names:
                packed = batch.column("Points3D:colors").to_pylist()[-1]
    return np.array([[(c >> 24) & 255, (c >> 16) & 255, (c >> 8) & 255] for c in packed])


@pytest.mark.xdist_group("browser")  # one headless Chromium at a time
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
    colours = rank_colors(front_order(curriculum.population()["objectives"]).numpy())
    shot = screenshot(stream.url, Path(tmp_path) / "viewer.png", lambda shot: population_pixels(shot, colours) > 200)
    assert population_pixels(shot, colours) > 200, f"too few of the population's pixels in command space ({shot})"


@pytest.mark.xdist_group("browser")  # one headless Chromium at a time
def test_a_training_recording_replayed_opens_on_the_population(tmp_path):
    """A recording saved by an actual training run (the recipe's smoke preset), served from its
    .rrd file as a user replays it, opens on a timeline where the population shows."""
    import subprocess
    import sys

    recording = tmp_path / "run.rrd"
    # the recipe's main, in this process (an interpreter's imports cost more than the run)
    load("recipes/ppo_mol.py").main(["--preset", "smoke", "--episode-steps", "10", "--out", str(tmp_path / "run"),
                                     "--rerun", f"save:{recording}"])
    web, grpc = free_port(), free_port()
    rerun = Path(sys.executable).with_name("rerun")
    # its own session: the entry point starts the viewer binary as a child, and both must go
    server = subprocess.Popen([str(rerun), "--serve-web", "--web-viewer-port", str(web), "--port", str(grpc),
                               str(recording)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              start_new_session=True)
    colours = logged_population_colours(recording)
    assert len(colours) == 8  # smoke: a population of 8
    try:
        wait_for_port(web), wait_for_port(grpc)
        url = f"http://127.0.0.1:{web}/?url=rerun%2Bhttp://127.0.0.1:{grpc}/proxy"
        shot = screenshot(url, tmp_path / "replay.png", lambda shot: population_pixels(shot, colours) > 30)
    finally:
        os.killpg(server.pid, signal.SIGKILL)
        server.wait()
    # 8 small points: tens of pixels (a replay opened on a timeline without them shows none)
    assert population_pixels(shot, colours) > 30, f"the population does not show in command space ({shot})"

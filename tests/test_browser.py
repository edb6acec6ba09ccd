"""A real browser: serve the Rerun web viewer on localhost, open it in headless Chromium, and
check the screenshot shows the population view (its Pareto-rank colours)."""

import shutil
import socket
import time
from pathlib import Path

import numpy as np
import pytest
from scripts import load

from mol_torchrl.viz import RerunStream

CHROMIUM = shutil.which("chromium")
SCALE = 0.5  # device pixels per CSS pixel of the captured page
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
        # the page laid out at 1600 x 900 CSS pixels, drawn at half resolution: a quarter of the pixels
        # for the software rasterizer to fill and capture, the same layout
        page = browser.new_page(viewport={"width": 1600, "height": 900}, device_scale_factor=SCALE)
        page.goto(url)
        page.wait_for_selector("#the_canvas_id.visible", state="attached", timeout=timeout_s * 1000)

        def capture():  # one capture may take longer than Playwright's 30 s on a loaded machine
            page.screenshot(path=str(path), timeout=max(deadline - time.monotonic(), 30) * 1000)

        capture()
        while not shows(path) and time.monotonic() < deadline:
            page.wait_for_timeout(2_000)
            capture()
        browser.close()
    return path


def population_pixels(shot: Path, colours: np.ndarray) -> int:
    """Pixels of the population's colours (as logged: rank, then crowding within the front) in the
    top-left (command-space) view of a rendered UI (not a blank loading screen)."""
    import matplotlib.image

    image = (matplotlib.image.imread(shot)[..., :3] * 255).astype(int)
    if len(np.unique(image.reshape(-1, 3), axis=0)) <= 500:
        return 0  # not a rendered UI (a blank loading screen)
    command_view = image[round(60 * SCALE):round(450 * SCALE), :round(580 * SCALE)]  # CSS px 60-450 down, 0-580 across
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


@pytest.mark.parallel
@pytest.mark.xdist_group("browser")  # one headless Chromium at a time
def test_a_training_runs_recording_served_as_a_live_run_opens_on_the_population(tmp_path):
    """A recording saved by an actual training run (the recipe's smoke preset), replayed into a
    ``RerunStream("serve")`` (the gRPC server with the default blueprint and the web viewer on
    localhost that a live run gets, at the URL it prints), opens in headless Chromium on a view
    where the population shows in its Pareto-rank colours (those of any generation: the colours
    follow ranks, not generations). The file's own blueprint is checked in
    tests/test_viz.py. One test, one page: each page's viewer start-up and first capture cost
    about 40 CPU-s here, and a second test of a curriculum's populations logged live (by the
    same ``log_generation``) cost as much again."""
    recording = tmp_path / "run.rrd"
    # the recipe's main, in this process (an interpreter's imports cost more than the run)
    load("recipes/ppo_mol.py").main(["--preset", "smoke", "--episode-steps", "10", "--no-figures",
                                     "--out", str(tmp_path / "run"),
                                     "--rerun", f"save:{recording}"])
    colours = logged_population_colours(recording)
    assert len(colours) == 8  # smoke: a population of 8
    stream = RerunStream("serve", web_port=free_port(), grpc_port=free_port())
    stream.rec.log_file_from_path(recording)  # the run's log, as the live stream would have sent it
    stream.flush()
    # 8 small points: 15 pixels seen at half resolution (76 at full; a view without them shows none)
    enough = 30 * SCALE**2
    shot = screenshot(stream.url, tmp_path / "viewer.png", lambda shot: population_pixels(shot, colours) > enough)
    assert population_pixels(shot, colours) > enough, f"the population does not show in command space ({shot})"

"""recipes/compare.py under faults: a trial process killed mid-run is resumed from its checkpoint
and ends with the metrics of an uninterrupted run, on the local backend and on Ray; a Ray worker
killed mid-trial loses no finished trial (Ray retries the task, which skips finished trials and
resumes the killed one; the trial's process dies with its worker rather than living on)."""

import json
import os
import signal
import subprocess
import threading
import time
from pathlib import Path

import pytest
from scripts import load
from torchrl.checkpoint import CheckpointRotation

compare = load("recipes/compare.py")

ROOT = Path(__file__).resolve().parents[1]


TRIAL_ARGS = "--episode-steps 30 --total-simulations 64"
SAME = ("grid_mean_distance", "mean_reward_curve", "eval_curve", "population_mean_distance", "simulations")


def grid(out: Path, seeds=("0",)) -> list[str]:
    return ["--methods", "nsga2", "--scenarios", "nominal", "--seeds", *seeds, "--trial-preset", "smoke",
            "--trial-args", TRIAL_ARGS, "--out", str(out)]


def pids(pattern: str) -> list[int]:
    found = subprocess.run(["pgrep", "-f", "--", pattern], capture_output=True, text=True).stdout.split()
    return [int(p) for p in found if int(p) != os.getpid()]


def kill_when_checkpointed(trial: Path, pattern: str, killed: list, timeout: float = 300) -> None:
    """SIGKILL the processes matching ``pattern`` once ``trial`` has a checkpoint (and no metrics)."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        if CheckpointRotation(trial / "checkpoints", keep_last=2).latest() is not None:
            if not (trial / "metrics.json").exists():
                for pid in pids(pattern):
                    os.kill(pid, signal.SIGKILL)
                    killed.append(pid)
            return
        time.sleep(0.05)


@pytest.fixture(scope="module")
def expected(tmp_path_factory) -> dict:
    """The trial, uninterrupted (once for both tests)."""
    trials = compare.main(grid(tmp_path_factory.mktemp("reference")))
    return trials[0]["metrics"]


@pytest.mark.xdist_group("ray")  # with the Ray tests: the reference fixture is computed once
def test_a_killed_trial_resumes_to_the_uninterrupted_metrics_locally(tmp_path, expected):
    out = tmp_path / "faulty"
    trial = out / "trials" / "nsga2-nominal-seed0"
    killed = []
    watcher = threading.Thread(target=kill_when_checkpointed, args=(trial, f"--out {trial}", killed))
    watcher.start()
    trials = compare.main(grid(out))
    watcher.join()
    assert killed, "the trial was never killed"
    log = (out / "trials" / "nsga2-nominal-seed0.log").read_text()
    assert "resumed from" in log  # run_trial's retry went on from the checkpoint
    for key in SAME:
        assert trials[0]["metrics"][key] == expected[key], key


@pytest.mark.xdist_group("ray")  # it kills Ray workers by name: no other Ray test beside it
def test_a_killed_ray_worker_loses_no_finished_trial(tmp_path, expected):
    ray = pytest.importorskip("ray", reason="Ray is not installed (pip install '.[ray]')")
    out = tmp_path / "ray"
    finished = out / "trials" / "nsga2-nominal-seed1"
    compare.main([*grid(out, seeds=("1",))])  # a finished trial, before the faulty run
    stamp = (finished / "metrics.json").stat().st_mtime_ns
    trial = out / "trials" / "nsga2-nominal-seed0"
    killed = []
    # a generous deadline: a local Ray can take minutes to start on a loaded 2-core machine
    watcher = threading.Thread(target=kill_when_checkpointed, args=(trial, "ray::run_trial", killed, 1800))
    watcher.start()
    try:
        trials = compare.main([*grid(out, seeds=("0", "1")), "--backend", "ray"])
    finally:
        ray.shutdown()
    watcher.join()
    assert killed, "no Ray worker was killed"
    assert (finished / "metrics.json").stat().st_mtime_ns == stamp  # the finished trial was not run again
    by_seed = {t["seed"]: t["metrics"] for t in trials}
    for key in SAME:
        assert by_seed[0][key] == expected[key], key
    assert json.loads((finished / "metrics.json").read_text())["simulations"] == 64
    assert not pids(f"--out {trial}")  # no orphan left running

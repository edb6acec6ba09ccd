"""recipes/compare.py's trials, on a real local Ray and under faults: a rerun skips a finished
trial, and a trial process killed mid-run on the local backend is resumed from its checkpoint and
ends with the metrics of an uninterrupted run; a two-trial grid gives the same numbers on Ray as on
the local backend, with one of its Ray workers killed mid-trial (Ray retries the task, which
resumes the trial from its checkpoint; the trial's process dies with its worker rather than living
on).

The tests share one uninterrupted run of the grid and one local Ray (each costs tens of seconds
on 2 cores): they run in one xdist group, so in one worker, where module fixtures are made once."""

import os
import shutil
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


TRIAL_ARGS = "--episode-steps 10 --total-simulations 48 --eval-every 2 --threads 1 --no-figures"
SAME = ("grid_mean_distance", "mean_reward_curve", "eval_curve", "population_mean_distance", "simulations")


def grid(out: Path, seeds=("0",)) -> list[str]:
    return ["--methods", "nsga2", "--scenarios", "nominal", "--seeds", *seeds, "--trial-preset", "smoke",
            "--trial-args", TRIAL_ARGS, "--out", str(out)]


def pids(pattern: str) -> list[int]:
    found = subprocess.run(["pgrep", "-f", "--", pattern], capture_output=True, text=True).stdout.split()
    return [int(p) for p in found if int(p) != os.getpid()]


def parent(pid: int) -> int:
    return int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1])


def kill_when_checkpointed(trial: Path, pattern: str, killed: list, timeout: float = 1800, parents=False) -> None:
    """SIGKILL the processes matching ``pattern`` (or, with ``parents``, the processes that started
    them: the trial's Ray worker) once ``trial`` has a checkpoint and no metrics. The deadline is
    generous: on a loaded 2-core machine a smoke trial has taken minutes to reach its checkpoint."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        if CheckpointRotation(trial / "checkpoints", keep_last=2).latest() is not None:
            if not (trial / "metrics.json").exists():
                for pid in pids(pattern):
                    os.kill(parent(pid) if parents else pid, signal.SIGKILL)
                    killed.append(pid)
            return
        time.sleep(0.05)


def per_seed(trials: list[dict]) -> dict:
    return {t["seed"]: {key: t["metrics"][key] for key in SAME} for t in trials}


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory) -> tuple[Path, list[dict]]:
    """The grid's two trials (seeds 0 and 1), uninterrupted, two at a time: their out and trials."""
    out = tmp_path_factory.mktemp("reference")
    return out, compare.main([*grid(out, seeds=("0", "1")), "--workers", "2"])


@pytest.fixture(scope="module")
def local_ray():
    """One local Ray for this module's tests; compare.py's own ``ray.init`` joins it."""
    ray = pytest.importorskip("ray", reason="Ray is not installed (pip install '.[ray]')")
    ray.init(ignore_reinit_error=True, log_to_driver=False, include_dashboard=False, _node_ip_address="127.0.0.1")
    yield ray
    ray.shutdown()


@pytest.mark.parallel  # the first to ask for the uninterrupted grid, whose two trials run at once
@pytest.mark.xdist_group("ray")
def test_a_rerun_skips_finished_trials_and_resumes_a_killed_one_to_the_uninterrupted_metrics(tmp_path, uninterrupted):
    """A grid rerun over a finished trial (seed 1, copied from the uninterrupted run) and a new one
    (seed 0): the report of the finished one alone runs nothing and says it is partial; the rerun
    leaves the finished trial as it was, and seed 0's process, SIGKILLed once it has a checkpoint,
    is run again by run_trial with --resume (the branch a trial that crashed in an earlier rerun
    takes too) and ends with the uninterrupted run's metrics."""
    reference_out, first = uninterrupted
    assert (reference_out / "report.md").read_text().startswith("# Comparison")
    for name in ("grid_mean_distance.png", "quadrant_density.png", "reward_curves.png"):
        assert (reference_out / "figures" / name).is_file()
    assert per_seed(first)[0]["grid_mean_distance"] != per_seed(first)[1]["grid_mean_distance"]  # the seeds differ
    shutil.copytree(reference_out / "trials" / "nsga2-nominal-seed1", tmp_path / "trials" / "nsga2-nominal-seed1")
    finished = tmp_path / "trials" / "nsga2-nominal-seed1" / "metrics.json"
    stamp = finished.stat().st_mtime_ns
    args = grid(tmp_path, seeds=("0", "1"))
    partial = compare.main([*args, "--report-only"])  # runs nothing: the finished trial alone
    assert per_seed(partial) == {1: per_seed(first)[1]}
    assert partial[0]["config"]["seed"] == 1 and "commit" in partial[0]["config"]["provenance"]  # its config.json too
    assert not (tmp_path / "trials" / "nsga2-nominal-seed0").exists()
    assert "(partial: 1 of 2 trials finished)" in (tmp_path / "report.md").read_text()
    trial, killed = tmp_path / "trials" / "nsga2-nominal-seed0", []
    watcher = threading.Thread(target=kill_when_checkpointed, args=(trial, f"--out {trial}", killed))
    watcher.start()
    second = compare.main(args)
    watcher.join()
    assert killed, "the trial was never killed"
    assert "resumed from" in (tmp_path / "trials" / "nsga2-nominal-seed0.log").read_text()  # run_trial's retry
    assert finished.stat().st_mtime_ns == stamp  # skipped
    assert per_seed(second) == per_seed(first)


@pytest.mark.parallel
@pytest.mark.xdist_group("ray")  # it kills a Ray worker: no other Ray test beside it
def test_a_grid_on_ray_gives_the_local_numbers_with_a_worker_killed(tmp_path, uninterrupted, local_ray):
    """The grid's two trials as Ray tasks at once; the Ray worker running seed 0 is SIGKILLed once
    its trial has a checkpoint. Ray retries that task, which resumes the trial; both trials end with
    the uninterrupted local run's metrics, and the killed trial's process died with its worker."""
    out = tmp_path / "ray"
    trial = out / "trials" / "nsga2-nominal-seed0"
    killed = []
    watcher = threading.Thread(target=kill_when_checkpointed, args=(trial, f"--out {trial}", killed),
                               kwargs={"parents": True})
    watcher.start()
    # both trials at once: a trial of one MuJoCo thread needs one CPU
    on_ray = compare.main([*grid(out, seeds=("0", "1")), "--backend", "ray", "--cpus-per-trial", "1"])
    watcher.join()
    assert killed, "no Ray worker was killed"
    assert "resumed from" in (out / "trials" / "nsga2-nominal-seed0.log").read_text()  # the retried task went on
    assert per_seed(on_ray) == per_seed(uninterrupted[1])
    assert not pids(f"--out {trial}")  # no orphan left running

"""The running trials' last checkpoints, carried to the next machine: checkpoints stay out of git
(benchmarks/protocol.md), so a session that ends on one machine leaves the next one a running
trial's config.json at most, and the queue starts that trial again.

    python benchmarks/park_trials.py --park     # before a session ends: archive and commit
    python benchmarks/park_trials.py --unpark   # on the next machine, before the queue (resume_queue.sh)

``--park`` archives each unfinished trial of the family, the budget sensitivity and the rough
comparison that has a checkpoint (its last checkpoint, logs and records, as
``mol_torchrl.trials.archive`` keeps a finished one: 0.7-0.8 MB) into
``benchmarks/results/parked/STUDY/NAME.tar.gz`` and commits those archives. ``--unpark`` unpacks
each into its trial's directory where this machine has no checkpoint of that trial, so the queue
resumes it from there (its config.json then records the resume and this host) instead of starting
it again (benchmarks/resume_queue.sh and run_rough.sh run it before their queues; it refuses while
a trial runs). benchmarks/commit_finished.sh removes a trial's archive once the trial has finished.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tarfile
import time
from pathlib import Path

from mol_torchrl.cli import first_paragraph
from mol_torchrl.trials import archive, finished, last_checkpoint, unpack

ROOT = Path(__file__).resolve().parents[1]
STUDIES = ("family", "sensitivity", "rough")
PARTIAL = (".copying", ".unpacking", ".unparked")  # directories cut short or being made: never trials


def unfinished(trial: Path) -> bool:
    """Whether ``trial`` holds a started run that has not reached its budget (config.json's)."""
    config = trial / "config.json"
    if not config.is_file():
        return False
    return not finished(trial, json.loads(config.read_text())["total_simulations"])


def parked_path(results: Path, trial: Path) -> Path:
    """Where ``trial`` (``results``/STUDY/trials/NAME) is parked: ``results``/parked/STUDY/NAME.tar.gz."""
    return results / "parked" / trial.parent.parent.name / f"{trial.name}.tar.gz"


def parked_trial(results: Path, parked: Path) -> Path:
    """The trial directory a parked archive belongs to (the inverse of :func:`parked_path`)."""
    return results / parked.parent.name / "trials" / parked.name.removesuffix(".tar.gz")


def parked_checkpoint(path: Path) -> str | None:
    """The name of the checkpoint a parked archive holds, or None (none, or an unreadable archive)."""
    try:
        with tarfile.open(path) as tar:
            return next((name.split("/")[1] for name in tar.getnames() if name.startswith("checkpoints/")), None)
    except (OSError, tarfile.TarError):
        return None


def park(results: Path) -> list[Path]:
    """Archive every unfinished, checkpointed trial of ``results``/STUDY/trials whose last
    checkpoint is not parked already (a new archive of the same checkpoint would only add a blob
    to git); the archives written."""
    written = []
    for study in STUDIES:
        for trial in sorted((results / study / "trials").glob("*/")):
            checkpoint = last_checkpoint(trial)
            if trial.name.endswith(PARTIAL) or checkpoint is None or not unfinished(trial):
                continue
            path = parked_path(results, trial)
            if not (path.is_file() and parked_checkpoint(path) == checkpoint.name):
                written.append(archive(trial, path))
    return written


def unpark(results: Path) -> list[Path]:
    """Unpack each parked archive whose trial has no checkpoint here and has not finished (a
    directory holding only its records, as a recovered checkout has, is replaced once the archive
    is unpacked beside it); the trials unpacked. An archive that cannot be unpacked is reported
    and left, the others still unpacked."""
    unpacked = []
    for parked in sorted((results / "parked").glob("*/*.tar.gz")):
        trial = parked_trial(results, parked)
        if last_checkpoint(trial) is not None or (trial / "config.json").is_file() and not unfinished(trial):
            continue
        staged = trial.with_name(trial.name + ".unparked")
        shutil.rmtree(staged, ignore_errors=True)
        try:
            unpack(parked, staged)
        except (OSError, tarfile.TarError) as err:
            print(f"could not unpark {parked}: {err}; {trial.name} will start again", file=sys.stderr)
            continue
        shutil.rmtree(trial, ignore_errors=True)
        staged.rename(trial)
        unpacked.append(trial)
    return unpacked


def running_trials() -> list[str]:
    """The command lines of the recipe runs on this machine (a trial without its first checkpoint
    yet looks like a recovered directory: unpark must not replace it)."""
    found = subprocess.run(["pgrep", "-af", "recipes/ppo_mol.py"], capture_output=True, text=True).stdout
    return [line for line in found.splitlines() if "pgrep" not in line]


def commit(paths: list[Path], message: str, cwd: Path) -> None:
    """Commit ``paths`` (those still on disk), retried while the committer holds git's index."""
    paths = [str(p) for p in paths if p.exists()]
    if not paths:
        return
    for _ in range(6):
        added = subprocess.run(["git", "add", "--", *paths], cwd=cwd)
        if added.returncode == 0 and subprocess.run(["git", "commit", "-q", "-m", message, "--", *paths],
                                                    cwd=cwd).returncode == 0:
            return
        time.sleep(5)
    raise SystemExit(f"could not commit {paths}: see git's message above")


def main(argv: list[str] | None = None) -> list[Path]:
    parser = argparse.ArgumentParser(description=first_paragraph(__doc__))
    mode = parser.add_mutually_exclusive_group(required=True)
    mode.add_argument("--park", action="store_true", help="archive and commit the unfinished trials' checkpoints")
    mode.add_argument("--unpark", action="store_true", help="unpack the parked trials that lack a checkpoint here")
    parser.add_argument("--results", type=Path, default=ROOT / "benchmarks" / "results")
    parser.add_argument("--no-commit", action="store_true", help="park without committing")
    args = parser.parse_args(argv)
    if args.unpark:
        if running_trials():
            parser.error("a trial is running on this machine (pgrep -af recipes/ppo_mol.py): unpark before its queue "
                         "starts, never beside it")
        done = unpark(args.results)
        for trial in done:
            print(f"unparked {trial.relative_to(args.results)} (resumes from {last_checkpoint(trial).name})")
        return done
    done = park(args.results)
    for path in done:
        print(f"parked {path.relative_to(args.results)} ({path.stat().st_size / 1e6:.2f} MB)")
    # a trial that finished meanwhile is the committer's: its archive may already be gone
    done = [p for p in done if unfinished(parked_trial(args.results, p))]
    if done and not args.no_commit:
        names = ", ".join(parked_trial(args.results, path).name for path in done)
        commit(done, f"Parked the running trials' last checkpoints: {names}", args.results)
    return done


if __name__ == "__main__":
    main()

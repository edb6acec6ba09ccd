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
it again. benchmarks/commit_finished.sh removes a trial's archive in the commit of its records.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
from pathlib import Path

from mol_torchrl.cli import first_paragraph
from mol_torchrl.trials import archive, finished, last_checkpoint, unpack

ROOT = Path(__file__).resolve().parents[1]
STUDIES = ("family", "sensitivity", "rough")


def unfinished(trial: Path) -> bool:
    """Whether ``trial`` holds a started run that has not reached its budget (config.json's)."""
    config = trial / "config.json"
    if not config.is_file():
        return False
    return not finished(trial, json.loads(config.read_text())["total_simulations"])


def park(results: Path) -> list[Path]:
    """Archive every unfinished, checkpointed trial of ``results``/STUDY/trials; the archives written."""
    written = []
    for study in STUDIES:
        for trial in sorted((results / study / "trials").glob("*/")):
            if unfinished(trial) and last_checkpoint(trial) is not None:
                written.append(archive(trial, results / "parked" / study / f"{trial.name}.tar.gz"))
    return written


def unpark(results: Path) -> list[Path]:
    """Unpack each parked archive whose trial has no checkpoint here and is not finished (a
    directory holding only its records, as a recovered checkout has, is replaced); the trials
    unpacked."""
    unpacked = []
    for parked in sorted((results / "parked").glob("*/*.tar.gz")):
        trial = results / parked.parent.name / "trials" / parked.name.removesuffix(".tar.gz")
        if last_checkpoint(trial) is not None or finished(trial):
            continue
        shutil.rmtree(trial, ignore_errors=True)
        unpacked.append(unpack(parked, trial))
    return unpacked


def main(argv: list[str] | None = None) -> list[Path]:
    parser = argparse.ArgumentParser(description=first_paragraph(__doc__))
    mode = parser.add_mutually_exclusive_group(required=True)
    mode.add_argument("--park", action="store_true", help="archive and commit the unfinished trials' checkpoints")
    mode.add_argument("--unpark", action="store_true", help="unpack the parked trials that lack a checkpoint here")
    parser.add_argument("--results", type=Path, default=ROOT / "benchmarks" / "results")
    parser.add_argument("--no-commit", action="store_true", help="park without committing")
    args = parser.parse_args(argv)
    if args.unpark:
        done = unpark(args.results)
        for trial in done:
            print(f"unparked {trial.relative_to(args.results)} (resumes from {last_checkpoint(trial).name})")
        return done
    done = park(args.results)
    for path in done:
        print(f"parked {path.relative_to(args.results)} ({path.stat().st_size / 1e6:.2f} MB)")
    if done and not args.no_commit:
        names = ", ".join(path.name.removesuffix(".tar.gz") for path in done)
        subprocess.run(["git", "add", "--", *map(str, done)], cwd=args.results, check=True)
        subprocess.run(["git", "commit", "-q", "-m", f"Parked the running trials' last checkpoints: {names}",
                        "--", *map(str, done)], cwd=args.results, check=True)
    return done


if __name__ == "__main__":
    main()

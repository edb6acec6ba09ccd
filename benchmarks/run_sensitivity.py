"""The budget sensitivity of benchmarks/protocol.md (exploratory): seeds 0-2 of random and nsga2 in
run, then in limited, each family trial resumed from its final checkpoint to 45 000 simulations in
a copy of its directory, by the frozen commit's recipe, two at a time; then the report (the
``sensitivity`` section of benchmarks/README.md and its figure).

    python benchmarks/run_sensitivity.py --frozen /work/family     # benchmarks/run_family.sh runs this
    python benchmarks/run_sensitivity.py --report-only

    python benchmarks/run_sensitivity.py --archive     # as each family trial it needs finishes

A cell whose family trial has not finished waits (listed, not run); an extension that finished is
not run again; a killed one resumes from its own last checkpoint, and one that fails three times
is reported missing. The family's own trial directories are only read.

Checkpoints stay out of git, so a new machine would have a family trial's records and not the
checkpoint its extension resumes from. ``--archive`` keeps each needed trial's last checkpoint,
logs and records as ``sources/NAME.tar.gz`` (about 0.8 MB; committed), and an extension whose
family trial has no checkpoint here starts from that archive.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tarfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import NamedTuple

from torchrl.checkpoint import CheckpointRotation

from mol_torchrl.reporting import write_section
from mol_torchrl.reporting.sensitivity import CELLS, TOTAL, sensitivity_figure, sensitivity_report
from mol_torchrl.run.records import upgrade
from mol_torchrl.trials import finished, run_trial

ROOT = Path(__file__).resolve().parents[1]

FAMILY = ROOT / "benchmarks" / "results" / "family" / "trials"
OUT = ROOT / "benchmarks" / "results" / "sensitivity"


class Cell(NamedTuple):
    """One extension: its family trial (``source``, read only), that trial's archive (``saved``)
    and the copy it runs in (``copy``)."""

    method: str
    scenario: str
    seed: int
    source: Path
    saved: Path
    copy: Path

    @property
    def name(self) -> str:
        return self.copy.name

    @property
    def info(self) -> dict:
        return {"method": self.method, "scenario": self.scenario, "seed": self.seed}


def last_checkpoint(trial: Path) -> Path | None:
    return CheckpointRotation(trial / "checkpoints", keep_last=2).latest()


def _plain(member: tarfile.TarInfo) -> tarfile.TarInfo:
    member.uid = member.gid = 0
    member.uname = member.gname = ""
    return member


def archive(source: Path, path: Path) -> None:
    """The finished family trial ``source`` as its extension needs it, in one file for git:
    config.json, metrics.json, logs/ and its last checkpoint."""
    members = [source / "config.json", source / "metrics.json", source / "logs", last_checkpoint(source)]
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(path.name + ".partial")
    with tarfile.open(partial, "w:gz") as tar:
        for member in members:
            tar.add(member, arcname=str(member.relative_to(source)), filter=_plain)
    partial.rename(path)


def extend(cell: Cell, frozen: Path, total: int) -> str:
    """Copy the cell's finished family trial to its copy (once; from its archive where the
    checkpoint is not on this machine; the PNGs left behind, the report redraws them) and run the
    frozen recipe there to ``total`` simulations: 'extended', or 'failed' after three tries."""
    source, saved, copy = cell.source, cell.saved, cell.copy
    if not copy.exists():
        partial = copy.with_name(copy.name + ".copying")  # a copy cut short is never taken for a trial
        shutil.rmtree(partial, ignore_errors=True)
        if last_checkpoint(source):
            shutil.copytree(source, partial, ignore=shutil.ignore_patterns("*.png"))
        else:
            with tarfile.open(saved) as tar:
                tar.extractall(partial, filter="data")
        partial.rename(copy)
    command = [sys.executable, str(frozen / "recipes" / "ppo_mol.py"), "--out", str(copy),
               "--total-simulations", str(total)]  # run_trial adds --resume: the copy holds the checkpoints
    try:
        run_trial(str(copy), command, simulations=total, cwd=frozen, env={**os.environ, "PYTHONPATH": str(frozen)})
    except RuntimeError as err:
        print(err, flush=True)
        return "failed"
    return "extended"


def load(trial: Path, info: dict) -> dict:
    return {**info, "metrics": upgrade(json.loads((trial / "metrics.json").read_text()))}


def main(argv: list[str] | None = None) -> str:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--frozen", type=Path, help="the frozen commit's worktree, whose recipe extends the trials")
    parser.add_argument("--family", type=Path, default=FAMILY, help="the family's trials (read only)")
    parser.add_argument("--out", type=Path, default=OUT, help="where the extensions and the report go")
    parser.add_argument("--total-simulations", type=int, default=TOTAL)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--report-only", action="store_true", help="run nothing: report the finished extensions")
    parser.add_argument("--archive", action="store_true",
                        help="only archive the finished family trials' last checkpoints (sources/NAME.tar.gz)")
    parser.add_argument("--allow-changes", action="store_true",
                        help="run from a worktree whose tracked files differ from its commit (tests only)")
    parser.add_argument("--no-section", action="store_true", help="do not write the report into benchmarks/README.md")
    args = parser.parse_args(argv)
    if args.workers < 1:
        parser.error(f"--workers {args.workers}: expected >= 1.")
    trials, sources = args.out / "trials", args.out / "sources"
    cells = []
    for method, scenario, seed in CELLS:
        name = f"{method}-{scenario}-seed{seed}"  # compare.py's trial directory names
        cells.append(Cell(method, scenario, seed, args.family / name, sources / f"{name}.tar.gz", trials / name))
    for cell in cells:
        if args.archive and not cell.saved.exists() and finished(cell.source) and last_checkpoint(cell.source):
            archive(cell.source, cell.saved)
            print(f"archived {cell.name}: {cell.saved} ({cell.saved.stat().st_size / 1e6:.2f} MB)", flush=True)
    if args.archive:
        return ""
    if not args.report_only:
        if args.frozen is None or not (args.frozen / "recipes" / "ppo_mol.py").is_file():
            parser.error(f"--frozen {args.frozen}: expected the frozen commit's worktree (with recipes/ppo_mol.py).")
        status = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=args.frozen,
                                capture_output=True, text=True)
        if not args.allow_changes and status.returncode:
            parser.error(f"--frozen {args.frozen}: not a git worktree ({status.stderr.strip()}).")
        if not args.allow_changes and status.stdout:
            parser.error(f"--frozen {args.frozen} has changes to tracked files: the extensions would not be the "
                         f"frozen commit's:\n{status.stdout}")
    trials.mkdir(parents=True, exist_ok=True)
    done = lambda cell: finished(cell.copy, args.total_simulations)  # noqa: E731
    pending = [c for c in cells if finished(c.source) and not done(c)]
    # a copy already made holds its own checkpoints; else the family trial's, or its archive
    lost = [c.name for c in pending if not c.copy.exists() and not last_checkpoint(c.source) and not c.saved.exists()]
    ready = [c for c in pending if c.name not in lost]
    failed = []
    if not args.report_only and ready:
        print(f"{len(ready)} extensions to {args.total_simulations:,} simulations -> {trials}", flush=True)
        with ThreadPoolExecutor(max_workers=args.workers) as pool:
            results = list(pool.map(lambda c: extend(c, args.frozen.resolve(), args.total_simulations), ready))
        failed = [c.name for c, result in zip(ready, results) if result == "failed"]
    waiting = [c.name + (" (not extended yet)" if finished(c.source) else "") for c in cells
               if not done(c) and c.name not in failed + lost]
    pairs = [(load(c.source, c.info), load(c.copy, c.info)) for c in cells if done(c)]
    text = sensitivity_report(pairs, waiting, failed, lost)
    figure = sensitivity_figure(pairs, args.out / "eval_curves.png")
    (args.out / "report.md").write_text(text)
    print(text)
    if not args.no_section:
        if figure is not None and figure.is_relative_to(ROOT / "benchmarks"):
            text += f"\n\n![sensitivity]({figure.relative_to(ROOT / 'benchmarks')})"
        write_section(ROOT / "benchmarks" / "README.md", "sensitivity", text,
                      command="python benchmarks/run_sensitivity.py " + " ".join(argv or sys.argv[1:]))
    return text


if __name__ == "__main__":
    main()

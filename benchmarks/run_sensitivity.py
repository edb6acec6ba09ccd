"""The budget sensitivity of benchmarks/protocol.md (exploratory): seeds 0-2 of random and nsga2 in
run, then in limited, each family trial resumed from its final checkpoint to 45 000 simulations in
a copy of its directory, by the frozen commit's recipe, two at a time; then the report (the
``sensitivity`` section of benchmarks/README.md and its figure).

    python benchmarks/run_sensitivity.py --frozen /work/family   # what benchmarks/run_family.sh runs
    python benchmarks/run_sensitivity.py --archive               # as each family trial it needs finishes
    python benchmarks/run_sensitivity.py --report-only

A cell whose family trial has not finished waits (listed, not run); an extension that finished is
not run again; a killed one resumes from its own last checkpoint; one that fails three times is
reported missing (a rerun tries it again). An extension only ever resumes: never a fresh start.
The family's own trial directories are only read.

Checkpoints stay out of git, so a new machine has a family trial's records and not the checkpoint
its extension resumes from. ``--archive`` keeps each source trial's last checkpoint, logs and
records as ``sources/NAME.tar.gz`` (0.7-0.8 MB; committed), and an extension whose family trial
has no checkpoint here starts from that archive.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import NamedTuple

from mol_torchrl.cli import first_paragraph
from mol_torchrl.reporting import write_section
from mol_torchrl.reporting.family import FROZEN
from mol_torchrl.reporting.sensitivity import CELLS, TOTAL, sensitivity_figure, sensitivity_report
from mol_torchrl.run.records import upgrade
from mol_torchrl.trials import archive, finished, last_checkpoint, run_trial, unpack

ROOT = Path(__file__).resolve().parents[1]
FAMILY = ROOT / "benchmarks" / "results" / "family" / "trials"
OUT = ROOT / "benchmarks" / "results" / "sensitivity"


class Cell(NamedTuple):
    """One extension: its family trial (``source``, read only), that trial's archive
    (``archived``) and the copy the extension runs in (``copy``)."""

    method: str
    scenario: str
    seed: int
    source: Path
    archived: Path
    copy: Path

    @property
    def name(self) -> str:
        return self.copy.name

    def resumable(self) -> bool:
        """Whether there is a checkpoint to extend from: the copy's own, the family trial's, or its archive."""
        return bool(last_checkpoint(self.copy) or last_checkpoint(self.source) or self.archived.is_file())


def make_copy(cell: Cell) -> None:
    """The copy the extension runs in, from the family trial where its checkpoint is on this
    machine, else from its archive (the PNGs left behind: the report redraws them). A copy without
    a checkpoint (one cut short, or its committed records on a new machine) is remade."""
    shutil.rmtree(cell.copy, ignore_errors=True)
    if last_checkpoint(cell.source):
        partial = cell.copy.with_name(cell.copy.name + ".copying")  # a cut-short copy is never taken for a run
        shutil.rmtree(partial, ignore_errors=True)
        shutil.copytree(cell.source, partial, ignore=shutil.ignore_patterns("*.png"))
        partial.rename(cell.copy)
    else:
        unpack(cell.archived, cell.copy)


def extend(cell: Cell, frozen: Path, total: int) -> bool:
    """Run the frozen recipe in the cell's copy to ``total`` simulations, resuming only; False
    after three failed tries."""
    if not last_checkpoint(cell.copy):
        make_copy(cell)
    command = [sys.executable, str(frozen / "recipes" / "ppo_mol.py"), "--out", str(cell.copy),
               "--total-simulations", str(total)]  # run_trial adds --resume
    try:
        run_trial(str(cell.copy), command, simulations=total, cwd=frozen, env={**os.environ, "PYTHONPATH": str(frozen)},
                  fresh=False)
    except RuntimeError as err:
        print(err, flush=True)
        return False
    return True


def load_pair(cell: Cell) -> tuple[dict, dict]:
    """The family trial and its extension as the report reads them, after checking the extension
    is that trial's: the same curriculum, scenario and seed, resumed, its evaluation curve
    beginning with the family trial's."""
    info = {"method": cell.method, "scenario": cell.scenario, "seed": cell.seed}
    short, long = (upgrade(json.loads((d / "metrics.json").read_text())) for d in (cell.source, cell.copy))
    config = json.loads((cell.copy / "config.json").read_text())
    found = (config.get("curriculum"), config.get("scenario"), config.get("seed"))
    curve = short.get("eval_curve", [])
    if found != (cell.method, cell.scenario, cell.seed) or not config.get("resumed") \
            or long.get("eval_curve", [])[:len(curve)] != curve:
        raise ValueError(f"{cell.copy} is not an extension of {cell.source}: config {found}, "
                         f"{len(config.get('resumed', []))} resumes, evaluation curves that differ or not.")
    return {**info, "metrics": short}, {**info, "metrics": long, "config": config}


def main(argv: list[str] | None = None) -> str:
    parser = argparse.ArgumentParser(description=first_paragraph(__doc__))
    parser.add_argument("--frozen", type=Path, help="the frozen commit's worktree, whose recipe extends the trials")
    parser.add_argument("--family", type=Path, default=FAMILY, help="the family's trials (read only)")
    parser.add_argument("--out", type=Path, default=OUT, help="where the extensions, archives and report go")
    parser.add_argument("--total-simulations", type=int, default=TOTAL)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--archive", action="store_true",
                        help="only archive the finished source trials' last checkpoints (sources/NAME.tar.gz)")
    parser.add_argument("--report-only", action="store_true", help="run nothing: report the finished extensions")
    parser.add_argument("--any-worktree", action="store_true",
                        help="run another commit's recipe, or one with changes (tests only)")
    parser.add_argument("--no-section", action="store_true", help="do not write the report into benchmarks/README.md")
    args = parser.parse_args(argv)
    if args.workers < 1:
        parser.error(f"--workers {args.workers}: expected >= 1.")
    cells = []
    for method, scenario, seed in CELLS:
        name = f"{method}-{scenario}-seed{seed}"  # compare.py's trial directory names
        cells.append(Cell(method, scenario, seed, args.family / name, args.out / "sources" / f"{name}.tar.gz",
                          args.out / "trials" / name))
    for cell in cells if not args.report_only else []:  # before an extension, too: the archive outlives this machine
        if not cell.archived.exists() and finished(cell.source) and last_checkpoint(cell.source):
            archive(cell.source, cell.archived)
            print(f"archived {cell.name}: {cell.archived} ({cell.archived.stat().st_size / 1e6:.2f} MB)")
    if args.archive:
        return ""
    if not args.report_only:
        check_frozen(parser, args.frozen, args.any_worktree)

    def extended(cell: Cell) -> bool:
        return finished(cell.copy, args.total_simulations)

    (args.out / "trials").mkdir(parents=True, exist_ok=True)
    pending = [c for c in cells if finished(c.source) and not extended(c)]
    lost = [c.name for c in pending if not c.resumable()]
    ready = [c for c in pending if c.resumable()]
    failed = []
    if not args.report_only and ready:
        print(f"{len(ready)} extensions to {args.total_simulations:,} simulations -> {args.out / 'trials'}", flush=True)
        with ThreadPoolExecutor(max_workers=args.workers) as pool:
            results = list(pool.map(lambda c: extend(c, args.frozen.resolve(), args.total_simulations), ready))
        failed = [c.name for c, ok in zip(ready, results) if not ok]
    waiting = [c.name + (" (not extended yet)" if finished(c.source) else "") for c in cells
               if not extended(c) and c.name not in failed + lost]
    pairs = [load_pair(c) for c in cells if extended(c)]
    text = sensitivity_report(pairs, waiting, failed, lost, total=args.total_simulations)
    figure = sensitivity_figure(pairs, args.out / "eval_curves.png")
    (args.out / "report.md").write_text(text)
    print(text)
    if not args.no_section:
        if figure is not None and figure.is_relative_to(ROOT / "benchmarks"):
            text += f"\n\n![sensitivity]({figure.relative_to(ROOT / 'benchmarks')})"
        write_section(ROOT / "benchmarks" / "README.md", "sensitivity", text,
                      command="python benchmarks/run_sensitivity.py " + " ".join(argv or sys.argv[1:]))
    return text


def check_frozen(parser: argparse.ArgumentParser, frozen: Path | None, any_worktree: bool) -> None:
    """Refuse a --frozen that is not the protocol's frozen commit, unchanged (with ``any_worktree``:
    one without the recipe only)."""
    if frozen is None or not (frozen / "recipes" / "ppo_mol.py").is_file():
        parser.error(f"--frozen {frozen}: expected the frozen commit's worktree (with recipes/ppo_mol.py).")
    if any_worktree:
        return
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=frozen, capture_output=True, text=True)
    if head.returncode or head.stdout.strip() != FROZEN:
        parser.error(f"--frozen {frozen}: at {head.stdout.strip() or head.stderr.strip()}, not the frozen {FROZEN}.")
    changes = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=frozen,
                             capture_output=True, text=True).stdout
    if changes:
        parser.error(f"--frozen {frozen} has changes to tracked files: the extensions would not be the frozen "
                     f"commit's:\n{changes}")


if __name__ == "__main__":
    main()

"""The budget sensitivity of benchmarks/protocol.md (exploratory): seeds 0-2 of random and nsga2 in
run, then in limited, each family trial resumed from its final checkpoint to 45 000 simulations in
a copy of its directory, by the frozen commit's recipe, two at a time; then the report (the
``sensitivity`` section of benchmarks/README.md and its figure).

    python benchmarks/run_sensitivity.py --frozen /work/family     # benchmarks/run_family.sh runs this
    python benchmarks/run_sensitivity.py --report-only

A cell whose family trial has not finished waits (listed, not run); an extension that finished is
not run again; a killed one resumes from its own last checkpoint, and one that fails three times
is reported missing. The family's own trial directories are only read.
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

from mol_torchrl.reporting import write_section
from mol_torchrl.reporting.sensitivity import CELLS, TOTAL, sensitivity_figure, sensitivity_report
from mol_torchrl.run.records import upgrade
from mol_torchrl.trials import finished, run_trial

ROOT = Path(__file__).resolve().parents[1]

FAMILY = ROOT / "benchmarks" / "results" / "family" / "trials"
OUT = ROOT / "benchmarks" / "results" / "sensitivity"


def name(method: str, scenario: str, seed: int) -> str:
    return f"{method}-{scenario}-seed{seed}"  # compare.py's trial directory names


def extend(source: Path, copy: Path, frozen: Path, total: int) -> str:
    """Copy the finished trial ``source`` to ``copy`` (once; the PNGs left behind, the report
    redraws them) and run the frozen recipe there to ``total`` simulations: 'extended', or
    'failed' after three tries."""
    if not copy.exists():
        partial = copy.with_name(copy.name + ".copying")  # a copy cut short is never taken for a trial
        shutil.rmtree(partial, ignore_errors=True)
        shutil.copytree(source, partial, ignore=shutil.ignore_patterns("*.png"))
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
    parser.add_argument("--allow-changes", action="store_true",
                        help="run from a worktree whose tracked files differ from its commit (tests only)")
    parser.add_argument("--no-section", action="store_true", help="do not write the report into benchmarks/README.md")
    args = parser.parse_args(argv)
    if args.workers < 1:
        parser.error(f"--workers {args.workers}: expected >= 1.")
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
    trials = args.out / "trials"
    trials.mkdir(parents=True, exist_ok=True)
    cells = [(m, sc, seed, args.family / name(m, sc, seed), trials / name(m, sc, seed)) for m, sc, seed in CELLS]
    ready = [c for c in cells if finished(c[3]) and not finished(c[4], args.total_simulations)]
    failed = []
    if not args.report_only and ready:
        print(f"{len(ready)} extensions to {args.total_simulations:,} simulations -> {trials}", flush=True)
        with ThreadPoolExecutor(max_workers=args.workers) as pool:
            done = list(pool.map(lambda c: extend(c[3], c[4], args.frozen.resolve(), args.total_simulations), ready))
        failed = [name(*c[:3]) for c, result in zip(ready, done) if result == "failed"]
    waiting = [name(*c[:3]) + ("" if not finished(c[3]) else " (not extended yet)") for c in cells
               if not finished(c[4], args.total_simulations) and name(*c[:3]) not in failed]
    pairs = []
    for method, scenario, seed, source, copy in cells:
        if finished(copy, args.total_simulations):
            info = {"method": method, "scenario": scenario, "seed": seed}
            pairs.append((load(source, info), load(copy, info)))
    text = sensitivity_report(pairs, waiting, failed)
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

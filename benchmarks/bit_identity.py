"""Does this checkout train exactly as another one does? The smoke preset of each (method,
scenario), run from both checkouts, metrics.json compared key by key to the last digit.

Each run is ``recipes/ppo_mol.py --preset smoke --seed 0 --threads 1`` of its checkout (its own
package, by ``PYTHONPATH``), two at a time. Keys that measure the machine, not the training
(``wall_time_s``, ``time_share``, ``peak_rss_mb``, ``physics_s``, the provenance) and keys present
in one checkout's metrics only (added since) are left out and listed. Exit status 1 if any
compared key differs.

    python benchmarks/bit_identity.py --base /path/to/worktree [--methods nsga2 moead adr random]
        [--scenarios nominal limited] [--out runs/bit_identity]
    python benchmarks/bit_identity.py --base /path/to/worktree --checkpoint [--out ...]

``--checkpoint`` instead runs the recipe's defaults (compiled PPO) for 900 simulations from both
checkouts and compares their last checkpoints file by file, byte for byte.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from mol_torchrl.cli import first_paragraph

ROOT = Path(__file__).resolve().parents[1]
MACHINE_KEYS = ("wall_time_s", "time_share", "peak_rss_mb", "physics_s", "provenance", "provenance_start",
                "provenance_resumed")
# checkpoint files that differ between any two runs of one checkout (checked: this checkout against
# itself): the manifest's id and time, the logger's run path, and TorchRL's GlobalRNGState's python
# and numpy generators (its state.json and second tensor), which nothing seeds and training never
# draws from (the torch generator, its first tensor, is compared)
RUN_NOISE = ("manifest.json", "components/0005-logger/state.json", "components/0009-rng/state.json",
             "components/0009-rng/state/tensor_00000001.memmap")


def train(checkout: Path, method: str, scenario: str, out: Path, flags: tuple[str, ...] = ("--preset", "smoke")
          ) -> dict:
    """A run of ``checkout``'s recipe (the smoke preset by default); its metrics.json."""
    out.parent.mkdir(parents=True, exist_ok=True)
    command = [sys.executable, str(checkout / "recipes" / "ppo_mol.py"), *flags, "--curriculum", method,
               "--scenario", scenario, "--seed", "0", "--threads", "1", "--out", str(out)]
    done = subprocess.run(command, cwd=checkout, env={**os.environ, "PYTHONPATH": str(checkout)},
                          capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} failed:\n{done.stderr[-2000:]}")
    return json.loads((out / "metrics.json").read_text())


def compare(a: dict, b: dict) -> tuple[list[str], list[str]]:
    """Keys whose values differ, and keys present on one side only."""
    differ = [k for k in sorted(a.keys() & b.keys()) if k not in MACHINE_KEYS and a[k] != b[k]]
    return differ, sorted(a.keys() ^ b.keys())


def compare_checkpoints(this: Path, base: Path) -> list[str]:
    """The files of the two runs' last checkpoints that differ (or exist on one side only)."""
    def last(run: Path) -> Path:
        return sorted((run / "checkpoints").glob("checkpoint-*"))[-1]

    a, b = last(this), last(base)
    files = {p.relative_to(a) for p in a.rglob("*") if p.is_file()} | {p.relative_to(b) for p in b.rglob("*")
                                                                        if p.is_file()}
    return sorted(str(f) for f in files if str(f) not in RUN_NOISE and not (
        (a / f).is_file() and (b / f).is_file() and (a / f).read_bytes() == (b / f).read_bytes()))


def main() -> None:
    parser = argparse.ArgumentParser(description=first_paragraph(__doc__))
    parser.add_argument("--base", type=Path, required=True)
    parser.add_argument("--methods", nargs="+", default=["nsga2", "moead", "adr", "random"])
    parser.add_argument("--scenarios", nargs="+", default=["nominal", "limited"])
    parser.add_argument("--out", type=Path, default=Path("runs/bit_identity"))
    parser.add_argument("--checkpoint", action="store_true",
                        help="compare the checkpoints of a compiled 900-simulation run instead")
    args = parser.parse_args()
    out = args.out.resolve()
    if out.exists() and any(out.iterdir()):
        raise SystemExit(f"--out {out} is not empty: choose another (each run needs a fresh directory).")
    if args.checkpoint:
        flags = ("--total-simulations", "900", "--eval-every", "0")
        with ThreadPoolExecutor(max_workers=2) as pool:
            this, base = pool.map(lambda c: train(c[1], "nsga2", "nominal", out / c[0], flags),
                                  (("this", ROOT), ("base", args.base.resolve())))
        differ = compare_checkpoints(out / "this", out / "base")
        metrics = compare(this, base)[0]
        print(f"compiled 900-simulation run: checkpoint files that differ: {', '.join(differ) or 'none'} "
              f"(of all but {len(RUN_NOISE)} that differ between any two runs); metrics.json keys that differ: "
              f"{', '.join(metrics) or 'none'}")
        sys.exit(1 if differ or metrics else 0)
    cells = [(m, s) for m in args.methods for s in args.scenarios]
    jobs = [(name, checkout, m, s) for m, s in cells
            for name, checkout in (("this", ROOT), ("base", args.base.resolve()))]
    with ThreadPoolExecutor(max_workers=2) as pool:
        results = dict(zip([(name, m, s) for name, _, m, s in jobs],
                           pool.map(lambda j: train(j[1], j[2], j[3], out / j[0] / f"{j[2]}-{j[3]}"), jobs)))
    failed = False
    print("| method | scenario | grid distance (this / base) | differing keys | keys on one side only |")
    print("|---|---|---|---|---|")
    for m, s in cells:
        this, base = results["this", m, s], results["base", m, s]
        differ, one_side = compare(this, base)
        failed |= bool(differ)
        print(f"| {m} | {s} | {this['grid_mean_distance']!r} / {base['grid_mean_distance']!r} | "
              f"{', '.join(differ) or 'none'} | {', '.join(one_side) or 'none'} |")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()

"""Reproduce the paper's comparison: methods x scenarios x seeds of recipes/ppo_mol.py, locally or
on a Ray cluster, then tables, Welch t-tests and figures.

    python recipes/compare.py --preset family               # the declared family (benchmarks/protocol.md)
    python recipes/compare.py --preset quick                # the learned comparison (hours on 2 cores)
    python recipes/compare.py --preset quick --seeds 3 4    # more seeds of it
    python recipes/compare.py --preset paper --backend ray --address auto   # ten trials, 45 000 simulations
    python recipes/compare.py --methods nsga2 random --scenarios nominal --seeds 0 1 --trial-preset smoke

Each trial is one run of the recipe in its own process, writing to OUT/trials/METHOD-SCENARIO-seedS.
A rerun skips finished trials (their metrics.json exists) and retries crashed ones, resuming from
their last checkpoint. The report goes to OUT/report.md and the figures to OUT/figures/; a preset
with a ``section`` also writes its report into that section of benchmarks/README.md. The quick
preset's OUT is under benchmarks/results: its finished trials (metrics, CSV logs, curves; not
their checkpoints, which git ignores) are committed, so the same command on a new machine skips
them and runs only what is missing.
"""

from __future__ import annotations

import argparse
import json
import re
import shlex
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import mol_torchrl
from mol_torchrl.cli import first_paragraph
from mol_torchrl.curriculum import parse_curriculum
from mol_torchrl.reporting import figures, report, write_section
from mol_torchrl.reporting.family import DESIGNS, FROZEN, family_report
from mol_torchrl.run.records import upgrade
from mol_torchrl.trials import run_trial

ROOT = Path(__file__).resolve().parents[1]

METHODS = ("nsga2", "moead", "adr", "random")
SCENARIOS = ("nominal", "limited", "back", "run")
# the declared comparison of benchmarks/protocol.md: its cells in stages, each stage's trials
# ordered by seed index across its cells (a partial queue is a balanced design)
FAMILY_SCENARIOS = ["limited", "back", "run"]
FAMILY = [
    [("random", FAMILY_SCENARIOS, list(range(10))), ("nsga2", FAMILY_SCENARIOS, list(range(10))),
     ("moead", FAMILY_SCENARIOS, list(range(10))), ("adr+episodes", FAMILY_SCENARIOS, list(range(5))),
     ("nsga2+magnitude+immigrants50", ["limited", "back"], list(range(100, 110)))],
    [("random", ["nominal"], list(range(5))), ("nsga2", ["nominal"], list(range(5))),
     ("moead", ["nominal"], list(range(5)))],
]

# the rough-terrain comparison of benchmarks/protocol_rough.md (#34): the terrain baselines, NSGA-III
# and NSGA-II (the ablation) over commands and tiles, seeds 0-4, the first three the pilot
ROUGH = [[(method, ["rough"], list(range(5))) for method in ("terrain-uniform", "terrain-levels", "nsga3", "nsga2")]]


def declared(stage: list) -> dict[tuple[str, str], list[int]]:
    """A stage of cells as (method, scenario) -> its seeds."""
    return {(method, scenario): seeds for method, scenarios, seeds in stage for scenario in scenarios}


def named_frozen(protocol: str) -> str | None:
    """The frozen commit a protocol names in its ``- Frozen commit: `SHA` ...`` line (None before
    it is named; two such lines are refused): the one place it is written."""
    path = ROOT / protocol
    found = re.findall(r"^- Frozen commit: `([0-9a-f]{40})`", path.read_text(), flags=re.M) if path.is_file() else []
    if len(found) > 1:
        raise ValueError(f"{protocol} names {len(found)} frozen commits {found}: expected one.")
    return found[0] if found else None


def failed_trials(path: Path, cells: dict) -> list[tuple[str, str, int]]:
    """The declared trials ``path`` (a results directory's missing.json) lists as failed three
    times: ``[[method, scenario, seed, why], ...]``; an entry of another shape, or not declared, is
    refused naming it."""
    if not path.is_file():
        return []
    failed = []
    for entry in json.loads(path.read_text()):
        ok = isinstance(entry, list) and len(entry) == 4 and isinstance(entry[2], int) and isinstance(entry[3], str)
        if not ok or (entry[0], entry[1]) not in cells or entry[2] not in cells[(entry[0], entry[1])]:
            raise ValueError(f"{path}: entry {entry!r}: expected [method, scenario, seed, why] of a declared trial.")
        failed.append((entry[0], entry[1], entry[2]))
    return failed


PRESETS = {
    "family": dict(cells=FAMILY, trial_preset="quick", trial_args="--threads 1", workers=2,
                   out="benchmarks/results/family", section="family", frozen=FROZEN, design="family"),
    # its frozen commit: the one protocol_rough.md names before its first trial (None until then)
    "rough": dict(cells=ROUGH, trial_preset="quick", trial_args="--threads 1", workers=2,
                  out="benchmarks/results/rough", section="rough", frozen=named_frozen("benchmarks/protocol_rough.md"),
                  design="rough", declared_methods=["terrain-uniform", "terrain-levels", "nsga3"]),  # nsga2: ablation
    # the comparison where policies learn: every method and scenario at the quick preset's 20 000
    # simulations (measured: every method walks there on nominal), limited and back first, two
    # trials at a time with one MuJoCo thread each (on 2 cores: more throughput than one trial on both)
    "quick": dict(scenarios=["limited", "back", "nominal", "run"], first=["limited", "back"], seeds=[0, 1, 2],
                  trial_preset="quick", trial_args="--threads 1", workers=2,
                  out="benchmarks/results/compare-quick", section="compare_quick"),
    # 4 methods x 2 scenarios x 3 seeds of 3 000 simulations: measured 109 trial-minutes on 2 cores
    # (3 minutes a trial alone); too short to learn to walk (benchmarks/README.md, compare_cpu_small)
    "cpu-small": dict(scenarios=["nominal", "limited"], seeds=[0, 1, 2], trial_preset=None,
                      trial_args="--total-simulations 3000 --lr-drop-at 2000 --schedule-at 0,3,6 --reward paper"),
    # the paper: ten trials of 45 000 simulations per method and scenario, with the recipe's defaults
    # (which learn here: 0.02 s, learned std, kernel RL reward); cpu-small pins eq. (1), as it was run
    "paper": dict(scenarios=list(SCENARIOS), seeds=list(range(10)), trial_preset=None, trial_args=""),
    # ablations on nominal with NSGA-II (5 seeds each in the paper)
    "ablation-mutation": dict(methods=["nsga2"], scenarios=["nominal"], seeds=list(range(5)), trial_preset=None,
                              variants={f"P-{p}-S-{s}": f"--mutation {pv} --strength {sv}"
                                        for p, pv in (("08", "0.8,0.6,0.4"), ("1", "1.0,0.8,0.6"))
                                        for s, sv in (("05", "0.05,0.025,0.005"), ("10", "0.1,0.05,0.01"),
                                                      ("15", "0.15,0.075,0.03"))}),
    "ablation-rollouts": dict(methods=["nsga2", "adr", "random"], scenarios=["nominal"], seeds=list(range(5)),
                              trial_preset=None,
                              variants={f"R{r}-U{u}": f"--rollouts-per-generation {r} --updates-per-rollout {u}"
                                        for r in (2, 4, 6) for u in (1, 2)}),
}


def method_label(label: str) -> str:
    """A --methods entry: a curriculum of the recipe, variants included (argparse type)."""
    try:
        parse_curriculum(label)
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None
    return label


def trial_command(out: Path, method: str, scenario: str, seed: int, preset: str | None, extra: str) -> list[str]:
    command = [sys.executable, str(ROOT / "recipes" / "ppo_mol.py"), "--curriculum", method, "--scenario", scenario,
               "--seed", str(seed), "--out", str(out), *shlex.split(extra)]
    if preset:
        command += ["--preset", preset]
    return command


def run_all(jobs: list[tuple[dict, str, list[str]]], backend: str, address: str | None, workers: int,
            cpus_per_trial: float = 2) -> list[dict]:
    """Run trials on the local machine (``workers`` at a time) or on Ray (a task each, reserving
    ``cpus_per_trial`` of the cluster's CPUs)."""
    if backend == "ray":
        import ray

        if address is None:  # a local Ray on the loopback interface only
            ray.init(ignore_reinit_error=True, log_to_driver=False, include_dashboard=False,
                     _node_ip_address="127.0.0.1")
        else:
            ray.init(address=address, ignore_reinit_error=True, log_to_driver=False)
        remote = ray.remote(num_cpus=cpus_per_trial)(run_trial)
        results = ray.get([remote.remote(out, command) for _, out, command in jobs])
    else:
        with ThreadPoolExecutor(max_workers=workers) as pool:
            results = list(pool.map(lambda job: run_trial(job[1], job[2]), jobs))
    return [{**info, "metrics": metrics, "config": trial_config(out)} for (info, out, _), metrics in zip(jobs, results)]


def trial_config(out: str | Path) -> dict:
    """A trial's config.json (its settings and provenance), or {} where it wrote none."""
    path = Path(out) / "config.json"
    return json.loads(path.read_text()) if path.is_file() else {}


def finished_trials(jobs: list[tuple[dict, str, list[str]]]) -> list[dict]:
    """The jobs whose trial wrote its metrics.json, as run_all returns them."""
    return [{**info, "metrics": upgrade(json.loads((Path(out) / "metrics.json").read_text())),
             "config": trial_config(out)} for info, out, _ in jobs if (Path(out) / "metrics.json").is_file()]


def main(argv=None) -> list[dict]:
    parser = argparse.ArgumentParser(description=first_paragraph(__doc__))
    parser.add_argument("--version", action="version", version=f"%(prog)s (mol_torchrl {mol_torchrl.__version__})")
    parser.add_argument("--preset", choices=sorted(PRESETS))
    parser.add_argument("--methods", nargs="+", type=method_label,
                        help=f"curricula: {', '.join(METHODS)}, or MOL variants such as nsga2+magnitude")
    parser.add_argument("--scenarios", nargs="+", choices=(*SCENARIOS, "rough"),
                        help="the paper's four; rough: the nominal robot on terrain tiles (with --methods "
                             "terrain-uniform, terrain-levels, nsga3, ...)")
    parser.add_argument("--seeds", nargs="+", type=int)
    parser.add_argument("--trial-preset", default=None, help="the recipe preset of every trial (e.g. smoke, quick)")
    parser.add_argument("--trial-args", default=None, help="more recipe flags for every trial, quoted")
    parser.add_argument("--backend", choices=("local", "ray"), default="local")
    parser.add_argument("--address", default=None, help="Ray cluster address (default: start a local Ray)")
    parser.add_argument("--workers", type=int, default=None, help="local trials at a time (default: preset's, or 1)")
    parser.add_argument("--cpus-per-trial", type=float, default=2,
                        help="Ray: CPUs each trial reserves (default 2: MuJoCo's pool and the PPO update; 1 with "
                             "--trial-args '--threads 1')")
    parser.add_argument("--out", default=None, help="default: the preset's, or runs/compare")
    parser.add_argument("--no-section", action="store_true", help="do not write the report into benchmarks/README.md")
    parser.add_argument("--report-only", action="store_true",
                        help="run nothing: report the trials that have finished (a comparison still running)")
    args = parser.parse_args(argv)
    preset = PRESETS.get(args.preset, {})
    methods = args.methods or preset.get("methods", list(METHODS))
    scenarios = args.scenarios or preset.get("scenarios", list(SCENARIOS))
    seeds = args.seeds if args.seeds is not None else preset.get("seeds", [0])
    trial_preset = args.trial_preset if args.trial_preset is not None else preset.get("trial_preset")
    trial_args = args.trial_args if args.trial_args is not None else preset.get("trial_args", "")
    variants = preset.get("variants", {"": ""})
    workers = args.workers if args.workers is not None else preset.get("workers", 1)
    if workers < 1:
        parser.error(f"--workers {workers}: expected >= 1.")
    if not args.cpus_per_trial > 0:
        parser.error(f"--cpus-per-trial {args.cpus_per_trial}: expected > 0.")

    out = Path(args.out or preset.get("out", "runs/compare"))
    out = out if out.is_absolute() or args.out else ROOT / out
    jobs = []

    def add(method: str, scenario: str, seed: int, variant: str = "", variant_args: str = "") -> None:
        label = method if not variant else f"{method}:{variant}"
        name = f"{method}-{scenario}-seed{seed}" + (f"-{variant}" if variant else "")
        trial = out / "trials" / name
        trial.parent.mkdir(parents=True, exist_ok=True)
        command = trial_command(trial, method, scenario, seed, trial_preset, f"{trial_args} {variant_args}")
        jobs.append(({"method": label, "scenario": scenario, "seed": seed}, str(trial), command))

    if "cells" in preset:  # a declared design: stage by stage, seed index by seed index across the cells
        for stage in preset["cells"]:
            cells = [(m, sc, list(seed_list)) for m, scs, seed_list in stage for sc in scs
                     if (args.methods is None or m in args.methods)
                     and (args.scenarios is None or sc in args.scenarios)]
            for index in range(max((len(seed_list) for _, _, seed_list in cells), default=0)):
                for method, scenario, seed_list in cells:
                    if index < len(seed_list) and (args.seeds is None or seed_list[index] in args.seeds):
                        add(method, scenario, seed_list[index])
    first = [sc for sc in preset.get("first", []) if sc in scenarios]
    stages = [first, [sc for sc in scenarios if sc not in first]] if first else [scenarios]
    for stage in stages if "cells" not in preset else []:  # the preset's first scenarios for every seed, then the rest
        for variant, variant_args in variants.items():  # seed-major: a run cut short still covers every method
            for seed in seeds:
                for scenario in stage:
                    for method in methods:
                        add(method, scenario, seed, variant, variant_args)
    title = f"Comparison {args.preset or ''}".strip()
    if args.report_only:
        trials = finished_trials(jobs)
        if len(trials) < len(jobs):
            title += f" (partial: {len(trials)} of {len(jobs)} trials finished)"
        if not trials:
            parser.error(f"--report-only: none of the {len(jobs)} trials under {out} has finished.")
    else:
        print(f"{len(jobs)} trials on the {args.backend} backend -> {out}", flush=True)
        trials = run_all(jobs, args.backend, args.address, workers, args.cpus_per_trial)
        (out / "trials.json").write_text(json.dumps(trials, indent=1))
    text = report(trials, title)
    (out / "report.md").write_text(text)
    if "design" in preset and not preset.get("frozen"):
        print(f"--preset {args.preset}: its protocol names no frozen commit yet: no declared report.", flush=True)
    if preset.get("frozen"):  # a declared comparison: its cells, provenance and tests (its protocol): the section
        methods = preset.get("declared_methods")  # None: every method of the first stage is declared
        first = declared(preset["cells"][0])
        cells = {cell: seeds for cell, seeds in first.items() if methods is None or cell[0] in methods}
        # trials that failed three times, listed by hand with why (the protocols' "reported as missing")
        text = family_report(trials, cells, preset["frozen"], design=DESIGNS[preset["design"]],
                             failed=failed_trials(out / "missing.json", cells),
                             exploratory={cell: seeds for cell, seeds in first.items() if cell not in cells})
        (out / f"{preset['design']}.md").write_text(text)
        print(f"the declared comparison's report: {out / (preset['design'] + '.md')}")
    figures(trials, out / "figures")
    print(text)
    if preset.get("section") and not args.no_section:
        write_report_section(preset["section"], out, text, argv if argv is not None else sys.argv[1:])
    return trials


def write_report_section(section: str, out: Path, text: str, argv: list[str]) -> None:
    """The report, with its main figures, as a section of benchmarks/README.md."""
    benchmarks = ROOT / "benchmarks"
    pictures = ""
    if out.is_relative_to(benchmarks):
        for name in ("eval_curves", "grid_mean_distance", "grid_falls", "grid_vs_coverage", "grid_by_speed",
                     "performance_profiles"):
            if (out / "figures" / f"{name}.png").exists():
                pictures += f"\n\n![{name}]({out.relative_to(benchmarks)}/figures/{name}.png)"
    title, rest = text.split("\n", 1)
    partial = title[title.index("(partial"):] if "(partial" in title else ""  # say so, in the section too
    body = f"Written by recipes/compare.py from the trials' metrics.json{' ' + partial if partial else ''}.\n\n" + rest
    body += pictures
    write_section(ROOT / "benchmarks" / "README.md", section, body,
                  command="python recipes/compare.py " + " ".join(argv))


if __name__ == "__main__":
    main()

"""Re-evaluate trained runs on the 125 grid under several reset-noise seeds.

A run's ``metrics.json`` holds one evaluation (one 400-step episode per grid command, from one
seed's noisy starts). This replays each run's final policy under other seeds, to tell the
evaluation's own noise from the spread between training seeds, and splits the distance into
episodes that stayed up and episodes that fell (a fall scores about the command's norm).
``--perturb-as RUN`` evaluates every run under RUN's training perturbations instead (friction and
mass randomisation, pushes, observation noise: the robustness options in its config.json), to
see what training with them buys against the same perturbations; ``--only obs_noise ...`` keeps
some of them, to tell which one a difference comes from.

    python benchmarks/grid_reevaluation.py runs/learning-v2/nsga2-nominal-seed0 runs/learning-v2/random-nominal-seed0
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import torch
from report import write_section  # this folder's: the script's own folder is first on sys.path
from torchrl.checkpoint import Checkpoint, CheckpointRotation
from tqdm import tqdm

from mol_torchrl.cli import first_paragraph
from mol_torchrl.envs import OBSERVATION_DIM
from mol_torchrl.metrics import command_grid, evaluate
from mol_torchrl.ppo import make_actor_critic
from mol_torchrl.run import Config, RunDir, make_env
from mol_torchrl.task import CommandSpace

ROOT = Path(__file__).resolve().parents[1]


ROBUSTNESS = ("friction", "added_mass", "push_every", "push_velocity", "obs_noise")  # the recipe's Config fields


def load_policy(run: Path):
    cfg = RunDir(run).config(resume=False)
    env = make_env(cfg, 125, seed=0)
    actor, _, _ = make_actor_critic(env.action_spec, OBSERVATION_DIM, std=cfg.ppo.std, init_std=cfg.ppo.init_std)
    Checkpoint(policy=actor).load(CheckpointRotation(run / "checkpoints", keep_last=2).latest(), components=["policy"])
    return cfg, actor


def main(argv: list[str] | None = None) -> str:
    parser = argparse.ArgumentParser(description=first_paragraph(__doc__))
    parser.add_argument("runs", nargs="+", type=Path, help="run directories of recipes/ppo_mol.py")
    parser.add_argument("--seeds", nargs="+", type=int, default=[20_000, 20_001, 20_002, 20_003],
                        help="reset-noise seeds of the evaluation envs (the recipe's own is 10 000 + its seed)")
    parser.add_argument("--perturb-as", type=Path, default=None,
                        help="a run directory whose robustness options every evaluation env gets")
    parser.add_argument("--only", nargs="+", choices=ROBUSTNESS, default=None,
                        help="with --perturb-as: only these of its options (push_every goes with push_velocity)")
    parser.add_argument("--section", default="grid_reevaluation", help="the benchmarks/README.md section to write")
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args(argv)
    for run in [*args.runs, *([args.perturb_as] if args.perturb_as else [])]:
        if not (run / "config.json").exists():
            parser.error(f"{str(run)!r}: not a run directory (no config.json)")
    if args.only and args.perturb_as is None:
        parser.error("--only picks among --perturb-as's options: give --perturb-as RUN too.")
    perturbation = {}
    if args.perturb_as is not None:
        perturbed = RunDir(args.perturb_as).config(resume=False)
        if not perturbed.env.robustness().enabled:
            parser.error(f"--perturb-as {str(args.perturb_as)!r}: that run has no robustness option on.")
        only, pushes = set(args.only or ROBUSTNESS), {"push_every", "push_velocity"}
        only |= pushes if only & pushes else set()  # a push needs both its interval and its size
        chosen, off = perturbed.flags(), Config().flags()
        perturbation = {k: (chosen if k in only else off)[k] for k in ROBUSTNESS}
        if not perturbed.with_flags(**perturbation).env.robustness().enabled:
            parser.error(f"--only {' '.join(args.only)}: none of these is on in {str(args.perturb_as)!r}.")
        for run in args.runs:
            backend = RunDir(run).config().env.backend
            if backend != "cpu":
                parser.error(f"{str(run)!r}: trained on the {backend!r} backend; --perturb-as evaluates on the "
                             "cpu backend's robustness options, so its runs must be cpu runs.")

    grid = command_grid(CommandSpace())
    rows = ["| run | recipe's evaluation | re-evaluations (one per seed) | mean +- std | falls (of 125) "
            "| distance of episodes that stayed up / fell |", "|---|---|---|---|---|---|"]
    for run in tqdm(args.runs, desc="runs"):
        cfg, actor = load_policy(run)
        cfg = cfg.with_flags(**perturbation)
        results = [evaluate(actor, make_env(cfg, 125, seed=seed, robust=bool(perturbation)), grid)
                   for seed in args.seeds]
        distance = torch.stack([r["distance"].flatten() for r in results])  # [seeds, 125]
        fell = torch.stack([r["fell"].flatten() for r in results])
        means = distance.mean(1)
        recorded = json.loads((run / "metrics.json").read_text())["grid_mean_distance"]
        rows.append(
            f"| {run.parent.name}/{run.name} | {recorded:.3f} | {' / '.join(f'{m:.3f}' for m in means.tolist())} "
            f"| {means.mean():.3f} +- {means.std():.3f} | {' / '.join(str(int(f)) for f in fell.sum(1).tolist())} "
            f"| {distance[~fell].mean():.3f} / {distance[fell].mean() if fell.any() else float('nan'):.3f} |"
        )
    options = ", ".join(f"{k} {v}" for k, v in perturbation.items() if v)  # the options that are on
    conditions = f", under the robustness options of {args.perturb_as.name} ({options})" if perturbation else ""
    text = (f"Each run's final policy, deterministic, one episode per grid command{conditions}, reset-noise seeds "
            f"{', '.join(map(str, args.seeds))}.\n\n" + "\n".join(rows))
    print(text)
    if not args.no_write:
        write_section(args.section, text)
    return text


if __name__ == "__main__":
    main()

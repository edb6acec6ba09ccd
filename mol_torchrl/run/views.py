"""What a run shows: its curves, population and gaits in the Rerun viewer each rollout, and its
PNGs at the end; the curriculum's own drawings come from its ``artifacts()``."""

from __future__ import annotations

from mol_torchrl.collectors import Rollout
from mol_torchrl.curriculum import front_order
from mol_torchrl.run.build import Run
from mol_torchrl.run.records import FinalMetrics

_GROUPS = {"reward/": "reward", "loss_": "loss", "curriculum/": "curriculum", "eval/": "eval"}


def log_to_viewer(run: Run, rollout: Rollout, row: dict, simulations: int, step: int) -> None:
    """Curves every rollout; the population, its fitness, the curriculum's artifacts and the
    tracked gaits every generation."""
    stream, env, curriculum = run.stream, run.env, run.curriculum
    if not stream.enabled:
        return
    scalars = {}
    for key, value in row.items():
        group = next((g for prefix, g in _GROUPS.items() if key.startswith(prefix)), "metrics")
        scalars[f"{group}/{key.split('/')[-1]}"] = value
    scalars["reward/mean_reward"] = row["mean_reward"]
    stream.log_scalars(simulations, scalars)
    tracker = env.transform[-1]
    qpos = tracker.take()
    if rollout.fitness is not None:
        artifacts = curriculum.artifacts()
        stream.log_generation(rollout.generation, curriculum.population(), rollout.fitness,
                              adr_range=artifacts.get("bounds"), simulations=simulations)
        if "variant" in artifacts:
            variant = artifacts["variant"]
            stream.log_variant(variant.name, rollout.fitness, variant.values, simulations=simulations)
        ids = tracker.env_ids
        batch = rollout.batch
        stream.log_gait(step - qpos.shape[1], qpos, batch["command"][ids, 0].cpu().numpy(),
                        batch["next", "velocity"][ids].cpu().numpy(), batch["next", "joint_pos"][ids].cpu().numpy(),
                        env_ids=ids, foot_geoms=env.base_env.quadruped.foot_geom_ids, simulations=simulations)


def write_figures(run: Run, metrics: FinalMetrics) -> None:
    """The run's PNGs beside its metrics.json: the reward and evaluation curves, the final
    population, and what the curriculum's artifacts hold (a variant's values, the immigrants)."""
    # matplotlib only here, at the end of a run: importing it costs about a second of a process's start
    from mol_torchrl.plots import plot_eval_curve, plot_immigrants, plot_population, plot_reward_curve, plot_variant

    cfg, out, population = run.cfg, run.out, run.curriculum.population()
    title = f"{cfg.curriculum.method} / {cfg.env.scenario}"
    plot_reward_curve(metrics.mean_reward_curve, run.population_size, out / "reward_curve.png", title=title)
    plot_eval_curve(metrics.eval_curve, metrics.standing_still_distance, out / "eval_curve.png", title=title)
    # rank, and crowding within a front (with four objectives most of a population is rank 0)
    ranks = front_order(population["objectives"]) if "objectives" in population.keys() else population.get("rank", None)
    plot_population(population["command"], ranks, out / "population.png", title=f"{cfg.curriculum.method} population")
    artifacts = run.curriculum.artifacts()
    if "variant" in artifacts:  # what the variant's fitness saw, last generation
        variant = artifacts["variant"]
        plot_variant(variant.commands, variant.values, variant.name, out / "variant.png",
                     title=f"{cfg.curriculum.method}: the last generation's {variant.name}")
    if "immigrants" in artifacts:
        immigrants = artifacts["immigrants"]
        plot_immigrants(immigrants.commands, immigrants.mask, out / "immigrants.png",
                        title=f"{cfg.curriculum.method}\nthe last generation: bred and immigrants")

"""Train a command-following quadruped with PPO and a Multi-Objective Learning curriculum.

    python recipes/ppo_mol.py                                  # the paper's method and settings*
    python recipes/ppo_mol.py --preset quick --curriculum random --scenario limited
    python recipes/ppo_mol.py --preset smoke --out runs/smoke  # about a minute
    python recipes/ppo_mol.py --out runs/x --resume            # continue a killed run (its own config)
    python recipes/ppo_mol.py --out runs/x --resume --total-simulations 60000   # and extend it

*All the paper's settings (45 000 simulations of 400 steps, lr 3e-4 then 1e-4 from 30 000
simulations, gamma 0.99, clip 0.2, R = 6 rollouts and U = 2 updates per generation, 50 commands)
except three measured not to learn here: a 0.02 s control period and a learned exploration std
(a probe on a comparable robot), and the RL reward's tracking part, the exponential kernel of
legged_gym instead of eq. (1)'s angle and magnitude terms (benchmarks/README.md, "learning"; the
fitness of the curriculum stays eq. (1)'s). ``--preset paper`` restores all three.

One generation: the curriculum asks n commands; each of the n envs holds one for R rollouts of a
whole simulation; PPO updates U times after each rollout; the last rollout's per-command results
become fitness (Algorithm 1) for the curriculum.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import math
import os
import sys
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import torch
from torchrl.checkpoint import Checkpoint, CheckpointRotation, GlobalRNGState
from torchrl.envs import TransformedEnv
from torchrl.record.loggers import Logger, get_logger
from tqdm import tqdm

from mol_torchrl.cli import ConfigCLI, Refusal, refuse
from mol_torchrl.collectors import CurriculumCollector, Rollout
from mol_torchrl.curriculum import CURRICULA, VARIANTS, Curriculum, Schedule, front_order, parse_curriculum
from mol_torchrl.curriculum.variants import ADR_VARIANTS, variant_options
from mol_torchrl.diagnostics import generation_diagnostics
from mol_torchrl.envs import (
    BACKENDS,
    OBSERVATION_DIM,
    ROBOTS,
    SCENARIOS,
    FastResetEnv,
    QuadrupedConfig,
    QuadrupedEnv,
    Robustness,
)
from mol_torchrl.metrics import command_grid, evaluate, mean_distance, quadrant_density
from mol_torchrl.plots import plot_eval_curve, plot_immigrants, plot_population, plot_reward_curve, plot_variant
from mol_torchrl.ppo import PPOUpdate, collection_policy, make_actor_critic, make_advantage, make_loss
from mol_torchrl.provenance import provenance
from mol_torchrl.task import REWARD_TERMS, CommandSpace, TrackingRewardConfig, VelocityCommand, batch_reward_terms
from mol_torchrl.viz import RerunStream, TrackedStates, parse_mode


@dataclass
class Config:
    """Every setting of a run; ``python recipes/ppo_mol.py --help`` lists them as flags."""

    curriculum: str = "nsga2"  # nsga2 | moead | adr | random; MOL variants: nsga2+magnitude, ...; adr+episodes
    scenario: str = "nominal"  # nominal | limited | back | run
    robot: str = "quadruped"  # quadruped | go2 (Menagerie's Unitree Go2) | the path of a 12-DoF MJCF
    seed: int = 0
    num_envs: int = 50  # the population size: one command per env (MOEA/D: its nearest weight count)
    total_simulations: int = 45_000  # simulations of episode_steps steps, all envs together
    rollouts_per_generation: int = 6  # R
    updates_per_rollout: int = 2  # U: PPO epochs over each rollout
    minibatches: int = 64  # per update (the paper does not say): 312 samples each; 16 and 4 learned slower
    episode_steps: int = 400
    control_period: float = 0.02  # the paper: 0.1
    std: str = "learned"  # the paper: "fixed"
    init_std: float = 0.5
    lr: float = 3e-4
    lr_late: float = 1e-4
    lr_drop_at: int = 30_000  # simulations
    gamma: float = 0.99
    lmbda: float = 0.95
    clip: float = 0.2
    advantage: str = "gae"  # gae | nstep (the paper's, n = 4): same mean over 3 seeds; GAE is TorchRL's own
    nstep: int = 4
    entropy_coeff: float = 0.0
    reward_scale: float = 1.0  # the learner's rewards are multiplied by this (values stay O(1) with e.g. 0.02)
    critic_loss: str = "smooth_l1"  # smooth_l1 | l2
    reward: str = "exp_kernel"  # exp_kernel (legged_gym's tracking kernel) | paper (eq. 1); fitness: eq. 1 always
    fall_penalty: float = 0.0  # subtracted from the RL reward on a fall (the paper: none)
    crossover: str = "0.5,0.3,0.0"  # NSGA-II / MOEA/D schedules: values at the generations of schedule_at
    mutation: str = "0.8,0.6,0.4"
    strength: str = "0.1,0.05,0.01"
    schedule_at: str = "0,50,100"
    max_grad_norm: float = 1.0
    compile: bool = True  # torch.compile the PPO minibatch step (about 30 s once; then 1.6x faster here)
    eval_every: int = 5  # generations between evaluations of the deterministic policy on the grid (0: never)
    eval_draws: int = 5  # reset-noise draws of the final evaluation (draw k seeded 10 000 + 1 000 k + seed)
    device: str = "cpu"  # where tensors live: networks, curriculum, transform (and the physics with warp)
    backend: str = "cpu"  # physics: cpu (MuJoCo's mujoco.batch) | warp (mujoco-warp on --device)
    # sim-to-real robustness (not the paper's; off by default; the training env only, evaluation stays nominal)
    friction: str = ""  # "low,high": every geom's friction scaled by U(low, high) per env at reset
    added_mass: str = ""  # "low,high": kg added to the base per env at reset (negative low: --added-mass=-1,2)
    push_every: int = 0  # control steps between horizontal velocity kicks of the base (0: none)
    push_velocity: float = 0.0  # their bound, m/s per axis
    obs_noise: float = 0.0  # observation noise level (x legged_gym's noise scales)
    threads: int = 0  # MuJoCo's threads and PPO's (0: all cores); MuJoCo's results do not depend on it, PPO's may
    logger: str = "csv"  # csv | tensorboard | wandb | mlflow (TorchRL's get_logger; WANDB_MODE=offline works offline)
    out: str = "runs/ppo_mol"
    resume: bool = False
    rerun: str = "off"
    preset: str | None = None


PRESETS = {
    "smoke": dict(num_envs=8, episode_steps=40, total_simulations=48, rollouts_per_generation=2,
                  updates_per_rollout=1, minibatches=2, lr_drop_at=32, compile=False, eval_every=1, eval_draws=1),
    "quick": dict(total_simulations=20_000, lr_drop_at=13_333),
    "paper": dict(control_period=0.1, std="fixed", init_std=0.5, advantage="nstep", reward="paper"),
}


# the loggers of TorchRL's get_logger the recipe offers, and the package each needs
LOGGERS = {"csv": "torchrl", "tensorboard": "tensorboard", "wandb": "wandb", "mlflow": "mlflow"}
# fields a resumed run may change: its budget (to extend it), the viewer, where it is
CHANGEABLE_ON_RESUME = ("total_simulations", "rerun", "resume", "out", "eval_draws")
RECORDS = ("provenance", "resumed")  # config.json's records of where the run ran (and each resume)
SCHEMA_VERSION = 2  # of metrics.json: 2 adds the evaluation draws and the provenance


def _finite(x) -> bool:
    return isinstance(x, (int, float)) and math.isfinite(x)


def _parses(parse, value) -> bool:
    try:
        parse(value)
        return True
    except ValueError:
        return False


def _device_type(device: str) -> str | None:
    try:
        return torch.device(device).type
    except (RuntimeError, ValueError):
        return None


def validate(cfg: Config) -> None:
    """Refuse a bad config before any work, naming the value and what was expected."""
    positive = lambda x: _finite(x) and x > 0  # noqa: E731
    unit = lambda x: _finite(x) and 0 < x <= 1  # noqa: E731
    checks = [
        ("curriculum", _parses(parse_curriculum, cfg.curriculum),
         f"one of {sorted(CURRICULA)}, nsga2 and moead optionally with variants +{'/+'.join(VARIANTS)}, "
         f"adr with +{'/+'.join(ADR_VARIANTS)}"),
        ("scenario", cfg.scenario in SCENARIOS, f"one of {sorted(SCENARIOS)}"),
        ("seed", cfg.seed >= 0, "a non-negative integer (numpy's generators take no negative seed)"),
        ("total_simulations", cfg.total_simulations > 0, "a positive budget"),
        ("num_envs", cfg.num_envs > 0, "a positive number"),
        ("rollouts_per_generation", cfg.rollouts_per_generation >= 1, ">= 1"),
        ("updates_per_rollout", cfg.updates_per_rollout >= 1, ">= 1"),
        ("minibatches", 1 <= cfg.minibatches <= cfg.num_envs * cfg.episode_steps,
         f"between 1 and the samples of a rollout ({cfg.num_envs * cfg.episode_steps})"),
        ("episode_steps", cfg.episode_steps >= 2, ">= 2"),
        ("control_period", _parses(lambda p: QuadrupedConfig(control_period=p), cfg.control_period),
         f"a positive multiple of the physics timestep ({QuadrupedConfig.timestep} s)"),
        ("std", cfg.std in ("learned", "fixed"), "'learned' or 'fixed'"),
        ("init_std", positive(cfg.init_std), "a finite number > 0"),
        ("lr", positive(cfg.lr), "a finite number > 0"),
        ("lr_late", positive(cfg.lr_late), "a finite number > 0"),
        ("lr_drop_at", cfg.lr_drop_at >= 0, ">= 0 (simulations)"),
        ("gamma", unit(cfg.gamma), "a discount in (0, 1]"),
        ("lmbda", unit(cfg.lmbda), "a GAE lambda in (0, 1]"),
        ("clip", positive(cfg.clip), "a finite number > 0"),
        ("advantage", cfg.advantage in ("gae", "nstep"), "'gae' or 'nstep'"),
        ("nstep", cfg.nstep >= 1, ">= 1"),
        ("entropy_coeff", _finite(cfg.entropy_coeff) and cfg.entropy_coeff >= 0, "a finite number >= 0"),
        ("reward_scale", positive(cfg.reward_scale), "a finite number > 0"),
        ("critic_loss", cfg.critic_loss in ("smooth_l1", "l2"), "'smooth_l1' or 'l2'"),
        ("reward", cfg.reward in ("paper", "exp_kernel"), "'paper' or 'exp_kernel'"),
        ("fall_penalty", _finite(cfg.fall_penalty) and cfg.fall_penalty >= 0, "a finite number >= 0"),
        ("max_grad_norm", positive(cfg.max_grad_norm), "a finite number > 0"),
        ("eval_every", cfg.eval_every >= 0, ">= 0 (0: no evaluation during training)"),
        ("eval_draws", cfg.eval_draws >= 1, ">= 1 (reset-noise draws of the final evaluation)"),
        ("threads", cfg.threads >= 0, ">= 0 (0: all cores)"),
        ("backend", cfg.backend in BACKENDS, f"one of {list(BACKENDS)}"),
        ("robot", cfg.robot in ROBOTS or Path(cfg.robot).is_file(), f"one of {sorted(ROBOTS)} or an MJCF file"),
        ("device", _device_type(cfg.device) in ("cpu", "cuda"), "cpu or cuda[:N]"),
        ("device", cfg.backend == "warp" or _device_type(cfg.device) != "cuda" or torch.cuda.is_available(),
         "a device torch sees (no CUDA device here)"),
        ("rerun", _parses(parse_mode, cfg.rerun), "off, spawn, serve or save:PATH"),
        ("logger", cfg.logger in LOGGERS, f"one of {list(LOGGERS)}"),
        ("logger", cfg.logger not in LOGGERS or importlib.util.find_spec(LOGGERS[cfg.logger]) is not None,
         f"a logger whose package is installed (pip install {LOGGERS.get(cfg.logger)}, or the loggers extra)"),
        ("out", not Path(cfg.out).is_file(), "a directory, not a file"),
    ]
    for name, ok, expected in checks:
        if not ok:
            raise Refusal(f"--{name.replace('_', '-')} {getattr(cfg, name)!r}: expected {expected}.")
    try:
        schedules(cfg)
    except ValueError as err:
        raise Refusal(str(err)) from None
    robust = robustness(cfg)
    if robust.enabled and cfg.backend != "cpu":
        raise Refusal(f"--backend {cfg.backend!r}: the robustness options need the cpu backend.")


def schedules(cfg: Config) -> dict[str, Schedule]:
    """The evolutionary curricula's operator schedules from the config (each value a probability,
    or a strength >= 0, at each generation of ``schedule_at``)."""
    def numbers(name: str) -> list[float]:
        text = getattr(cfg, name)
        try:
            values = [float(v) for v in text.split(",")]
        except ValueError:
            raise ValueError(f"--{name.replace('_', '-')} {text!r}: expected comma-separated numbers.") from None
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"--{name.replace('_', '-')} {text!r}: expected finite numbers.")
        return values

    at = numbers("schedule_at")
    if any(g != int(g) for g in at):
        raise ValueError(f"--schedule-at {cfg.schedule_at!r}: expected whole generations.")
    out = {}
    for name, high in (("crossover", 1.0), ("mutation", 1.0), ("strength", math.inf)):
        values = numbers(name)
        if len(values) != len(at):
            raise ValueError(f"--{name} {getattr(cfg, name)!r}: expected one value per --schedule-at ({len(at)}).")
        if not all(0 <= v <= high for v in values):
            raise ValueError(f"--{name} {getattr(cfg, name)!r}: expected values in [0, {high:g}].")
        try:
            out[name] = Schedule(values, at=[int(g) for g in at])
        except ValueError as err:
            raise ValueError(f"--schedule-at {cfg.schedule_at!r}: {err}") from None
    return out


CLI = ConfigCLI(Config, presets=PRESETS, validate=validate, changeable_on_resume=CHANGEABLE_ON_RESUME,
                records=RECORDS, prog="ppo_mol.py", description=__doc__.split("\n")[0])


def parse_config(argv: list[str] | None = None) -> Config:
    """The config from the command line: defaults, then the preset, then explicit flags; with
    ``--resume``, the run's own config.json (see mol_torchrl.cli)."""
    return CLI.parse(argv)


class EnvRNG:
    """Checkpoint adapter for the env's reset-noise generator."""

    def __init__(self, env: QuadrupedEnv):
        self.env = env

    def state_dict(self) -> dict:
        return {"state": json.dumps(self.env.rng_state())}

    def load_state_dict(self, state: dict) -> None:
        self.env.set_rng_state(json.loads(state["state"]))


@dataclass
class Progress:
    """The loop's own state: rollouts done, the per-rollout history and the evaluation curve."""

    rollouts: int = 0
    history: list = dataclasses.field(default_factory=list)
    evals: list = dataclasses.field(default_factory=list)

    def state_dict(self) -> dict:
        return {"rollouts": self.rollouts, "history": json.dumps(self.history), "evals": json.dumps(self.evals)}

    def load_state_dict(self, state: dict) -> None:
        self.rollouts, self.history = int(state["rollouts"]), json.loads(state["history"])
        self.evals = json.loads(state.get("evals", "[]"))


def make_logger(cfg: Config, out: Path) -> Logger:
    """TorchRL's logger of ``cfg.logger`` writing under ``out/logs`` (CSV: ``logs/scalars/*.csv``)."""
    options = {"wandb_kwargs": {"project": "mol_torchrl", "dir": str(out), "config": dataclasses.asdict(cfg)}}
    return get_logger(cfg.logger, logger_name=str(out), experiment_name="logs", **options)


def robustness(cfg: Config) -> Robustness:
    """The sim-to-real options of the config (refused, one line, if malformed)."""
    def pair(name):
        text = getattr(cfg, name)
        try:
            return tuple(float(v) for v in text.split(",")) if text else None
        except ValueError:
            raise Refusal(f"--{name.replace('_', '-')} {text!r}: expected 'low,high' (two numbers).") from None

    try:
        return Robustness(friction=pair("friction"), added_mass=pair("added_mass"), push_every=cfg.push_every,
                          push_velocity=cfg.push_velocity, observation_noise=cfg.obs_noise)
    except (TypeError, ValueError) as err:
        raise Refusal(f"robustness options: {err}") from None


def make_env(cfg: Config, num_envs: int, seed: int, tracked: tuple[int, ...] = (), robust: bool = False
             ) -> TransformedEnv:
    """The env and its task; ``robust``: with the config's robustness options (the training env)."""
    base = QuadrupedEnv(num_envs, cfg.scenario, seed=seed, control_period=cfg.control_period,
                        episode_steps=cfg.episode_steps, device=cfg.device, backend=cfg.backend,
                        robot=cfg.robot, robustness=robustness(cfg) if robust else None, nthread=cfg.threads or None)
    reward = TrackingRewardConfig(kind=cfg.reward, fall_penalty=cfg.fall_penalty, nominal_height=base.nominal_height)
    env = FastResetEnv(base, VelocityCommand(space=CommandSpace(), reward=reward))  # TorchRL's partial reset, faster
    if tracked:
        env.append_transform(TrackedStates(tracked))  # gait traces for the viewer
    return env


def make_curriculum(cfg: Config, space: CommandSpace) -> Curriculum:
    """The curriculum named by ``--curriculum``: the paper's (nsga2, moead, adr, random) or a MOL
    variant of one of them (``nsga2+magnitude``: see mol_torchrl.curriculum.variants)."""
    name, variants = parse_curriculum(cfg.curriculum)
    options = schedules(cfg) if name in ("nsga2", "moead") else {}
    options.update(variant_options(variants, space, name))
    return CURRICULA[name](space, cfg.num_envs, seed=cfg.seed, device=cfg.device, **options)


@dataclass
class Run:
    """Everything a training run is made of, built by :func:`build`."""

    cfg: Config
    out: Path
    space: CommandSpace
    curriculum: Curriculum
    env: TransformedEnv
    eval_env: TransformedEnv
    actor: torch.nn.Module
    policy: torch.nn.Module  # the actor's collection path (same parameters)
    norm: torch.nn.Module
    update: PPOUpdate
    optim: torch.optim.Optimizer
    collector: CurriculumCollector
    checkpoint: Checkpoint
    rotation: CheckpointRotation
    logger: Logger
    stream: RerunStream
    progress: Progress
    rollouts_total: int


def build(cfg: Config) -> Run:
    """Curriculum, env, policy, loss, collector, checkpointing and loggers of a run."""
    torch.manual_seed(cfg.seed)
    torch.set_num_threads(1)  # MuJoCo's pool owns the cores; the networks are small
    out = Path(cfg.out)
    space = CommandSpace()
    curriculum = make_curriculum(cfg, space)
    n = curriculum.population_size  # MOEA/D: the Das-Dennis weight count nearest num_envs
    streaming = cfg.rerun != "off"
    env = make_env(cfg, n, seed=cfg.seed, tracked=(0, 1) if streaming else (), robust=True)
    stream = RerunStream(cfg.rerun, space=space, model=env.base_env.quadruped.mj)
    actor, critic, norm = make_actor_critic(env.action_spec, OBSERVATION_DIM, std=cfg.std, init_std=cfg.init_std,
                                            device=cfg.device)
    policy = collection_policy(actor)
    advantage = make_advantage(cfg.advantage, critic, gamma=cfg.gamma, lmbda=cfg.lmbda, n=cfg.nstep)
    loss_module = make_loss(actor, critic, clip=cfg.clip, entropy_coeff=cfg.entropy_coeff, critic_loss=cfg.critic_loss)
    # fused: one kernel for the 13 parameters instead of a loop over them (1.07 -> 0.25 ms a step here)
    optim = torch.optim.Adam(loss_module.parameters(), lr=cfg.lr, fused=torch.device(cfg.device).type == "cpu")
    rollouts_total = math.ceil(cfg.total_simulations / n)
    progress = Progress()
    logger = make_logger(cfg, out)
    collector = CurriculumCollector(env, policy, curriculum, rollouts_per_generation=cfg.rollouts_per_generation,
                                    total_rollouts=rollouts_total)
    # the evaluation env: its own reset noise; the deterministic policy draws nothing, so
    # evaluating during training leaves the training run exactly as it is without
    eval_env = make_env(cfg, len(command_grid(space)), seed=20_000 + cfg.seed)
    checkpoint = Checkpoint(policy=actor, critic=critic, optim=optim, curriculum=curriculum,
                            collector=collector.collector, env_rng=EnvRNG(env.base_env), rng=GlobalRNGState(),
                            eval_rng=EnvRNG(eval_env.base_env), progress=progress,
                            **({"logger": logger} if cfg.logger == "csv" else {}))  # csv: its counters
    update = PPOUpdate(loss_module, advantage, optim, epochs=cfg.updates_per_rollout, minibatches=cfg.minibatches,
                       max_grad_norm=cfg.max_grad_norm, compile=cfg.compile,
                       threads=cfg.threads or os.cpu_count())  # PPO takes the cores MuJoCo's pool leaves idle
    return Run(cfg, out, space, curriculum, env, eval_env, actor, policy, norm, update, optim, collector, checkpoint,
               CheckpointRotation(out / "checkpoints", keep_last=2), logger, stream, progress, rollouts_total)


def rollout_row(run: Run, rollout: Rollout, simulations: int, mean_reward: float, losses: dict) -> dict:
    """The per-rollout log row: reward and its terms, falls, std, losses; at the end of a
    generation, the population's distance and density and the curriculum's diagnostics."""
    batch, nxt = rollout.batch, rollout.batch["next"]
    terms = batch_reward_terms(batch, run.collector.task.reward_config)
    row = {
        "rollout": run.progress.rollouts, "generation": rollout.generation, "simulations": simulations,
        "mean_reward": mean_reward,
        "falls": int(nxt["terminated"].sum()),
        "std": float(batch["scale"].mean()),
        **{f"reward/{k}": float(terms[k].mean()) for k in REWARD_TERMS},
        **losses,
    }
    if rollout.fitness is not None:
        fit = rollout.fitness
        row["population_distance"] = float(mean_distance(fit["command"], fit["velocity"]))
        population = run.curriculum.population()  # Random's and ADR's: a survival over their whole archive
        row["population_density"] = float(quadrant_density(population["command"], run.space))
        diagnostics = generation_diagnostics(batch, population, command_grid(run.space),
                                             told_generation=rollout.generation)
        row.update({f"curriculum/{k}": v for k, v in {**diagnostics, **run.curriculum.diagnostics()}.items()})
    return row


def evaluation_due(cfg: Config, rollout: Rollout, finished: bool) -> bool:
    """After every ``eval_every``-th generation, and at the end."""
    every = cfg.eval_every
    return bool(every) and (finished or rollout.last_of_generation and (rollout.generation + 1) % every == 0)


def evaluate_grid(run: Run, simulations: int, generation: int) -> dict:
    """The deterministic policy on the 125-grid: mean distance and falls (a point of the curve)."""
    grid = evaluate(run.policy, run.eval_env, command_grid(run.space))
    return {"simulations": simulations, "generation": generation,
            "grid_distance": float(grid["distance"].mean()), "grid_falls": int(grid["fell"].sum())}


def log_to_viewer(stream, env, curriculum, rollout, row, simulations, step) -> None:
    """Curves every rollout; the population, its fitness and the tracked gaits every generation."""
    if not stream.enabled:
        return
    groups = {"reward/": "reward", "loss_": "loss", "curriculum/": "curriculum", "eval/": "eval"}
    scalars = {}
    for key, value in row.items():
        group = next((g for prefix, g in groups.items() if key.startswith(prefix)), "metrics")
        scalars[f"{group}/{key.split('/')[-1]}"] = value
    scalars["reward/mean_reward"] = row["mean_reward"]
    stream.log_scalars(simulations, scalars)
    tracker = env.transform[-1]
    qpos = tracker.take()
    if rollout.fitness is not None:
        adr = (curriculum.low, curriculum.high) if hasattr(curriculum, "low") else None
        stream.log_generation(rollout.generation, curriculum.population(), rollout.fitness, adr_range=adr,
                              simulations=simulations)
        variant = getattr(curriculum, "fitness", None)
        if variant is not None and variant.last is not None:
            stream.log_variant(variant.name, rollout.fitness, variant.last, simulations=simulations)
        ids = tracker.env_ids
        batch = rollout.batch
        stream.log_gait(step - qpos.shape[1], qpos, batch["command"][ids, 0].cpu().numpy(),
                        batch["next", "velocity"][ids].cpu().numpy(), batch["next", "joint_pos"][ids].cpu().numpy(),
                        env_ids=ids, foot_geoms=env.base_env.quadruped.foot_geom_ids, simulations=simulations)


def eval_draw_seed(seed: int, draw: int) -> int:
    """The reset-noise seed of evaluation draw ``draw`` of run seed ``seed``: draw 0 is the one every
    earlier run of the recipe used (10 000 + seed); no two (seed < 1 000, draw) pairs share one,
    nor any with the evaluation curve's env (20 000 + seed) for draws below 10."""
    return 10_000 + 1_000 * draw + seed


def final_metrics(run: Run, timer: Timer) -> dict:
    """The final policy on the grid and on the final population, on ``eval_draws`` reset-noise
    draws (a fresh eval env each; draw 0 gives the single-draw figures earlier runs reported),
    written with the curves and the run's provenance to metrics.json, and the PNGs."""
    cfg, out, space = run.cfg, run.out, run.space
    population = run.curriculum.population()
    draws, eval_physics = [], []
    for draw in range(cfg.eval_draws):
        eval_env = make_env(cfg, len(command_grid(space)), seed=eval_draw_seed(cfg.seed, draw))
        grid_k = evaluate(run.policy, eval_env, command_grid(space))
        draws.append((grid_k, evaluate(run.policy, eval_env, population["command"])))
        eval_physics.append(eval_env.base_env.physics_seconds)
    grid, pop_eval = draws[0]
    history = run.progress.history
    rewards = [row["mean_reward"] for row in history]
    grid_draws = [float(g["distance"].mean()) for g, _ in draws]
    population_draws = [float(p["distance"].mean()) for _, p in draws]
    metrics = {
        "schema_version": SCHEMA_VERSION,
        # the primary figure of a comparison: the mean over the draws (each draw's kept below)
        "grid_mean_distance_over_draws": sum(grid_draws) / len(grid_draws),
        "population_mean_distance_over_draws": sum(population_draws) / len(population_draws),
        "grid_mean_distance_draws": grid_draws,
        "population_mean_distance_draws": population_draws,
        "grid_falls_draws": [int(g["fell"].sum()) for g, _ in draws],
        "eval_draw_seeds": [eval_draw_seed(cfg.seed, k) for k in range(cfg.eval_draws)],
        "grid_mean_distance": float(grid["distance"].mean()),
        "standing_still_distance": float(command_grid(space).norm(dim=-1).mean()),
        "population_mean_distance": float(pop_eval["distance"].mean()),
        "quadrant_density": float(quadrant_density(population["command"], space)),
        "grid_falls": int(grid["fell"].sum()),
        # per command of the grid (command_grid order) and of the final population: where the error is
        "grid_distance_per_command": [round(float(d), 4) for d in grid["distance"]],
        "grid_fell_per_command": [bool(f) for f in grid["fell"]],
        "population_commands": [[round(float(v), 4) for v in c] for c in population["command"]],
        "mean_reward_curve": rewards,
        "eval_curve": run.progress.evals,
        "curriculum_curve": [{k: v for k, v in row.items() if k.startswith("curriculum/") or k == "simulations"}
                             for row in history if "population_distance" in row],
        "simulations": run.progress.rollouts * run.curriculum.population_size,
        "wall_time_s": time.perf_counter() - timer.start,
        "time_share": timer.shares(),
        # seconds inside MuJoCo's step (this process's; the training env and the evaluation envs'):
        # what of the wall time is physics
        "physics_s": {"training": run.env.base_env.physics_seconds,
                      "evaluation": run.eval_env.base_env.physics_seconds + sum(eval_physics)},
        "unstable_resets": run.env.base_env.unstable_total,
        "peak_rss_mb": peak_rss_mb(),  # this process's (a resumed run: since its resume)
        "provenance": provenance(),  # the process that finished the run
        "provenance_start": run_records(out).get("provenance"),  # the one that started it (config.json)
        "provenance_resumed": run_records(out).get("resumed", []),
    }
    write_atomically(out / "metrics.json", json.dumps(metrics, indent=2))  # its presence means "finished"
    title = f"{cfg.curriculum} / {cfg.scenario}"
    plot_reward_curve(rewards, run.curriculum.population_size, out / "reward_curve.png", title=title)
    plot_eval_curve(run.progress.evals, metrics["standing_still_distance"], out / "eval_curve.png", title=title)
    # rank, and crowding within a front (with four objectives most of a population is rank 0)
    ranks = front_order(population["objectives"]) if "objectives" in population.keys() else population.get("rank", None)
    plot_population(population["command"], ranks, out / "population.png", title=f"{cfg.curriculum} population")
    variant = getattr(run.curriculum, "fitness", None)
    if variant is not None and variant.last is not None:  # what the variant's fitness saw, last generation
        plot_variant(variant.last_commands, variant.last, variant.name, out / "variant.png",
                     title=f"{cfg.curriculum}: the last generation's {variant.name}")
    told = run.curriculum.last_told
    if told is not None and "immigrant" in told.keys() and bool(told["immigrant"].any()):  # an immigrants variant
        plot_immigrants(told["command"], told["immigrant"], out / "immigrants.png",
                        title=f"{cfg.curriculum}\nthe last generation: bred and immigrants")
    return metrics


def restore(run: Run) -> None:
    """Load the newest checkpoint that loads; a corrupt or partial one is skipped with a warning
    naming it and the one used instead. None loading is a refusal."""
    saved = list(reversed(run.rotation.checkpoints()))
    if not saved:
        refuse("ppo_mol.py", f"--resume: {run.out} holds no checkpoint to resume from; start it without --resume.")
    for k, path in enumerate(saved):
        try:
            run.checkpoint.load(path)  # after the collector, whose first reset drew reset noise
        except Exception as err:  # noqa: BLE001 (any failure to read: try the previous checkpoint)
            following = f"; trying {saved[k + 1].name}" if k + 1 < len(saved) else ""
            warnings.warn(f"checkpoint {path.name} does not load ({type(err).__name__}: {err}){following}.",
                          stacklevel=2)
            continue
        run.collector.resume_from(run.progress.rollouts)
        if run.cfg.logger == "csv":
            truncate_logs(run.out / "logs", last_step=run.progress.rollouts * run.curriculum.population_size)
        print(f"resumed from {path} at rollout {run.progress.rollouts}/{run.rollouts_total}")
        return
    refuse("ppo_mol.py", f"--resume: none of {run.out}'s checkpoints loads ({', '.join(p.name for p in saved)}).")


def write_atomically(path: Path, text: str) -> None:
    """Write ``path`` whole or not at all: a kill mid-write leaves the old file (or none)."""
    partial = path.with_name(f".{path.name}.partial")
    partial.write_text(text)
    os.replace(partial, path)


def truncate_logs(log_dir: Path, last_step: int) -> None:
    """Drop the CSV rows logged after ``last_step`` (by a run killed after its last checkpoint),
    so that the resumed run logs each step once."""
    for path in log_dir.rglob("*.csv"):
        rows = path.read_text().splitlines()
        kept = [row for row in rows if int(float(row.split(",", 1)[0])) <= last_step]
        if len(kept) != len(rows):
            write_atomically(path, "".join(f"{row}\n" for row in kept))


def has_checkpoint(out: Path) -> bool:
    """Whether ``out`` holds a complete checkpoint (a write cut short leaves none: TorchRL publishes
    a checkpoint by renaming it into place)."""
    return CheckpointRotation(Path(out) / "checkpoints", keep_last=2).latest() is not None


def load_config(run_dir: Path, **changes) -> Config:
    """The config a run directory's config.json holds (its records left out), with ``changes``."""
    saved = json.loads((Path(run_dir) / "config.json").read_text())
    return Config(**{**{k: v for k, v in saved.items() if k not in RECORDS}, **changes})


def run_records(out: Path) -> dict:
    """The records config.json keeps beside the settings (``RECORDS``), or none."""
    try:
        saved = json.loads((Path(out) / "config.json").read_text())
    except (OSError, json.JSONDecodeError):
        return {}
    return {k: saved[k] for k in RECORDS if k in saved}


def prepare_out(cfg: Config) -> Path:
    """The run directory, created, with config.json (the settings, and the provenance of the
    process that started the run and of each that resumed it): after every check, before any
    training."""
    out = Path(cfg.out)
    if not cfg.resume and has_checkpoint(out):
        refuse("ppo_mol.py", f"{out} already holds a run; pass --resume to continue it or choose another --out.")
    records = run_records(out) if cfg.resume else {}
    here = provenance()
    # a run started before provenance was recorded keeps None there (the report calls it unknown)
    records = {"provenance": records.get("provenance") if cfg.resume else here,
               "resumed": [*records.get("resumed", []), here] if cfg.resume else []}
    try:
        out.mkdir(parents=True, exist_ok=True)
        write_atomically(out / "config.json", json.dumps({**dataclasses.asdict(cfg), **records}, indent=2))
    except OSError as err:
        refuse("ppo_mol.py", f"--out {cfg.out!r}: cannot write there ({err.strerror or err}).")
    return out


def peak_rss_mb() -> float:
    """The peak resident memory of this process, MiB (Linux reports KiB, macOS bytes)."""
    import resource  # Unix only: imported where it is used

    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return round(peak / (1024**2 if sys.platform == "darwin" else 1024), 1)


class Timer:
    """Wall time by phase of the loop."""

    PHASES = ("collect", "curriculum", "ppo", "eval", "checkpoint", "viewer")

    def __init__(self):
        self.seconds = dict.fromkeys(self.PHASES, 0.0)
        self.start = self.last = time.perf_counter()

    def lap(self, phase: str) -> None:
        now = time.perf_counter()
        self.seconds[phase] += now - self.last
        self.last = now

    def shares(self) -> dict[str, float]:
        total = max(sum(self.seconds.values()), 1e-9)
        return {k: v / total for k, v in self.seconds.items()}


def main(argv: list[str] | None = None) -> dict:
    cfg = parse_config(argv)
    prepare_out(cfg)
    run = build(cfg)
    progress, n = run.progress, run.curriculum.population_size
    if cfg.resume:
        restore(run)
    elif cfg.logger == "csv":
        truncate_logs(run.out / "logs", last_step=0)  # a fresh start: nothing of an attempt that left no checkpoint

    # ---- training: one rollout of every env per iteration, PPO after each, evaluation every k generations
    bar = tqdm(total=run.rollouts_total * n, initial=progress.rollouts * n, unit="sim",
               desc=f"{cfg.curriculum}/{cfg.scenario}")
    timer = Timer()
    for rollout in run.collector:
        timer.seconds["collect"] -= run.collector.curriculum_seconds  # ask/tell ran inside the iteration
        timer.seconds["curriculum"] += run.collector.curriculum_seconds
        timer.lap("collect")
        batch = rollout.batch
        simulations = progress.rollouts * n + n
        for group in run.optim.param_groups:
            group["lr"] = cfg.lr if simulations <= cfg.lr_drop_at else cfg.lr_late
        run.norm.update(torch.cat((batch["observation"], batch["command"]), dim=-1))
        mean_reward = float(batch["next", "reward"].mean())
        if cfg.reward_scale != 1.0:
            batch.set(("next", "reward"), batch["next", "reward"] * cfg.reward_scale)
        losses = run.update(batch)
        timer.lap("ppo")

        row = rollout_row(run, rollout, simulations, mean_reward, losses)
        progress.rollouts += 1
        finished = progress.rollouts == run.rollouts_total
        if evaluation_due(cfg, rollout, finished):
            point = evaluate_grid(run, simulations, rollout.generation)
            progress.evals.append(point)
            row.update({"eval/grid_distance": point["grid_distance"], "eval/grid_falls": point["grid_falls"]})
        progress.history.append(row)
        for key, value in row.items():
            run.logger.log_scalar(key, value, step=simulations)
        timer.lap("eval")

        log_to_viewer(run.stream, run.env, run.curriculum, rollout, row, simulations,
                      progress.rollouts * cfg.episode_steps)
        timer.lap("viewer")
        steps_s = progress.rollouts * n * cfg.episode_steps / max(time.perf_counter() - timer.start, 1e-9)
        bar.update(n)
        bar.set_postfix(gen=rollout.generation, reward=f"{mean_reward:.3f}", steps_s=f"{steps_s:.0f}")
        if rollout.last_of_generation or finished:  # the final policy too: what the evaluation below saw
            run.rotation.save(run.checkpoint, step=progress.rollouts)
            timer.lap("checkpoint")
    bar.close()
    run.collector.shutdown()
    run.stream.close()
    run.logger.close()  # wandb: finish the run, so that its file holds every row

    metrics = final_metrics(run, timer)
    print(f"\n{'metric':28s} value")
    for key in ("grid_mean_distance", "standing_still_distance", "population_mean_distance", "quadrant_density",
                "grid_falls", "simulations", "wall_time_s"):
        print(f"{key:28s} {metrics[key]:.4g}" if isinstance(metrics[key], float) else f"{key:28s} {metrics[key]}")
    print(f"{'time share':28s} " + ", ".join(f"{k} {v:.0%}" for k, v in metrics["time_share"].items()))
    return metrics


if __name__ == "__main__":
    main()

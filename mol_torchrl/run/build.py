"""What a training run is made of, built from its config: the env and its task, the curriculum,
the actor-critic and its PPO update, the curriculum collector, checkpointing, logger and viewer.

A terrain scenario (``--scenario rough``: ``EnvSettings.terrain``) is resolved here: every env of
the run on the one terrain of the run's seed, the task a command and a tile (a
:class:`~mol_torchrl.task.TerrainTask` after the command transform; the curriculum over a
:class:`~mol_torchrl.task.TaskSpace`, with the terrain objective space's count)."""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path

import torch
from torchrl.checkpoint import Checkpoint, GlobalRNGState
from torchrl.envs import TransformedEnv
from torchrl.record.loggers import Logger, get_logger

from mol_torchrl.collectors import CurriculumCollector
from mol_torchrl.curriculum import CURRICULA, TERRAIN_CURRICULA, Curriculum, objective_space_for, parse_curriculum
from mol_torchrl.curriculum.variants import variant_options
from mol_torchrl.envs import FastResetEnv, QuadrupedConfig, QuadrupedEnv, Robustness
from mol_torchrl.envs.physics import available_cores
from mol_torchrl.metrics import command_grid, training_terrain_tasks
from mol_torchrl.ppo import PPOUpdate, collection_policy, make_actor_critic, make_advantage, make_loss
from mol_torchrl.run.config import Config
from mol_torchrl.task import CommandSpace, TaskSpace, TerrainTask, TrackingRewardConfig, VelocityCommand
from mol_torchrl.viz import RerunStream, TrackedStates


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
    """TorchRL's logger of ``cfg.io.logger`` writing under ``out/logs`` (CSV: ``logs/scalars/*.csv``)."""
    options = {"wandb_kwargs": {"project": "mol_torchrl", "dir": str(out), "config": cfg.flags()}}
    return get_logger(cfg.io.logger, logger_name=str(out), experiment_name="logs", **options)


def make_env(cfg: Config, num_envs: int, seed: int, tracked: tuple[int, ...] = (), robust: bool = False
             ) -> TransformedEnv:
    """The env and its task; ``robust``: with the config's robustness options (the training env)."""
    env_cfg = cfg.env
    terrain = env_cfg.terrain(cfg.seed)  # one terrain a run: the training and evaluation envs share it
    config = QuadrupedConfig(control_period=env_cfg.control_period, episode_steps=env_cfg.episode_steps,
                             robustness=env_cfg.robustness() if robust else Robustness(), terrain=terrain)
    base = QuadrupedEnv(num_envs, env_cfg.robot_scenario(), robot=env_cfg.robot, config=config, seed=seed,
                        device=env_cfg.device, backend=env_cfg.backend, nthread=env_cfg.threads or None)
    reward = TrackingRewardConfig(kind=cfg.reward.kind, fall_penalty=cfg.reward.fall_penalty,
                                  nominal_height=base.nominal_height)
    env = FastResetEnv(base, VelocityCommand(space=CommandSpace(), reward=reward))  # TorchRL's partial reset, faster
    if terrain is not None:
        env.append_transform(TerrainTask())  # each env's tile: a population's, or the env's uniform draws
    if tracked:
        env.append_transform(TrackedStates(tracked))  # gait traces for the viewer
    return env


def make_curriculum(cfg: Config, space: CommandSpace) -> Curriculum:
    """The curriculum named by ``--curriculum``: the paper's (nsga2, moead, adr, random), NSGA-III
    (nsga3), or a MOL variant of one of the paper's (``nsga2+magnitude``: see
    mol_torchrl.curriculum.variants); on a terrain scenario, over the tasks of the terrain (a
    command and a tile), and the terrain baselines (terrain-uniform, terrain-levels) too."""
    name, variants = parse_curriculum(cfg.curriculum.method)
    options = cfg.curriculum.schedules() if name in ("nsga2", "moead", "nsga3") else {}
    options.update(variant_options(variants, space, name))
    terrain = cfg.env.terrain(cfg.seed)
    if terrain is not None:
        space = TaskSpace.of_terrain(terrain, space)
        options["num_objectives"] = objective_space_for(space).num_objectives
        if name == "terrain-levels":
            options.update(tile_size=terrain.tile_size,
                           episode_seconds=cfg.env.episode_steps * cfg.env.control_period)
    return {**CURRICULA, **TERRAIN_CURRICULA}[name](space, cfg.env.num_envs, seed=cfg.seed, device=cfg.env.device,
                                                    **options)


def eval_env_size(cfg: Config, space: CommandSpace) -> int:
    """Envs of an evaluation env: the grid's 125 commands at once; on a terrain, as many as the
    training evaluation's tasks too (the grid and they each in one batch)."""
    grid = len(command_grid(space))
    terrain = cfg.env.terrain(cfg.seed)
    return grid if terrain is None else max(grid, training_terrain_tasks(len(terrain.types), space).shape[0])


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
    logger: Logger
    stream: RerunStream
    progress: Progress
    rollouts_total: int

    @property
    def population_size(self) -> int:
        """Envs per rollout: one command each (MOEA/D: its weight count nearest ``num_envs``)."""
        return self.curriculum.population_size

    def set_lr(self, simulations: int) -> None:
        """The paper's learning-rate schedule: ``lr`` until ``lr_drop_at`` simulations, then ``lr_late``."""
        for group in self.optim.param_groups:
            ppo = self.cfg.ppo
            group["lr"] = ppo.lr if simulations <= ppo.lr_drop_at else ppo.lr_late

    def close(self) -> None:
        """Stop the collector, the viewer and the logger (wandb: its file then holds every row)."""
        self.collector.shutdown()
        self.stream.close()
        self.logger.close()


def build(cfg: Config) -> Run:
    """Curriculum, env, policy, loss, collector, checkpointing and loggers of a run."""
    torch.manual_seed(cfg.seed)
    torch.set_num_threads(1)  # MuJoCo's pool owns the cores; the networks are small
    ppo, env_cfg = cfg.ppo, cfg.env
    out = Path(cfg.io.out)
    space = CommandSpace()
    curriculum = make_curriculum(cfg, space)
    n = curriculum.population_size  # MOEA/D: the Das-Dennis weight count nearest num_envs
    streaming = cfg.io.rerun != "off"
    env = make_env(cfg, n, seed=cfg.seed, tracked=(0, 1) if streaming else (), robust=True)
    stream = RerunStream(cfg.io.rerun, space=space, model=env.base_env.quadruped.mj, terrain=env.base_env.terrain)
    actor, critic, norm = make_actor_critic(env.action_spec, env.base_env.observation_dim, std=ppo.std,
                                            init_std=ppo.init_std, device=env_cfg.device)
    policy = collection_policy(actor)
    advantage = make_advantage(ppo.advantage, critic, gamma=ppo.gamma, lmbda=ppo.lmbda, n=ppo.nstep)
    loss_module = make_loss(actor, critic, clip=ppo.clip, entropy_coeff=ppo.entropy_coeff, critic_loss=ppo.critic_loss)
    # fused: one kernel for all the parameters instead of a loop over them
    optim = torch.optim.Adam(loss_module.parameters(), lr=ppo.lr, fused=torch.device(env_cfg.device).type == "cpu")
    rollouts_total = math.ceil(cfg.total_simulations / n)
    progress = Progress()
    logger = make_logger(cfg, out)
    collector = CurriculumCollector(env, policy, curriculum, rollouts_per_generation=ppo.rollouts_per_generation,
                                    total_rollouts=rollouts_total)
    # the evaluation env: its own reset noise; the deterministic policy draws nothing, so
    # evaluating during training leaves the training run exactly as it is without
    eval_env = make_env(cfg, eval_env_size(cfg, space), seed=20_000 + cfg.seed)
    checkpoint = Checkpoint(policy=actor, critic=critic, optim=optim, curriculum=curriculum,
                            collector=collector.collector, env_rng=EnvRNG(env.base_env), rng=GlobalRNGState(),
                            eval_rng=EnvRNG(eval_env.base_env), progress=progress,
                            **({"logger": logger} if cfg.io.logger == "csv" else {}))  # csv: its counters
    update = PPOUpdate(loss_module, advantage, optim, epochs=ppo.updates_per_rollout, minibatches=ppo.minibatches,
                       max_grad_norm=ppo.max_grad_norm, compile=ppo.compile,
                       threads=env_cfg.threads or available_cores())  # PPO takes the cores MuJoCo's pool leaves idle
    return Run(cfg, out, space, curriculum, env, eval_env, actor, policy, norm, update, optim, collector, checkpoint,
               logger, stream, progress, rollouts_total)

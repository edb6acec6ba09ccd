"""A run's settings: the config, its presets, the refusals of bad values and its command line.

Values resolve as defaults, then a preset, then the flags given; with ``--resume``, the run
directory's own config.json (see :mod:`mol_torchrl.cli`). Every refusal is one line naming the
flag and what was expected.
"""

from __future__ import annotations

import importlib.util
import math
from dataclasses import dataclass
from pathlib import Path

import torch

from mol_torchrl.cli import ConfigCLI, Refusal
from mol_torchrl.curriculum import CURRICULA, VARIANTS, Schedule, parse_curriculum
from mol_torchrl.curriculum.variants import ADR_VARIANTS
from mol_torchrl.envs import BACKENDS, ROBOTS, SCENARIOS, QuadrupedConfig, Robustness
from mol_torchrl.viz import parse_mode


@dataclass
class Config:
    """Every setting of a run; ``python recipes/ppo_mol.py --help`` lists them as flags, each with
    the comment on its line here as its help."""

    curriculum: str = "nsga2"  # nsga2 | moead | adr | random, or a variant: nsga2+magnitude, adr+episodes, ...
    scenario: str = "nominal"  # nominal | limited | back | run: the paper's four command spaces
    robot: str = "quadruped"  # quadruped | go2 (Menagerie's Unitree Go2) | the path of a 12-DoF MJCF
    seed: int = 0  # seeds torch, the curriculum and the training env's reset noise (>= 0)
    num_envs: int = 50  # the population size: one command per env (MOEA/D: its nearest weight count)
    total_simulations: int = 45_000  # the budget: simulations of episode_steps steps, all envs together
    rollouts_per_generation: int = 6  # R: rollouts of every env for each generation of commands
    updates_per_rollout: int = 2  # U: PPO epochs over each rollout
    minibatches: int = 64  # per PPO epoch (the paper does not say): 312 samples each; 16 and 4 learned slower
    episode_steps: int = 400  # control steps of a simulation (>= 2)
    control_period: float = 0.02  # seconds per control step, a multiple of 0.005 (the paper: 0.1)
    std: str = "learned"  # learned | fixed: the policy's exploration std (the paper: fixed)
    init_std: float = 0.5  # the exploration std at the start (fixed: throughout)
    lr: float = 3e-4  # Adam's learning rate until lr_drop_at
    lr_late: float = 1e-4  # the learning rate after lr_drop_at
    lr_drop_at: int = 30_000  # simulations after which lr_late applies
    gamma: float = 0.99  # discount, in (0, 1]
    lmbda: float = 0.95  # GAE's lambda, in (0, 1]
    clip: float = 0.2  # PPO's clip epsilon
    advantage: str = "gae"  # gae | nstep (the paper's, n = nstep): same mean over 3 seeds; GAE is TorchRL's own
    nstep: int = 4  # n of the nstep advantage
    entropy_coeff: float = 0.0  # weight of PPO's entropy bonus (>= 0)
    reward_scale: float = 1.0  # the learner's rewards are multiplied by this (values stay O(1) with e.g. 0.02)
    critic_loss: str = "smooth_l1"  # smooth_l1 | l2: the value loss
    reward: str = "exp_kernel"  # exp_kernel (legged_gym's tracking kernel) | paper (eq. 1); fitness: eq. 1 always
    fall_penalty: float = 0.0  # subtracted from the RL reward on a fall (the paper: none)
    crossover: str = "0.5,0.3,0.0"  # NSGA-II / MOEA/D crossover probability at the generations of schedule_at
    mutation: str = "0.8,0.6,0.4"  # their mutation probability at the generations of schedule_at
    strength: str = "0.1,0.05,0.01"  # their mutation strength (Gaussian std, normalised) at those generations
    schedule_at: str = "0,50,100"  # the generations the operator schedules change at, comma-separated
    max_grad_norm: float = 1.0  # PPO's gradient clipping norm
    compile: bool = True  # torch.compile the PPO minibatch step (about 30 s once, then faster)
    eval_every: int = 5  # generations between evaluations of the deterministic policy on the grid (0: never)
    eval_draws: int = 5  # reset-noise draws of the final evaluation (draw k seeded 10 000 + 1 000 k + seed)
    device: str = "cpu"  # cpu | cuda[:N]: where tensors live (networks, curriculum, transform; warp's physics)
    backend: str = "cpu"  # physics: cpu (MuJoCo's mujoco.batch) | warp (mujoco-warp on --device)
    friction: str = ""  # sim-to-real, training env only: "low,high", friction scaled by U(low, high) per env at reset
    added_mass: str = ""  # "low,high": kg added to the base per env at reset (negative low: --added-mass=-1,2)
    push_every: int = 0  # control steps between horizontal velocity kicks of the base (0: none)
    push_velocity: float = 0.0  # the kicks' bound, m/s per axis
    obs_noise: float = 0.0  # observation noise level (x legged_gym's noise scales)
    threads: int = 0  # MuJoCo's threads and PPO's (0: all cores); MuJoCo's results do not depend on it, PPO's may
    logger: str = "csv"  # csv | tensorboard | wandb | mlflow (TorchRL's get_logger; WANDB_MODE=offline works offline)
    out: str = "runs/ppo_mol"  # the run directory: config.json, checkpoints, logs, metrics.json, PNGs
    resume: bool = False  # continue the run in --out from its last checkpoint, with its own config
    rerun: str = "off"  # off | spawn | serve | save:PATH: stream to the Rerun viewer
    preset: str | None = None  # smoke | quick | paper: values set before the flags given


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
        ("episode_steps", cfg.episode_steps >= 2, ">= 2"),  # before minibatches, which depends on it
        ("minibatches", 1 <= cfg.minibatches <= cfg.num_envs * cfg.episode_steps,
         f"between 1 and the samples of a rollout ({cfg.num_envs * cfg.episode_steps})"),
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


PROG = "ppo_mol.py"  # the recipe the refusals name
CLI = ConfigCLI(Config, presets=PRESETS, validate=validate, changeable_on_resume=CHANGEABLE_ON_RESUME,
                records=RECORDS, prog=PROG,
                description="Train a command-following quadruped with PPO and a Multi-Objective Learning curriculum.")


def parse_config(argv: list[str] | None = None) -> Config:
    """The config from the command line: defaults, then the preset, then explicit flags; with
    ``--resume``, the run's own config.json (see mol_torchrl.cli)."""
    return CLI.parse(argv)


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

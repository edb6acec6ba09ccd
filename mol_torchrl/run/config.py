"""A run's settings: one config of five sections (env, reward, curriculum, ppo, io), its presets,
and the checks each section asks of the component that owns it.

The command line (:mod:`mol_torchrl.run.cli`) is generated from these dataclasses by tyro, one
flat flag a field (``--num-envs``, not ``--env.num-envs``), with the comment on the field's line as
its help. ``config.json`` stores the same flat names (:meth:`Config.flags`), so a run's file reads
like the command that started it, and a file written before the sections existed still loads
(:meth:`Config.from_flags`).
"""

from __future__ import annotations

import dataclasses
import functools
import importlib.util
import math
import typing
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

import torch
import tyro

from mol_torchrl.cli import Refusal
from mol_torchrl.curriculum import TERRAIN_CURRICULA, Schedule, parse_curriculum
from mol_torchrl.curriculum.variants import FITNESS
from mol_torchrl.envs import BACKENDS, QuadrupedConfig, Robustness, TerrainConfig, get_robot, get_scenario
from mol_torchrl.ppo import check_advantage, check_exploration
from mol_torchrl.task import TrackingRewardConfig
from mol_torchrl.viz import parse_mode


def flag(name: str) -> str:
    """The command-line flag of a flat setting name: ``num_envs`` -> ``--num-envs``."""
    return "--" + name.replace("_", "-")


def _whole(text: str) -> int:
    value = float(text)  # "50" and an older config.json's "50.0"
    if not value.is_integer():
        raise ValueError(text)
    return int(value)


def _comma_separated(kind: type, metavar: str):
    """A tuple field written as one comma-separated word (``--crossover 0.5,0.3,0.0``; ``""``: empty)."""
    def parse(text: str) -> tuple:
        try:
            return tuple((_whole if kind is int else kind)(v) for v in text.split(",")) if text else ()
        except ValueError:
            raise ValueError(f"{text!r}: expected comma-separated {'integers' if kind is int else 'numbers'}") from None

    spec = tyro.constructors.PrimitiveConstructorSpec(
        nargs=1, metavar=metavar, instance_from_str=lambda args: parse(args[0]),
        is_instance=lambda value: isinstance(value, tuple), str_from_instance=lambda t: [",".join(map(str, t))])
    return Annotated[tuple, spec]


Numbers = _comma_separated(float, "A,B,...")
Generations = _comma_separated(int, "G0,G1,...")
Range = _comma_separated(float, "LOW,HIGH")


def _owned(setting: str, value, check: Callable[[], Any], name: str | None = None) -> None:
    """Run a component's own check; its refusal, named by the flag the user gave (the component's
    own ``name=value`` prefix, when it starts with one, left out: the flag says it)."""
    try:
        check()
    except (TypeError, ValueError) as err:
        message, name = str(err), name or setting
        for prefix in (f"{name}={value!r}", f"{name}={value}", f"{name} {value!r}", f"{flag(name)} {value!r}"):
            if message.startswith(prefix):
                message = message[len(prefix):].lstrip(";:, ")
                break
        raise Refusal(f"{flag(setting)} {value!r}: {message}") from None


def _expect(setting: str, value, ok: bool, expected: str) -> None:
    if not ok:
        raise Refusal(f"{flag(setting)} {value!r}: expected {expected}.")


def _finite(x) -> bool:
    return isinstance(x, (int, float)) and math.isfinite(x)


def _device_type(device: str) -> str | None:
    try:
        return torch.device(device).type
    except (RuntimeError, ValueError):
        return None


# run scenarios on a terrain: the robot's scenario (envs.scenarios) each runs with. A robot's scenario
# changes what it can do; these change the ground and the task (a command and a tile), so they live
# here, with the run, not in envs.scenarios
TERRAIN_SCENARIOS = {"rough": "nominal"}


@dataclass
class EnvSettings:
    """The quadruped env: robot, scenario, timing, physics, and the training env's sim-to-real options.

    ``--scenario rough`` is the nominal robot on a terrain (``TerrainConfig``'s defaults, generated
    from the run's seed, so that the training and evaluation envs share it) with tasks of a
    command and a tile (:class:`~mol_torchrl.task.TaskSpace`); cpu backend only."""

    # the paper's four command spaces, or rough (the nominal robot on terrain tiles)
    scenario: Literal["nominal", "limited", "back", "run", "rough"] = "nominal"
    robot: str = "quadruped"  # quadruped | go2 (Menagerie's Unitree Go2) | the path of a 12-DoF MJCF
    num_envs: int = 50  # the population size: one command per env (MOEA/D: its nearest weight count)
    episode_steps: int = 400  # control steps of a simulation (>= 2)
    control_period: float = 0.02  # seconds per control step, a multiple of 0.005 (the paper: 0.1)
    backend: Literal["cpu", "warp"] = "cpu"  # physics: cpu (MuJoCo's mujoco.batch) | warp (mujoco-warp on --device)
    device: str = "cpu"  # cpu | cuda[:N]: where tensors live (networks, curriculum, transform; warp's physics)
    threads: int = 0  # MuJoCo's and PPO's threads (0: the cores this process may use); PPO's results may depend on it
    friction: Range = ()  # sim-to-real, training env only: "low,high", friction scaled by U(low, high) per env at reset
    added_mass: Range = ()  # "low,high": kg added to the base per env at reset (negative low: --added-mass=-1,2)
    push_every: int = 0  # control steps between horizontal velocity kicks of the base (0: none)
    push_velocity: float = 0.0  # the kicks' bound, m/s per axis
    obs_noise: float = 0.0  # observation noise level (x legged_gym's noise scales)

    def robustness(self) -> Robustness:
        """The sim-to-real options (refused, naming the flag, if malformed)."""
        for name in ("friction", "added_mass"):
            _expect(name, ",".join(map(str, getattr(self, name))), len(getattr(self, name)) in (0, 2),
                    "'low,high' (two numbers)")
        try:
            return Robustness(friction=self.friction or None, added_mass=self.added_mass or None,
                              push_every=self.push_every, push_velocity=self.push_velocity,
                              observation_noise=self.obs_noise)
        except (TypeError, ValueError) as err:
            raise Refusal(f"robustness options: {err}") from None

    def robot_scenario(self) -> str:
        """The robot's scenario: ``scenario`` itself, or the one a terrain scenario runs with."""
        return TERRAIN_SCENARIOS.get(self.scenario, self.scenario)

    def terrain(self, seed: int) -> TerrainConfig | None:
        """The terrain of the scenario (None: flat ground), generated from ``seed``."""
        return TerrainConfig(seed=seed) if self.scenario in TERRAIN_SCENARIOS else None

    def check(self) -> None:
        _owned("scenario", self.scenario, lambda: get_scenario(self.robot_scenario()))
        _expect("backend", self.backend, self.scenario not in TERRAIN_SCENARIOS or self.backend == "cpu",
                f"cpu with --scenario {self.scenario} (the terrain runs on the cpu backend only)")
        _owned("robot", self.robot, lambda: get_robot(self.robot))
        _expect("robot", self.robot, get_robot(self.robot).model_path.is_file(),
                "one of the named robots or the path of an MJCF file that exists")
        _expect("backend", self.backend, self.backend in BACKENDS, f"one of {list(BACKENDS)}")
        _expect("num_envs", self.num_envs, self.num_envs > 0, "a positive number")
        # QuadrupedConfig owns the timing: each field checked alone, so that its refusal names it
        _owned("episode_steps", self.episode_steps, lambda: QuadrupedConfig(episode_steps=self.episode_steps))
        _expect("episode_steps", self.episode_steps, self.episode_steps >= 2, ">= 2 (a rollout needs a next step)")
        _owned("control_period", self.control_period, lambda: QuadrupedConfig(control_period=self.control_period))
        _expect("threads", self.threads, self.threads >= 0, ">= 0 (0: the cores this process may use)")
        _expect("device", self.device, _device_type(self.device) in ("cpu", "cuda"), "cpu or cuda[:N]")
        _expect("device", self.device,
                self.backend == "warp" or _device_type(self.device) != "cuda" or torch.cuda.is_available(),
                "a device torch sees (no CUDA device here)")
        if self.robustness().enabled and self.backend != "cpu":
            raise Refusal(f"--backend {self.backend!r}: the robustness options need the cpu backend.")


@dataclass
class RewardSettings:
    """The learner's reward (the curriculum's fitness is eq. 1 always)."""

    # exp_kernel (legged_gym's tracking kernel) | paper (eq. 1): the RL reward; the fitness is eq. 1 always
    kind: Annotated[Literal["exp_kernel", "paper"], tyro.conf.arg(name="reward")] = "exp_kernel"
    fall_penalty: float = 0.0  # subtracted from the RL reward on a fall (the paper: none)
    reward_scale: float = 1.0  # the learner's rewards are multiplied by this (values stay O(1) with e.g. 0.02)

    def check(self) -> None:
        _owned("reward", self.kind, lambda: TrackingRewardConfig(kind=self.kind), name="kind")
        _owned("fall_penalty", self.fall_penalty, lambda: TrackingRewardConfig(fall_penalty=self.fall_penalty))
        _expect("reward_scale", self.reward_scale, _finite(self.reward_scale) and self.reward_scale > 0,
                "a finite number > 0")


@dataclass
class CurriculumSettings:
    """The curriculum and the evolutionary curricula's operator schedules."""

    # nsga2 | moead | nsga3 | adr | random, or a variant: nsga2+magnitude, adr+episodes, ...; on
    # --scenario rough also the terrain baselines terrain-uniform | terrain-levels (legged_gym's)
    method: Annotated[str, tyro.conf.arg(name="curriculum")] = "nsga2"
    crossover: Numbers = (0.5, 0.3, 0.0)  # NSGA-II/MOEA/D/NSGA-III crossover probability at schedule_at's generations
    mutation: Numbers = (0.8, 0.6, 0.4)  # their mutation probability at the generations of schedule_at
    strength: Numbers = (0.1, 0.05, 0.01)  # their mutation strength (Gaussian std, normalised) at those generations
    schedule_at: Generations = (0, 50, 100)  # the generations the operator schedules change at, comma-separated

    def schedules(self) -> dict[str, Schedule]:
        """The operator schedules of NSGA-II, MOEA/D and NSGA-III: each value at each generation of ``schedule_at``."""
        out = {}
        for name, high in (("crossover", 1.0), ("mutation", 1.0), ("strength", math.inf)):
            values = getattr(self, name)
            shown = ",".join(map(str, values))
            _expect(name, shown, len(values) == len(self.schedule_at),
                    f"one value per --schedule-at ({len(self.schedule_at)})")
            _expect(name, shown, all(_finite(v) and 0 <= v <= high for v in values), f"values in [0, {high:g}]")
            _owned("schedule_at", ",".join(map(str, self.schedule_at)),
                   lambda name=name, values=values: out.setdefault(name, Schedule(values, at=self.schedule_at)))
        return out

    def check(self) -> None:
        _owned("curriculum", self.method, lambda: parse_curriculum(self.method))
        self.schedules()


@dataclass
class PPOSettings:
    """The PPO update: the rollouts it learns from, the policy's exploration, the loss and the optimiser."""

    rollouts_per_generation: int = 6  # R: rollouts of every env for each generation of commands
    updates_per_rollout: int = 2  # U: PPO epochs over each rollout
    minibatches: int = 64  # per PPO epoch (the paper does not say): 312 samples each; 16 and 4 learned slower
    std: Literal["learned", "fixed"] = "learned"  # the policy's exploration std (the paper: fixed)
    init_std: float = 0.5  # the exploration std at the start (fixed: throughout)
    lr: float = 3e-4  # Adam's learning rate until lr_drop_at
    lr_late: float = 1e-4  # the learning rate after lr_drop_at
    lr_drop_at: int = 30_000  # simulations after which lr_late applies
    gamma: float = 0.99  # discount, in (0, 1]
    lmbda: float = 0.95  # GAE's lambda, in (0, 1]
    clip: float = 0.2  # PPO's clip epsilon
    advantage: Literal["gae", "nstep"] = "gae"  # gae (TorchRL's) | nstep (the paper's n-step return, n = nstep)
    nstep: int = 4  # n of the nstep advantage
    entropy_coeff: float = 0.0  # weight of PPO's entropy bonus (>= 0)
    critic_loss: Literal["smooth_l1", "l2"] = "smooth_l1"  # the value loss
    max_grad_norm: float = 1.0  # PPO's gradient clipping norm
    compile: bool = True  # torch.compile the PPO minibatch losses (15-40 s once here, then faster)

    def check(self) -> None:
        positive, unit = (lambda x: _finite(x) and x > 0), (lambda x: _finite(x) and 0 < x <= 1)
        _expect("rollouts_per_generation", self.rollouts_per_generation, self.rollouts_per_generation >= 1, ">= 1")
        _expect("updates_per_rollout", self.updates_per_rollout, self.updates_per_rollout >= 1, ">= 1")
        _owned("std", self.std, lambda: check_exploration(self.std, 0.5))
        _owned("init_std", self.init_std, lambda: check_exploration("learned", self.init_std))
        for name in ("lr", "lr_late", "clip", "max_grad_norm"):
            _expect(name, getattr(self, name), positive(getattr(self, name)), "a finite number > 0")
        _expect("lr_drop_at", self.lr_drop_at, self.lr_drop_at >= 0, ">= 0 (simulations)")
        _expect("gamma", self.gamma, unit(self.gamma), "a discount in (0, 1]")
        _expect("lmbda", self.lmbda, unit(self.lmbda), "a GAE lambda in (0, 1]")
        _owned("advantage", self.advantage, lambda: check_advantage(self.advantage, 1))
        _owned("nstep", self.nstep, lambda: check_advantage("nstep", self.nstep), name="n")
        _expect("entropy_coeff", self.entropy_coeff, _finite(self.entropy_coeff) and self.entropy_coeff >= 0,
                "a finite number >= 0")
        _expect("critic_loss", self.critic_loss, self.critic_loss in ("smooth_l1", "l2"), "'smooth_l1' or 'l2'")


# the loggers of TorchRL's get_logger the recipe offers, and the package each needs
LOGGERS = {"csv": "torchrl", "tensorboard": "tensorboard", "wandb": "wandb", "mlflow": "mlflow"}


@dataclass
class IOSettings:
    """Where the run writes, what it measures on the way, and what it shows."""

    out: str = "runs/ppo_mol"  # the run directory: config.json, checkpoints, logs, metrics.json, PNGs
    resume: bool = False  # continue the run in --out from its last checkpoint, with its own config
    eval_every: int = 5  # generations between evaluations of the deterministic policy on the grid (0: never)
    eval_draws: int = 5  # reset-noise draws of the final evaluation (draw k seeded 10 000 + 1 000 k + seed)
    logger: Literal["csv", "tensorboard", "wandb", "mlflow"] = "csv"  # TorchRL's get_logger (wandb: WANDB_MODE=offline)
    rerun: str = "off"  # off | spawn | serve | save:PATH: stream to the Rerun viewer
    figures: bool = True  # draw the run's PNGs at the end (reward and evaluation curves, the population)

    def check(self) -> None:
        _expect("eval_every", self.eval_every, self.eval_every >= 0, ">= 0 (0: no evaluation during training)")
        _expect("eval_draws", self.eval_draws, self.eval_draws >= 1, ">= 1 (reset-noise draws of the final evaluation)")
        _expect("logger", self.logger, self.logger in LOGGERS, f"one of {list(LOGGERS)}")
        _expect("logger", self.logger, importlib.util.find_spec(LOGGERS[self.logger]) is not None,
                f"a logger whose package is installed (pip install {LOGGERS[self.logger]}, or the loggers extra)")
        _owned("rerun", self.rerun, lambda: parse_mode(self.rerun))
        _expect("out", self.out, not Path(self.out).is_file(), "a directory, not a file")


SECTIONS = {"env": EnvSettings, "reward": RewardSettings, "curriculum": CurriculumSettings, "ppo": PPOSettings,
            "io": IOSettings}



@dataclass
class Config:
    """Every setting of a run, in sections; ``python recipes/ppo_mol.py --help`` lists them as flat
    flags, each with the comment on its line as its help."""

    seed: int = 0  # seeds torch, the curriculum and the training env's reset noise (>= 0)
    total_simulations: int = 45_000  # the budget: simulations of episode_steps steps, all envs together
    # values set before the flags given (without one: each flag's own default)
    preset: Annotated[Literal["smoke", "quick", "paper"] | None, tyro.conf.arg(metavar="{smoke,quick,paper}")] = None
    env: EnvSettings = field(default_factory=EnvSettings)
    reward: RewardSettings = field(default_factory=RewardSettings)
    curriculum: CurriculumSettings = field(default_factory=CurriculumSettings)
    ppo: PPOSettings = field(default_factory=PPOSettings)
    io: IOSettings = field(default_factory=IOSettings)

    # ---------------------------------------------------------------- flat names
    def flags(self) -> dict[str, Any]:
        """The settings by flat name (config.json's layout; tuples as lists there)."""
        return {name: getattr(getattr(self, where.section) if where.section else self, where.field)
                for name, where in flags().items()}

    @classmethod
    def from_flags(cls, **values) -> Config:
        """The config with these flat settings (the rest default); lists, and an older config.json's
        comma-separated strings, are accepted for the tuple settings."""
        return cls().with_flags(**values)

    def with_flags(self, **values) -> Config:
        """A copy with these flat settings changed."""
        known = flags()
        unknown = sorted(set(values) - set(known))
        if unknown:
            raise TypeError(f"unknown settings {unknown}; expected some of {sorted(known)}.")
        changes: dict[str | None, dict] = {}
        for name, value in values.items():
            where = known[name]
            if where.parse is not None:
                value = where.parse(value) if isinstance(value, str) else tuple(value)
            changes.setdefault(where.section, {})[where.field] = value
        sections = {name: dataclasses.replace(getattr(self, name), **fields)
                    for name, fields in changes.items() if name is not None}
        return dataclasses.replace(self, **changes.get(None, {}), **sections)


@dataclass(frozen=True)
class Flag:
    """Where a flat setting lives: its section (None: the top) and field, and the parser of its
    comma-separated form (tuple settings only)."""

    section: str | None
    field: str
    parse: Callable[[str], tuple] | None = None


@functools.cache
def flags() -> dict[str, Flag]:
    """Every flat setting name (a flag without its dashes), in the help's order."""
    out = {f.name: Flag(None, f.name) for f in dataclasses.fields(Config) if f.name not in SECTIONS}
    for section, kind in SECTIONS.items():
        hints = typing.get_type_hints(kind, include_extras=True)
        for f in dataclasses.fields(kind):
            metadata = getattr(hints[f.name], "__metadata__", ())
            name = next((m.name for m in metadata if getattr(m, "name", None)), f.name)  # tyro.conf.arg(name=...)
            parse = next((m.instance_from_str for m in metadata
                          if isinstance(m, tyro.constructors.PrimitiveConstructorSpec)), None)
            out[name] = Flag(section, f.name, None if parse is None else (lambda text, p=parse: p([text])))
    return out


PRESETS = {
    "smoke": dict(num_envs=8, episode_steps=40, total_simulations=48, rollouts_per_generation=2,
                  updates_per_rollout=1, minibatches=2, lr_drop_at=32, compile=False, eval_every=1, eval_draws=1),
    "quick": dict(total_simulations=20_000, lr_drop_at=13_333),
    "paper": dict(control_period=0.1, std="fixed", init_std=0.5, advantage="nstep", reward="paper"),
}
# fields a resumed run may change: its budget (to extend it), the viewer, where it is, its final
# evaluation's draws and its PNGs
CHANGEABLE_ON_RESUME = ("total_simulations", "rerun", "resume", "out", "eval_draws", "figures")
RECORDS = ("provenance", "resumed")  # config.json's records of where the run ran (and each resume)


def validate(cfg: Config) -> None:
    """Refuse a bad config before any work, naming the flag and what was expected: the top-level
    settings here, each section by its own ``check`` (which asks the component that owns a value)."""
    _expect("seed", cfg.seed, cfg.seed >= 0, "a non-negative integer (numpy's generators take no negative seed)")
    _expect("total_simulations", cfg.total_simulations, cfg.total_simulations > 0, "a positive budget")
    for name in ("curriculum", "env", "reward", "ppo", "io"):
        getattr(cfg, name).check()
    samples = cfg.env.num_envs * cfg.env.episode_steps
    _expect("minibatches", cfg.ppo.minibatches, 1 <= cfg.ppo.minibatches <= samples,
            f"between 1 and the samples of a rollout ({samples})")
    name, variants = parse_curriculum(cfg.curriculum.method)
    on_terrain = cfg.env.scenario in TERRAIN_SCENARIOS
    _expect("curriculum", cfg.curriculum.method, name not in TERRAIN_CURRICULA or on_terrain,
            f"a terrain scenario for a terrain baseline (--scenario {', '.join(TERRAIN_SCENARIOS)})")
    _expect("curriculum", cfg.curriculum.method, not (on_terrain and any(v in FITNESS for v in variants)),
            f"no fitness variant with --scenario {cfg.env.scenario} (they re-score Algorithm 1's velocity objectives "
            "and would drop the difficulty objective)")

"""Training throughput: the recipe's layers against MuJoCo's own batched stepping, in one script.

For N envs and a control period, in short interleaved rounds (median of ``--rounds`` rollouts of
400 steps each; a shared machine drifts):
  (a) raw ``mujoco.batch.Batch`` of the env's own model on ``--threads`` cores (all by default),
      fed random position targets (a fixed table of 64, as the env's random actions below),
      restarted from the env's reset state every episode: the physics limit;
  (a') the same raw ``Batch`` replaying (d)'s own actions of its latest rollout (position targets
      from the applied actions, as the env makes them), its envs restarted where (d)'s episodes
      ended: physics of the policy's states (contacts, falls), like for like with (d);
  (b) ``FastResetEnv(QuadrupedEnv, VelocityCommand).rollout`` with a random policy (the same
      table of actions, set by a one-line policy: no spec sampling);
  (c) ``CurriculumCollector`` (TorchRL's ``Collector``) with the recipe's actor, NSGA-II;
  (d) the recipe's real training iteration (recipes/ppo_mol.py at its defaults but N and the
      period: collection, curriculum ask/tell and fitness, advantages, U epochs of PPO
      minibatches, the per-rollout log row), after one warm-up iteration (which compiles);
  and an estimated ceiling of (d): (a')'s time plus (d)'s PPO update (timed inside (d)).
Env steps per second, the ratio to (a) (random targets) and to (a') (replayed actions), and each
layer's physics share: the seconds inside ``Batch.step`` (timed inside the env, and around the
raw rows' calls) over the layer's wall time. ``--isolate`` times instead the components named in
benchmarks/README.md (actor paths, TorchRL module outputs, the PPO minibatch step) one by one.

    python benchmarks/training_throughput.py [--sizes 50 256] [--periods 0.02 0.1] [--rounds 3] [--threads 1]
    python benchmarks/training_throughput.py --isolate
    python benchmarks/training_throughput.py --components [--threads 1]

``--components`` splits (d)'s batch step at N = 50 into what each part of the loop costs above
physics (timers wrapped around the methods that do each part; nested parts are subtracted).
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from pathlib import Path

import numpy as np
import torch
from mujoco.batch import Batch
from tensordict import TensorDict
from torchrl.collectors import Collector
from torchrl.data import Bounded, Composite, Unbounded
from torchrl.envs import EnvBase, Transform, TransformedEnv
from torchrl.envs.utils import step_mdp

from mol_torchrl.cli import first_paragraph
from mol_torchrl.collectors.curriculum_collector import CurriculumCollector
from mol_torchrl.curriculum import NSGA2Curriculum
from mol_torchrl.envs import OBSERVATION_DIM, QuadrupedConfig, QuadrupedEnv
from mol_torchrl.ppo import collection_policy, make_actor_critic, make_loss
from mol_torchrl.run import Config, PPOSettings, build, make_env, rollout_record
from mol_torchrl.task import CommandSpace

ROOT = Path(__file__).resolve().parents[1]

try:
    from benchmarks.report import write_section
except ImportError:  # run as a script from the repository root
    from report import write_section

STEPS = 400
CEILING = "(d) ceiling: (a') + (d)'s PPO update"
RAW, REPLAY = "(a) raw mujoco.batch, random targets", "(a') raw mujoco.batch, (d)'s actions replayed"


def action_table(n: int) -> torch.Tensor:
    return torch.rand(64, n, 12, generator=torch.Generator().manual_seed(0)) * 2 - 1


class Raw:
    """(a): the env's model in a bare Batch on the ladder's cores, random targets, restarted per
    episode; with ``replay`` (a'): the targets of another layer's latest rollout, its envs
    restarted where that rollout's episodes ended."""

    def __init__(self, n: int, period: float, threads: int, replay: Training | None = None):
        env = QuadrupedEnv(n, seed=0, config=QuadrupedConfig(control_period=period))
        env.reset()
        q = self.quadruped = env.quadruped
        self.substeps, self.action_scale = env.sim.substeps, env.config.action_scale
        self.batch = Batch(q.mj, n, threads or os.cpu_count())
        self.start = (env.sim.qpos.copy(), env.sim.qvel.copy())
        self.qpos, self.qvel, self.ctrl = self.batch.bind("qpos"), self.batch.bind("qvel"), self.batch.bind("ctrl")
        self.targets = np.clip(q.stand + 0.5 * action_table(n).numpy(), q.ctrl_low, q.ctrl_high)
        self.replay = replay
        self.physics_seconds = 0.0

    def rollout(self) -> None:
        self.qpos[:], self.qvel[:] = self.start
        self.batch.forward()
        targets, ends = self.targets, None
        if self.replay is not None:  # the env's own targets from its applied actions (clipped, dead zone)
            batch, q = self.replay.last_batch, self.quadruped
            applied = batch["next", "applied_action"].numpy().transpose(1, 0, 2)  # [T, N, 12]
            targets = np.clip(q.stand + self.action_scale * applied, q.ctrl_low, q.ctrl_high)
            ends = batch["next", "done"].numpy()[..., 0].T  # [T, N]
        for t in range(STEPS):
            self.ctrl[:, self.quadruped.act_idx] = targets[t % len(targets)]
            tick = time.perf_counter()
            self.batch.step(nstep=self.substeps)
            self.physics_seconds += time.perf_counter() - tick
            if ends is not None and ends[t].any():  # where the replayed episode ended: a fresh start
                ids = np.flatnonzero(ends[t])
                self.qpos[ids], self.qvel[ids] = self.start[0][ids], self.start[1][ids]
                self.batch.forward(ids=ids)


def reset_share(batch: TensorDict) -> float:
    """The share of a rollout's batch steps [N, T] at which some env ended its episode (and so
    TorchRL's partial reset ran): what resets cost a layer is this times a reset's cost."""
    if batch.ndim != 2:
        raise ValueError(f"batch_size={tuple(batch.batch_size)}; expected [num_envs, steps].")
    done = batch["next", "done"].reshape(*batch.batch_size)
    return float(done.any(0).float().mean())


class EnvRollout:
    """(b): the env and its task transform, as users compose them, under a random policy."""

    def __init__(self, cfg: Config, n: int):
        self.env = make_env(cfg, n, seed=0)
        table, step = action_table(n), iter(range(10**9))
        self.policy = lambda td: td.set("action", table[next(step) % 64])

    @property
    def physics_seconds(self) -> float:
        return self.env.base_env.physics_seconds

    def rollout(self) -> TensorDict:
        return self.env.rollout(STEPS, self.policy, break_when_any_done=False)


class Collection:
    """(c): the curriculum's TorchRL collector with the recipe's actor, one rollout per call."""

    def __init__(self, cfg: Config, n: int):
        env = make_env(cfg, n, seed=0)
        actor, _, _ = make_actor_critic(env.action_spec, OBSERVATION_DIM)
        collector = CurriculumCollector(env, collection_policy(actor), NSGA2Curriculum(CommandSpace(), n, seed=0),
                                        rollouts_per_generation=cfg.ppo.rollouts_per_generation)
        self.batches = iter(collector)
        self.env = env

    @property
    def physics_seconds(self) -> float:
        return self.env.base_env.physics_seconds

    def rollout(self) -> TensorDict:
        return next(self.batches).batch


class Training:
    """(d): the recipe's loop body: one rollout, its PPO update and its log row per call."""

    def __init__(self, cfg: Config):
        self.run = build(cfg)
        self.rollouts = iter(self.run.collector)
        self.update_seconds = []  # PPO's share of each call: advantages and the epochs of minibatches
        self.rollout()  # warm-up: compiles the PPO step for both minibatch shapes
        self.update_seconds.clear()

    @property
    def physics_seconds(self) -> float:
        return self.run.env.base_env.physics_seconds

    def rollout(self) -> TensorDict:
        run = self.run
        rollout = next(self.rollouts)
        batch = self.last_batch = rollout.batch
        run.norm.update(torch.cat((batch["observation"], batch["command"]), dim=-1))
        mean_reward = float(batch["next", "reward"].mean())
        tick = time.perf_counter()
        losses = run.update(batch)
        self.update_seconds.append(time.perf_counter() - tick)
        rollout_record(run, rollout, 0, mean_reward, losses).row()
        run.progress.rollouts += 1
        return batch


def ladder(n: int, period: float, rounds: int, out: Path, threads: int = 0) -> dict[str, tuple]:
    """Per layer: env steps per second (median over rounds), the share of its wall time inside
    ``Batch.step`` and the share of steps with a reset."""
    cfg = Config.from_flags(num_envs=n, control_period=period, threads=threads, out=str(out / f"n{n}-p{period}"))
    training = Training(cfg)
    layers = {RAW: Raw(n, period, threads), REPLAY: Raw(n, period, threads, replay=training),
              "(b) env + VelocityCommand rollout": EnvRollout(cfg, n),
              "(c) CurriculumCollector + actor": Collection(cfg, n),
              "(d) recipe training iteration": training}
    order = [name for name in layers if name != REPLAY] + [REPLAY]  # (a') replays the (d) rollout just made
    times, physics, resets = ({name: [] for name in layers} for _ in range(3))
    for _ in range(rounds):
        for name in order:
            layer = layers[name]
            tick, before = time.perf_counter(), layer.physics_seconds
            batch = layer.rollout()
            times[name].append(time.perf_counter() - tick)
            physics[name].append(layer.physics_seconds - before)
            if batch is not None:  # (a) has no tensordict, nor resets
                resets[name].append(reset_share(batch))
    rates = {name: (n * STEPS / statistics.median(times[name]),
                    statistics.fmean(p / t for p, t in zip(physics[name], times[name])),
                    statistics.fmean(resets[name]) if resets[name] else None) for name in layers}
    # what (d) would be if everything but its PPO update cost the physics of its own actions: an
    # estimate of how far collection-side work alone could take (d)
    ppo = statistics.median(training.update_seconds)
    rates[CEILING] = (n * STEPS / (statistics.median(times[REPLAY]) + ppo), None, None)
    return rates


def timed(fn, repeats: int = 300) -> float:
    fn()
    tick = time.perf_counter()
    for _ in range(repeats):
        fn()
    return (time.perf_counter() - tick) / repeats * 1e3


class NullEnv(EnvBase):
    """An env with the quadruped's keys and specs that does nothing: what TorchRL's step path
    (EnvBase.step, step_mdp, the rollout loop) costs per batch step, with no physics or task."""

    def __init__(self, n: int):
        super().__init__(batch_size=[n])
        self.observation_spec = Composite(observation=Unbounded((n, OBSERVATION_DIM)), command=Unbounded((n, 3)),
                                          shape=(n,))
        self.action_spec = Bounded(-1.0, 1.0, shape=(n, 12))
        self.reward_spec = Unbounded((n, 1))
        self._out = TensorDict(observation=torch.zeros(n, OBSERVATION_DIM), command=torch.zeros(n, 3),
                               reward=torch.zeros(n, 1), done=torch.zeros(n, 1, dtype=torch.bool),
                               terminated=torch.zeros(n, 1, dtype=torch.bool), batch_size=[n])

    def _reset(self, td=None):
        return self._out.exclude("reward").clone()

    def _step(self, td):
        return self._out.clone()

    def _set_seed(self, seed):
        return seed


class NullResetEnv(EnvBase):
    """A do-nothing env with the real stack's specs (its observation keys, the command among them,
    the done flags and the reward) whose step and reset hand back fixed outputs; wrapped like the real
    env in a ``TransformedEnv`` (with a do-nothing transform), it times what TorchRL's partial-reset
    path costs by itself: ``maybe_reset``, the reset keys, the wrapper's reset, the done checks and
    ``_update_during_reset``'s ``where``."""

    def __init__(self, real):
        super().__init__(batch_size=real.batch_size)
        self.observation_spec = real.observation_spec.clone()
        self.action_spec, self.reward_spec = real.action_spec.clone(), real.reward_spec.clone()
        self.done_spec = real.full_done_spec.clone()
        self._out = real.reset().set("reward", real.reward_spec.zero())

    def _reset(self, td=None):
        # shares the tensors: a partial reset writes into its input, not into this (a full reset
        # would hand these tensors out; the benchmark times partial ones only)
        return self._out.exclude("reward")

    def _step(self, td):
        return self._out.clone()

    def _set_seed(self, seed):
        return seed


def partial_reset_ms(env, done_env: int = 3) -> float:
    """ms a ``maybe_reset`` call of ``env`` takes on a step's output with one env done (net of the
    copy of that output each call needs, since a reset writes into it)."""
    data = env.reset().set("action", env.action_spec.zero())
    after = step_mdp(env.step(data), keep_other=True, exclude_action=False)
    after["done"][done_env] = after["terminated"][done_env] = True
    return timed(lambda: env.maybe_reset(after.clone())) - timed(after.clone)


def isolate() -> str:
    """Components one by one, at the recipe's shapes (50 envs; minibatches of 313 samples)."""
    from tensordict.nn import TensorDictModule

    torch.set_num_threads(1)
    n, b = 50, 313
    actor, critic, _ = make_actor_critic(Bounded(-1.0, 1.0, shape=(n, 12)), OBSERVATION_DIM)
    policy = collection_policy(actor)
    obs = TensorDict(observation=torch.randn(n, OBSERVATION_DIM), command=torch.rand(n, 3), batch_size=[n])
    net = actor.module[0].module
    plain = TensorDictModule(net, in_keys=["observation", "command"], out_keys=["loc", "scale"])
    rows = []
    null, table = NullEnv(n), action_table(n)
    null_policy = lambda td: td.set("action", table[0])  # noqa: E731
    rows.append(("TorchRL EnvBase.rollout of a do-nothing env (50 envs), per step",
                 timed(lambda: null.rollout(STEPS, null_policy, break_when_any_done=False), 5) / STEPS))
    null_collector = Collector(NullEnv(n), null_policy, frames_per_batch=n * STEPS, total_frames=-1,
                               track_traj_ids=False)
    null_batches = iter(null_collector)
    rows.append(("TorchRL Collector over the do-nothing env, per step", timed(lambda: next(null_batches), 5) / STEPS))
    real = make_env(Config.from_flags(threads=1), n, seed=0)
    rows.append(("partial reset, one env of 50 done (maybe_reset): env + VelocityCommand", partial_reset_ms(real)))
    rows.append(("  TorchRL's reset path alone (a do-nothing env with the same keys, in a TransformedEnv)",
                 partial_reset_ms(TransformedEnv(NullResetEnv(real), Transform()))))
    with torch.no_grad():
        rows.append(("actor network alone (nn.Module, 50 rows)",
                     timed(lambda: net(obs["observation"], obs["command"]))))
        rows.append(("  as a tensordict TensorDictModule (2 outputs)", timed(lambda: plain(obs.clone()))))
        rows.append(("  as mol_torchrl KeyModule (2 outputs)", timed(lambda: actor.module[0](obs.clone()))))
        rows.append(("TorchRL ProbabilisticActor (sample + log-prob)", timed(lambda: actor(obs.clone()))))
        rows.append(("mol_torchrl GaussianPolicy (same draws)", timed(lambda: policy(obs.clone()))))
        rows.append(("TensorDict.from_any(tensor), per output", timed(lambda: TensorDict.from_any(obs["command"]))))
    loss = make_loss(actor, critic)
    mb = TensorDict(observation=torch.randn(b, OBSERVATION_DIM), command=torch.rand(b, 3),
                    action=torch.rand(b, 12) * 2 - 1, action_log_prob=torch.randn(b), advantage=torch.randn(b, 1),
                    value_target=torch.randn(b, 1), state_value=torch.randn(b, 1), batch_size=[b])
    terms = loss(mb)
    (terms["loss_objective"] + terms["loss_critic"]).backward()  # gradients for the optimizers to apply
    for fused in (False, True):
        optim = torch.optim.Adam(loss.parameters(), lr=1e-4, fused=fused)
        rows.append((f"Adam step over the 13 parameters, {'fused' if fused else 'default (foreach off on CPU)'}",
                     timed(optim.step)))

    def step(grad_step):
        optim.zero_grad()
        grad_step(mb)
        torch.nn.utils.clip_grad_norm_(loss.parameters(), 1.0)
        optim.step()

    def clip_ppo(td):
        terms = loss(td)
        (terms["loss_objective"] + terms["loss_critic"]).backward()

    def by_hand(td):  # the same loss, written out: what TorchRL's plumbing costs on top
        loc, scale = net(td["observation"], td["command"])
        log_prob = torch.distributions.Normal(loc, scale).log_prob(td["action"]).sum(-1)
        adv = td["advantage"].squeeze(-1)
        adv = (adv - adv.mean()) / adv.std().clamp_min(1e-6)
        ratio = (log_prob - td["action_log_prob"]).exp()
        objective = -torch.min(ratio * adv, ratio.clamp(0.8, 1.2) * adv).mean()
        value = critic.module(td["observation"], td["command"])
        (objective + 0.5 * torch.nn.functional.smooth_l1_loss(value, td["value_target"])).backward()

    rows.append(("PPO minibatch step, ClipPPOLoss, eager", timed(lambda: step(clip_ppo), 100)))
    rows.append(("PPO minibatch step, the same loss by hand, eager", timed(lambda: step(by_hand), 100)))
    def clip_ppo_losses(td):
        terms = loss(td)
        return terms["loss_objective"] + terms["loss_critic"]

    compiled_losses = torch.compile(clip_ppo_losses)

    def compiled(td):  # as PPOUpdate compiles it: the losses (their backward with them), backward() outside
        compiled_losses(td).backward()

    tick = time.perf_counter()
    compiled(mb)
    compile_s = time.perf_counter() - tick
    rows.append((f"PPO minibatch step, ClipPPOLoss, torch.compile (compiles in {compile_s:.0f} s)",
                 timed(lambda: step(compiled), 100)))
    with torch.compiler.set_stance("default", skip_guard_eval_unsafe=True):  # as PPOUpdate runs after warm-up
        rows.append(("  the same, Dynamo's guards skipped (PPOUpdate after its first call)",
                     timed(lambda: step(compiled), 100)))
    flops = 3 * 2 * b * sum(p.numel() for p in (*net.mlp.parameters(), *critic.module.mlp.parameters()) if p.ndim == 2)
    x, w = torch.randn(b, 128), torch.randn(128, 128)  # drawn outside the timing: drawing costs more than the product
    rate = 2 * b * 128 * 128 / (timed(lambda: x @ w, 1000) * 1e-3)
    rows.append((f"  arithmetic floor at this machine's matmul rate ({rate / 1e9:.0f} GFLOP/s on one thread)",
                 flops / rate * 1e3))
    lines = ["| component | ms per call |", "|---|---|"] + [f"| {name} | {ms:.3f} |" for name, ms in rows]
    return "\n".join(lines)


class Timers:
    """Wall time of methods, by label, through wrappers installed on their classes."""

    def __init__(self):
        self.seconds: dict[str, float] = {}
        self._undo = []

    def wrap(self, owner, name: str, label: str) -> None:
        function = owner.__dict__[name]
        seconds = self.seconds

        def timed_call(*args, **kwargs):
            tick = time.perf_counter()
            try:
                return function(*args, **kwargs)
            finally:
                seconds[label] = seconds.get(label, 0.0) + time.perf_counter() - tick

        setattr(owner, name, timed_call)
        self._undo.append((owner, name, function))

    def restore(self) -> None:
        for owner, name, function in reversed(self._undo):
            setattr(owner, name, function)


def components(threads: int, rounds: int, out: Path) -> str:
    """(d)'s batch step at N = 50 split into its parts, ms per batch step (medians over rounds)."""
    from torchrl.envs.common import EnvBase

    from mol_torchrl.envs import FastResetEnv
    from mol_torchrl.envs.physics import QuadrupedSim
    from mol_torchrl.ppo import GaussianPolicy, PPOUpdate
    from mol_torchrl.task import VelocityCommand

    n = 50
    training = Training(Config.from_flags(num_envs=n, threads=threads, out=str(out / "components")))
    timers = Timers()
    parts = [(QuadrupedSim, "_advance", "physics"), (QuadrupedEnv, "_step", "env step"),
             (VelocityCommand, "_step", "task step"), (EnvBase, "step", "EnvBase.step"),
             (FastResetEnv, "maybe_reset", "partial resets"), (EnvBase, "_step_and_maybe_reset", "step and reset"),
             (GaussianPolicy, "forward", "policy"), (Collector, "rollout", "collector rollout"),
             (PPOUpdate, "__call__", "PPO update")]
    for owner, name, label in parts:
        timers.wrap(owner, name, label)
    per_round = []
    try:
        for _ in range(rounds):
            timers.seconds.clear()
            tick = time.perf_counter()
            training.rollout()
            wall = time.perf_counter() - tick
            t = dict(timers.seconds)
            per_round.append({
                "physics (Batch.step)": t["physics"],
                "env step less physics (actions in, output out)": t["env step"] - t["physics"],
                "task transform step (the tracking reward)": t["task step"],
                "TorchRL's step path (EnvBase.step less the env's and the task's)":
                    t["EnvBase.step"] - t["env step"] - t["task step"],
                "partial resets (FastResetEnv.maybe_reset)": t["partial resets"],
                "step_mdp and the rest of step_and_maybe_reset":
                    t["step and reset"] - t["EnvBase.step"] - t["partial resets"],
                "policy (GaussianPolicy)": t["policy"],
                "the Collector's own loop (carrier, stacking)":
                    t["collector rollout"] - t["step and reset"] - t["policy"],
                "PPO update (per rollout, spread over its steps)": t["PPO update"],
                "the rest (curriculum, fitness, norm, log row)": wall - t["collector rollout"] - t["PPO update"],
            })
    finally:
        timers.restore()
    lines = ["| part of a batch step | ms per batch step | share of the wall time |", "|---|---|---|"]
    wall = statistics.median(sum(r.values()) for r in per_round)
    for label in per_round[0]:
        ms = statistics.median(r[label] for r in per_round) / STEPS * 1e3
        lines.append(f"| {label} | {ms:.3f} | {ms / (wall / STEPS * 1e3):.0%} |")
    lines.append(f"| **all** | **{wall / STEPS * 1e3:.3f}** | 100% |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=first_paragraph(__doc__))
    parser.add_argument("--sizes", nargs="+", type=int, default=[50, 256])
    parser.add_argument("--periods", nargs="+", type=float, default=[0.02, 0.1])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--threads", type=int, default=0,
                        help="cores for every layer (the recipe's --threads; 0: all). 1 is how many seeds train "
                             "side by side, one a core; its table goes to its own README section")
    parser.add_argument("--out", default="runs/training_throughput")
    parser.add_argument("--isolate", action="store_true", help="time the components one by one instead")
    parser.add_argument("--no-write", action="store_true", help="print only; leave benchmarks/README.md alone")
    parser.add_argument("--components", action="store_true", help="split (d)'s batch step into its parts instead")
    args = parser.parse_args()
    if args.components:
        text = components(args.threads, args.rounds, Path(args.out))
        print(text)
        if not args.no_write:
            cores = args.threads or os.cpu_count()
            write_section(f"training_components_threads{cores}",
                          f"(d)'s batch step at N = 50, 0.02 s, {cores} thread(s), split into its parts (median of "
                          f"{args.rounds} rollouts; timers wrapped around each part, nested parts subtracted: the "
                          f"wrappers add a few microseconds to each).\n\n" + text)
        return
    if args.isolate:
        text = isolate()
        print(text)
        if not args.no_write:
            write_section("training_throughput_isolated", "Components timed one by one (one thread).\n\n" + text)
        return
    rows = ["| period (s) | N | layer | env steps/s | vs (a) | vs (a') | physics share | steps with a reset |",
            "|---|---|---|---|---|---|---|---|"]
    dash = lambda x, fmt: "-" if x is None else format(x, fmt)  # noqa: E731
    for period in args.periods:
        for n in args.sizes:
            result = ladder(n, period, args.rounds, Path(args.out), args.threads)
            raw, replay = result[RAW][0], result[REPLAY][0]
            for name, (rate, physics, share) in result.items():
                rows.append(f"| {period:g} | {n} | {name} | {rate:,.0f} | {rate / raw:.2f}x | {rate / replay:.2f}x | "
                            f"{dash(physics, '.0%')} | {dash(share, '.2f')} |")
                print(rows[-1], flush=True)
    cores = args.threads or os.cpu_count()
    text = (f"Median of {args.rounds} interleaved rollouts of {STEPS} steps per layer; torch {torch.__version__}, "
            f"{cores} of the machine's {os.cpu_count()} cores for every layer (MuJoCo's pool and PPO); the recipe's "
            f"defaults but N and the period "
            f"(PPO: {PPOSettings.updates_per_rollout} epochs x {PPOSettings.minibatches} minibatches "
            f"per rollout, compiled); physics share: the layer's seconds inside `Batch.step` over its wall time; "
            f"steps with a reset: the share of a rollout's batch steps at which some env's episode ended (each one "
            f"a partial reset; (b)'s random policy and the untrained actor fall often).\n\n" + "\n".join(rows))
    print(text)
    if not args.no_write:  # one section per thread count: the default table stays the all-cores one
        section = "training_throughput" if args.threads == 0 else f"training_throughput_threads{args.threads}"
        write_section(section, text)


if __name__ == "__main__":
    main()

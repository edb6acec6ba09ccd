"""Training throughput: the recipe's layers against MuJoCo's own batched stepping, in one script.

For N envs and a control period, in short interleaved rounds (median of ``--rounds`` rollouts of
400 steps each; a shared machine drifts):
  (a) raw ``mujoco.batch.Batch`` of the env's own model on ``--threads`` cores (all by default),
      fed random position targets (a fixed table of 64, as the env's random actions below),
      restarted from the env's reset state every episode: the physics limit;
  (b) ``TransformedEnv(QuadrupedEnv, VelocityCommand).rollout`` with a random policy (the same
      table of actions, set by a one-line policy: no spec sampling);
  (c) ``CurriculumCollector`` (TorchRL's ``Collector``) with the recipe's actor, NSGA-II;
  (d) the recipe's real training iteration (recipes/ppo_mol.py at its defaults but N and the
      period: collection, curriculum ask/tell and fitness, advantages, U epochs of PPO
      minibatches, the per-rollout log row), after one warm-up iteration (which compiles);
  and an estimated ceiling of (d): (a)'s time plus (d)'s PPO update (timed inside (d)), what (d)
  would be if everything but the update cost (a)'s physics (it leaves out the per-rollout
  bookkeeping, and (a)'s physics is not exactly the env's: an estimate, not a bound).
Env steps per second and the ratio to (a). ``--isolate`` times instead the components named in
benchmarks/README.md (actor paths, TorchRL module outputs, the PPO minibatch step) one by one.

    python benchmarks/training_throughput.py [--sizes 50 256] [--periods 0.02 0.1] [--rounds 3] [--threads 1]
    python benchmarks/training_throughput.py --isolate
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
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

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "recipes"))
sys.path.insert(0, str(ROOT))

import ppo_mol  # noqa: E402

from mol_torchrl.collectors.curriculum_collector import CurriculumCollector  # noqa: E402
from mol_torchrl.curriculum import CommandSpace, NSGA2Curriculum  # noqa: E402
from mol_torchrl.envs import OBSERVATION_DIM, QuadrupedEnv  # noqa: E402
from mol_torchrl.ppo import collection_policy, make_actor_critic, make_loss  # noqa: E402

try:
    from benchmarks.report import write_section
except ImportError:  # run as a script from the repository root
    from report import write_section

STEPS = 400
CEILING = "(d) ceiling: (a) + (d)'s PPO update"


def action_table(n: int) -> torch.Tensor:
    return torch.rand(64, n, 12, generator=torch.Generator().manual_seed(0)) * 2 - 1


class Raw:
    """(a): the env's model in a bare Batch on the ladder's cores, random targets, restarted per episode."""

    def __init__(self, n: int, period: float, threads: int):
        env = QuadrupedEnv(n, seed=0, control_period=period)
        env.reset()
        q = env.quadruped
        self.substeps = env.sim.substeps
        self.batch = Batch(q.mj, n, threads or os.cpu_count())
        self.start = (env.sim.qpos.copy(), env.sim.qvel.copy())
        self.qpos, self.qvel, self.ctrl = self.batch.bind("qpos"), self.batch.bind("qvel"), self.batch.bind("ctrl")
        self.targets = np.clip(q.stand + 0.5 * action_table(n).numpy(), q.ctrl_low, q.ctrl_high)

    def rollout(self) -> None:
        self.qpos[:], self.qvel[:] = self.start
        self.batch.forward()
        for t in range(STEPS):
            self.ctrl[:] = self.targets[t % 64]
            self.batch.step(nstep=self.substeps)


def reset_share(batch: TensorDict) -> float:
    """The share of a rollout's batch steps [N, T] at which some env ended its episode (and so
    TorchRL's partial reset ran): what resets cost a layer is this times a reset's cost."""
    if batch.ndim != 2:
        raise ValueError(f"batch_size={tuple(batch.batch_size)}; expected [num_envs, steps].")
    done = batch["next", "done"].reshape(*batch.batch_size)
    return float(done.any(0).float().mean())


class EnvRollout:
    """(b): the env and its task transform, as users compose them, under a random policy."""

    def __init__(self, cfg: ppo_mol.Config, n: int):
        self.env = ppo_mol.make_env(cfg, n, seed=0)
        table, step = action_table(n), iter(range(10**9))
        self.policy = lambda td: td.set("action", table[next(step) % 64])

    def rollout(self) -> TensorDict:
        return self.env.rollout(STEPS, self.policy, break_when_any_done=False)


class Collection:
    """(c): the curriculum's TorchRL collector with the recipe's actor, one rollout per call."""

    def __init__(self, cfg: ppo_mol.Config, n: int):
        env = ppo_mol.make_env(cfg, n, seed=0)
        actor, _, _ = make_actor_critic(env.action_spec, OBSERVATION_DIM)
        collector = CurriculumCollector(env, collection_policy(actor), NSGA2Curriculum(CommandSpace(), n, seed=0),
                                        rollouts_per_generation=cfg.rollouts_per_generation)
        self.batches = iter(collector)

    def rollout(self) -> TensorDict:
        return next(self.batches).batch


class Training:
    """(d): the recipe's loop body: one rollout, its PPO update and its log row per call."""

    def __init__(self, cfg: ppo_mol.Config):
        self.run = ppo_mol.build(cfg)
        self.rollouts = iter(self.run.collector)
        self.update_seconds = []  # PPO's share of each call: advantages and the epochs of minibatches
        self.rollout()  # warm-up: compiles the PPO step for both minibatch shapes
        self.update_seconds.clear()

    def rollout(self) -> TensorDict:
        run = self.run
        rollout = next(self.rollouts)
        batch = rollout.batch
        run.norm.update(torch.cat((batch["observation"], batch["command"]), dim=-1))
        mean_reward = float(batch["next", "reward"].mean())
        tick = time.perf_counter()
        losses = run.update(batch)
        self.update_seconds.append(time.perf_counter() - tick)
        ppo_mol.rollout_row(run, rollout, 0, mean_reward, losses)
        run.progress.rollouts += 1
        return batch


def ladder(n: int, period: float, rounds: int, out: Path, threads: int = 0) -> dict[str, tuple[float, float | None]]:
    """Per layer: env steps per second (median over rounds) and the share of steps with a reset."""
    cfg = ppo_mol.Config(num_envs=n, control_period=period, threads=threads, out=str(out / f"n{n}-p{period}"))
    layers = {"(a) raw mujoco.batch": Raw(n, period, threads), "(b) env + VelocityCommand rollout": EnvRollout(cfg, n),
              "(c) CurriculumCollector + actor": Collection(cfg, n), "(d) recipe training iteration": Training(cfg)}
    times, resets = {name: [] for name in layers}, {name: [] for name in layers}
    for _ in range(rounds):
        for name, layer in layers.items():
            tick = time.perf_counter()
            batch = layer.rollout()
            times[name].append(time.perf_counter() - tick)
            if batch is not None:  # (a) has no tensordict, nor resets
                resets[name].append(reset_share(batch))
    rates = {name: (n * STEPS / statistics.median(t), statistics.fmean(resets[name]) if resets[name] else None)
             for name, t in times.items()}
    # what (d) would be if everything but its PPO update cost (a)'s physics: an estimate of how
    # far collection-side work alone could take (d)
    ppo = statistics.median(layers["(d) recipe training iteration"].update_seconds)
    rates[CEILING] = (n * STEPS / (statistics.median(times["(a) raw mujoco.batch"]) + ppo), None)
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
    real = ppo_mol.make_env(ppo_mol.Config(threads=1), n, seed=0)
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
    compiled = torch.compile(clip_ppo)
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sizes", nargs="+", type=int, default=[50, 256])
    parser.add_argument("--periods", nargs="+", type=float, default=[0.02, 0.1])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--threads", type=int, default=0,
                        help="cores for every layer (the recipe's --threads; 0: all). 1 is how many seeds train "
                             "side by side, one a core; its table goes to its own README section")
    parser.add_argument("--out", default="runs/training_throughput")
    parser.add_argument("--isolate", action="store_true", help="time the components one by one instead")
    parser.add_argument("--no-write", action="store_true", help="print only; leave benchmarks/README.md alone")
    args = parser.parse_args()
    if args.isolate:
        text = isolate()
        print(text)
        if not args.no_write:
            write_section("training_throughput_isolated", "Components timed one by one (one thread).\n\n" + text)
        return
    rows = ["| period (s) | N | layer | env steps/s | vs (a) | steps with a reset |", "|---|---|---|---|---|---|"]
    for period in args.periods:
        for n in args.sizes:
            result = ladder(n, period, args.rounds, Path(args.out), args.threads)
            raw = result["(a) raw mujoco.batch"][0]
            for name, (rate, share) in result.items():
                rows.append(f"| {period:g} | {n} | {name} | {rate:,.0f} | {rate / raw:.2f}x | "
                            f"{'-' if share is None else f'{share:.2f}'} |")
                print(rows[-1], flush=True)
    cores = args.threads or os.cpu_count()
    text = (f"Median of {args.rounds} interleaved rollouts of {STEPS} steps per layer; torch {torch.__version__}, "
            f"{cores} of the machine's {os.cpu_count()} cores for every layer (MuJoCo's pool and PPO); the recipe's "
            f"defaults but N and the period "
            f"(PPO: {ppo_mol.Config.updates_per_rollout} epochs x {ppo_mol.Config.minibatches} minibatches "
            f"per rollout, compiled); steps with a reset: the share of a rollout's batch steps at which some "
            f"env's episode ended (each one a TorchRL partial reset; (b)'s random policy and the untrained actor "
            f"fall often).\n\n" + "\n".join(rows))
    print(text)
    if not args.no_write:  # one section per thread count: the default table stays the all-cores one
        section = "training_throughput" if args.threads == 0 else f"training_throughput_threads{args.threads}"
        write_section(section, text)


if __name__ == "__main__":
    main()

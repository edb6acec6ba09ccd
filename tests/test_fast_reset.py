"""FastResetEnv: its partial reset gives every key TorchRL's generic path gives, bit for bit, and
leaves every generator where TorchRL's leaves it; it falls back to TorchRL's path for what it
does not know."""

from functools import partial

import numpy as np
import pytest
import torch
from torchrl.collectors import Collector
from torchrl.envs import ParallelEnv, RewardSum, StepCounter, TransformedEnv
from torchrl.envs.utils import check_env_specs

from mol_torchrl.envs import FastResetEnv, QuadrupedConfig, QuadrupedEnv, Robustness
from mol_torchrl.task import CommandSpace, FixedCommands, UniformCommands, VelocityCommand, velocity_command_of
from mol_torchrl.viz import TrackedStates

N = 6


def make_env(fast: bool, source: str = "uniform", seed: int = 0, episode_steps: int = 7, unstable_env: int | None = 1,
             robustness: Robustness | None = None, extra=()):
    """The same env built on the fast path or on TorchRL's; ``unstable_env`` runs at a timestep far
    past stable (its simulation blows up again and again); short episodes and full-range random
    actions make resets frequent (truncations, falls and instabilities together)."""
    config = QuadrupedConfig(episode_steps=episode_steps, robustness=robustness or Robustness())
    base = QuadrupedEnv(N, config=config, seed=seed, nthread=1)
    if unstable_env is not None:
        base.sim.batch.expand("opt.timestep")[unstable_env] = 0.2
    commands = (UniformCommands(CommandSpace(), seed=seed + 1) if source == "uniform"
                else FixedCommands(CommandSpace().sample(N, generator=torch.Generator().manual_seed(seed))))
    env = (FastResetEnv if fast else TransformedEnv)(base, VelocityCommand(commands))
    for transform in extra:
        env.append_transform(transform())
    return env


class RandomPolicy:
    """Full-range uniform actions from its own generator, and a count of its calls carried in a
    key the env never writes (as a recurrent policy's state): TorchRL's partial reset pads such a
    key with 0 in the rows it resets (a reset of every env leaves it as it was)."""

    def __init__(self, seed: int = 0):
        self.generator = torch.Generator().manual_seed(seed)

    def actions(self, batch_size: torch.Size) -> torch.Tensor:
        return torch.rand(*batch_size, 12, generator=self.generator) * 2 - 1

    def __call__(self, td):
        age = td.get("age", torch.zeros(*td.batch_size, 1))
        return td.set("action", self.actions(td.batch_size)).set("age", age + 1)


class SameActionsPolicy(RandomPolicy):
    """RandomPolicy's actions for one env batch, the same in every worker of a ParallelEnv."""

    def actions(self, batch_size: torch.Size) -> torch.Tensor:
        return super().actions(batch_size[1:]).expand(*batch_size, 12).clone()


def assert_same_data(a, b):
    keys = sorted(a.keys(True, True), key=str)
    assert keys == sorted(b.keys(True, True), key=str)
    for key in keys:
        assert torch.equal(a[key], b[key]), key


def assert_same_generators(fast, slow):
    assert fast.base_env.rng_state() == slow.base_env.rng_state()  # the reset noise
    source_f, source_s = velocity_command_of(fast).source, velocity_command_of(slow).source
    if isinstance(source_f, UniformCommands):  # the commands drawn
        assert torch.equal(source_f.generator.get_state(), source_s.generator.get_state())


@pytest.fixture
def generic_resets(monkeypatch):
    """A count of the partial resets that went through TorchRL's generic ``EnvBase.maybe_reset``."""
    from torchrl.envs.common import EnvBase

    calls = []
    generic = EnvBase.maybe_reset

    def counted(self, tensordict):
        calls.append(type(self).__name__)
        return generic(self, tensordict)

    monkeypatch.setattr(EnvBase, "maybe_reset", counted)
    return calls


@pytest.mark.parametrize("source", ["uniform", "fixed"])
def test_rollouts_equal_torchrls_path_key_by_key(source, generic_resets):
    fast, slow = make_env(True, source), make_env(False, source)
    assert fast.fast_reset_applies
    torch.manual_seed(0)
    a = fast.rollout(60, RandomPolicy(), break_when_any_done=False)
    assert generic_resets == []  # every partial reset of the fast env took the fast path
    torch.manual_seed(0)
    b = slow.rollout(60, RandomPolicy(), break_when_any_done=False)
    assert len(generic_resets) == 59  # the plain TransformedEnv took TorchRL's (after every step but the last)
    ends = a["next", "done"].sum()
    assert ends >= 40 and a["next", "terminated"].any() and a["next", "unstable"].sum() >= 2  # every kind of end
    assert_same_data(a, b)
    assert_same_generators(fast, slow)
    assert fast.base_env.unstable_total == slow.base_env.unstable_total > 0
    # the policy's carried key restarted where envs reset while others went on (TorchRL's pad=0)
    assert (a["age"][:, 1:] == 1).sum() > 0


def test_a_step_that_ends_every_episode_equals_torchrls_plain_update(generic_resets):
    """Equal episodes, no instability: every env ends at the same steps, TorchRL's update branch."""
    fast, slow = make_env(True, unstable_env=None), make_env(False, unstable_env=None)
    a = fast.rollout(30, RandomPolicy(), break_when_any_done=False)
    assert generic_resets == []
    b = slow.rollout(30, RandomPolicy(), break_when_any_done=False)
    assert a["next", "done"].squeeze(-1).all(0).sum() >= 4  # steps at which every env ended at once
    assert_same_data(a, b)
    assert (a["age"] == 30).any()  # a reset of every env leaves the policy's key as it was (no pad)


def test_an_ended_episode_keeps_its_final_observation_and_the_next_root_is_the_reset_one():
    env = make_env(True)  # env 1's instabilities put it out of step with the others' 7-step episodes
    td = env.rollout(40, RandomPolicy(), break_when_any_done=False)
    assert "_reset" not in td.keys(True, True)
    done = td["next", "done"].squeeze(-1) & ~td["next", "unstable"].squeeze(-1)  # an unstable env is reset at once
    mixed = [t for t in range(done.shape[1] - 1) if done[:, t].any() and not td["next", "done"][:, t].all()]
    assert mixed, "expected a step where some envs end and others go on"
    t = mixed[0]
    ended, going = int(done[:, t].nonzero()[0]), int((~td["next", "done"][:, t, 0]).nonzero()[0])
    # "next" of the ended episode holds its real final state: the action it applied, not a fresh start's
    assert torch.equal(td["next", "applied_action"][ended, t], td["action"][ended, t].clamp(-1, 1))
    assert td["next", "applied_action"][ended, t].abs().sum() > 0
    # the next root is the reset one: zero last action, not done, a new episode
    assert torch.equal(td["applied_action"][ended, t + 1], torch.zeros(12))
    assert not td["done"][ended, t + 1].any()
    # an env that goes on carries its state from "next" to the root unchanged
    for key in ("observation", "velocity", "joint_pos", "command"):
        assert torch.equal(td["next", key][going, t], td[key][going, t + 1]), key


@pytest.mark.parametrize("source", ["uniform", "fixed"])
def test_collectors_equal_torchrls_path_with_a_reset_at_each_iteration(source):
    batches = {}
    for fast in (True, False):
        env = make_env(fast, source)
        torch.manual_seed(0)
        collector = Collector(env, RandomPolicy(), frames_per_batch=N * 25, total_frames=N * 75,
                              reset_at_each_iter=True, track_traj_ids=False, auto_register_policy_transforms=False)
        batches[fast] = torch.cat(list(collector), dim=0)
        collector.shutdown()
        batches[fast, "env"] = env
    assert batches[True]["next", "done"].sum() >= 40
    assert_same_data(batches[True], batches[False])
    assert_same_generators(batches[True, "env"], batches[False, "env"])


@pytest.mark.parallel
def test_a_parallel_env_of_fast_envs_equals_one_of_torchrls():
    """One ParallelEnv (two spawned workers, each an interpreter that imports torch and MuJoCo)
    whose first worker takes the fast path and second TorchRL's, on the same seeds and actions:
    the two workers' rollouts are equal."""
    env = ParallelEnv(2, [partial(make_env, True, "uniform", 0), partial(make_env, False, "uniform", 0)],
                      mp_start_method="spawn")
    data = env.rollout(30, SameActionsPolicy(), break_when_any_done=False)  # no set_seed: it would seed them apart
    env.close()
    assert data[0]["next", "done"].sum() >= 20
    assert_same_data(data[0], data[1])


@pytest.mark.parametrize("extra", [(StepCounter,), (RewardSum,), (StepCounter, RewardSum)])
def test_unknown_transforms_take_torchrls_path(extra, generic_resets):
    fast, slow = make_env(True, extra=extra), make_env(False, extra=extra)
    assert not fast.fast_reset_applies
    a = fast.rollout(40, RandomPolicy(), break_when_any_done=False)
    assert len(generic_resets) == 39  # after every step but the last
    b = slow.rollout(40, RandomPolicy(), break_when_any_done=False)
    assert_same_data(a, b)


def test_the_fast_path_knows_the_recipes_gait_recorder():
    fast = make_env(True, extra=(partial(TrackedStates, (0, 1)),))
    slow = make_env(False, extra=(partial(TrackedStates, (0, 1)),))
    assert fast.fast_reset_applies
    assert_same_data(fast.rollout(40, RandomPolicy(), break_when_any_done=False),
                     slow.rollout(40, RandomPolicy(), break_when_any_done=False))
    assert np.array_equal(fast.transform[1].take(), slow.transform[1].take())


def test_observation_noise_takes_torchrls_path_and_other_robustness_the_fast_one():
    noisy = make_env(True, robustness=Robustness(observation_noise=1.0))
    assert not noisy.fast_reset_applies
    kwargs = dict(robustness=Robustness(friction=(0.5, 1.5), added_mass=(-0.5, 1.0), push_every=5, push_velocity=0.5))
    fast, slow = make_env(True, **kwargs), make_env(False, **kwargs)
    assert fast.fast_reset_applies
    assert_same_data(fast.rollout(40, RandomPolicy(), break_when_any_done=False),
                     slow.rollout(40, RandomPolicy(), break_when_any_done=False))
    assert_same_generators(fast, slow)


def test_specs_hold_when_every_step_ends_an_episode():
    env = make_env(True, episode_steps=2, unstable_env=None)
    check_env_specs(env, break_when_any_done="both")


MULTI_SYNC = '''
from functools import partial
from torchrl.collectors import MultiSyncCollector
from torchrl.weight_update import SharedMemWeightSyncScheme
from mol_torchrl.envs import OBSERVATION_DIM, FastResetEnv, QuadrupedEnv
from mol_torchrl.ppo import collection_policy, make_actor_critic
from mol_torchrl.task import VelocityCommand

def make_env(seed):
    return FastResetEnv(QuadrupedEnv(4, seed=seed, episode_steps=10, nthread=1), VelocityCommand())

if __name__ == "__main__":
    actor, _, _ = make_actor_critic(make_env(0).action_spec, OBSERVATION_DIM)
    scheme = SharedMemWeightSyncScheme()  # our own, to shut down while the interpreter still starts threads
    collector = MultiSyncCollector([partial(make_env, 0), partial(make_env, 1)], collection_policy(actor),
                                   frames_per_batch=80, total_frames=160, weight_sync_schemes={"policy": scheme})
    dones = sum(int(batch["next", "done"].sum()) for batch in collector)
    collector.shutdown()
    scheme.shutdown()
    print("dones", dones)
'''


@pytest.mark.parallel
def test_a_multi_sync_collector_of_fast_envs_collects_and_exits_promptly(tmp_path):
    """TorchRL 0.14.1's MultiSyncCollector creates a SharedMemWeightSyncScheme of its own, which it
    does not shut down; its __del__ at interpreter exit then waits forever on a thread that can no
    longer start. A scheme passed in and shut down after the collector exits at once."""
    import subprocess
    import sys
    import time

    script = tmp_path / "multi_sync.py"
    script.write_text(MULTI_SYNC)
    tick = time.perf_counter()
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=240)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "dones 16" in done.stdout  # 2 workers x 4 envs, 10-step episodes, 20 steps each
    assert time.perf_counter() - tick < 120

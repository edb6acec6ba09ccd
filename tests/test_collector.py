"""CurriculumCollector: a generation's rollouts, the fitness told after its last, and each
rollout's results for a curriculum that counts rollouts (adr+episodes)."""

import torch

from mol_torchrl.collectors import CurriculumCollector
from mol_torchrl.collectors.curriculum_collector import rollout_positive
from mol_torchrl.curriculum import ADRCurriculum, RandomCurriculum
from mol_torchrl.envs import OBSERVATION_DIM, FastResetEnv, QuadrupedConfig, QuadrupedEnv
from mol_torchrl.ppo import collection_policy, make_actor_critic
from mol_torchrl.task import CommandSpace, VelocityCommand


def collect(curriculum, rollouts=3):
    env = FastResetEnv(QuadrupedEnv(4, seed=0, nthread=1, config=QuadrupedConfig(episode_steps=15)), VelocityCommand())
    torch.manual_seed(0)
    actor, _, _ = make_actor_critic(env.action_spec, OBSERVATION_DIM)
    collector = CurriculumCollector(env, collection_policy(actor), curriculum, rollouts_per_generation=rollouts,
                                    total_rollouts=2 * rollouts)
    out = list(collector)
    collector.shutdown()
    return out


def test_a_curriculum_that_counts_rollouts_is_told_each_rollouts_positive_reward():
    adr = ADRCurriculum(CommandSpace(), 4, per_rollout=True, seed=0)
    rollouts = collect(adr)
    told = rollouts[2].fitness
    assert told["rollout_positive"].shape == (4, 3)
    for index in range(3):  # column k is rollout k's per-command mean positive reward, in order
        expected = rollout_positive(rollouts[index].batch, VelocityCommand().reward_config)
        assert torch.allclose(told["rollout_positive"][:, index], expected)
    assert torch.equal(told["rollout_positive"][:, -1], told["positive"])  # the last is the one told as fitness
    assert rollouts[5].fitness["rollout_positive"].shape == (4, 3)  # a new generation starts a new list


def test_other_curricula_are_told_one_result_per_generation():
    rollouts = collect(RandomCurriculum(CommandSpace(), 4, seed=0))
    assert "rollout_positive" not in rollouts[2].fitness.keys() and rollouts[1].fitness is None

"""Invalid component inputs are refused with a message or contained and counted: nothing invalid
reaches a curriculum's state or a checkpoint."""

import pytest
import torch
from tensordict import TensorDict

from mol_torchrl.collectors import rollout_fitness
from mol_torchrl.curriculum import MOEADCurriculum, NSGA2Curriculum, ObjectiveSpace, RandomCurriculum
from mol_torchrl.task import CommandSpace, TrackingRewardConfig

SPACE = CommandSpace()


def test_a_curriculum_refuses_another_algorithms_or_sizes_state():
    nsga2 = NSGA2Curriculum(SPACE, 8, seed=0)
    nsga2.tell(nsga2.ask().set("objectives", torch.rand(8, 4)))
    with pytest.raises(ValueError, match="algorithm 'NSGA2Curriculum'; this curriculum has 'RandomCurriculum'"):
        RandomCurriculum(SPACE, 8, seed=0).load_state_dict(nsga2.state_dict())
    with pytest.raises(ValueError, match="population_size 8; this curriculum has 12"):
        NSGA2Curriculum(SPACE, 12, seed=0).load_state_dict(nsga2.state_dict())
    same = NSGA2Curriculum(SPACE, 8, seed=1)
    same.load_state_dict(nsga2.state_dict())
    assert torch.equal(same.ask()["command"], nsga2.ask()["command"])


@pytest.mark.parametrize("cls", [NSGA2Curriculum, MOEADCurriculum])
def test_tell_refuses_non_finite_objectives_and_a_population_of_the_wrong_size(cls):
    curriculum = cls(SPACE, 8, seed=0)
    asked = curriculum.ask()
    n = asked.shape[0]
    bad = torch.rand(n, 4)
    bad[1, 2] = float("nan")
    with pytest.raises(ValueError, match=r"NaN or inf \(rows \[1\]\)"):
        curriculum.tell(asked.clone().set("objectives", bad))
    with pytest.raises(ValueError, match=f"batch size \\({n - 1},\\); expected \\({n},\\)"):
        curriculum.tell(asked[:-1].clone().set("objectives", torch.rand(n - 1, 4)))
    assert curriculum.generation == 0  # nothing was taken


def test_non_finite_measurements_are_scored_as_achieving_nothing_and_counted():
    """A velocity that is NaN in one step of one env (a diverging simulation no check caught):
    that env's fitness is zero velocity and zero reward, flagged; the others are untouched."""
    n, steps = 3, 10
    velocity = torch.rand(n, steps, 3) - 0.5
    velocity[1, 4, 0] = float("nan")
    nxt = TensorDict(velocity=velocity, batch_size=[n, steps])
    batch = TensorDict(command=torch.full((n, steps, 3), 0.3), next=nxt, batch_size=[n, steps])
    fitness = rollout_fitness(batch, ObjectiveSpace(3, SPACE), TrackingRewardConfig())
    assert fitness["invalid"].tolist() == [False, True, False]
    assert torch.equal(fitness["velocity"][1], torch.zeros(3)) and float(fitness["positive"][1]) == 0.0
    assert torch.isfinite(fitness["objectives"]).all()
    assert torch.allclose(fitness["velocity"][0], velocity[0].mean(0))

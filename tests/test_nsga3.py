"""NSGA-III: normalisation, association and survival against pymoo's own (which minimises: the
objectives negated), the curriculum's bookkeeping by hand, its checkpoint, and the recipe's flag."""

import numpy as np
import pytest
import torch
from pymoo.algorithms.moo.nsga3 import HyperplaneNormalization as PymooNormalization
from pymoo.algorithms.moo.nsga3 import (
    ReferenceDirectionSurvival,
    associate_to_niches,
    get_extreme_points_c,
    get_nadir_point,
)
from pymoo.core.population import Population
from pymoo.core.problem import Problem
from torchrl.checkpoint import Checkpoint

from mol_torchrl.curriculum import (
    HyperplaneNormalization,
    NSGA2Curriculum,
    NSGA3Curriculum,
    Schedule,
    das_dennis,
    fast_non_dominated_sort,
    reference_direction_survival,
)
from mol_torchrl.curriculum.reference_survival import associate, extreme_points, nadir_point
from mol_torchrl.task import CommandSpace

NEVER = Schedule((0.0,), at=(0,))  # no crossover, no mutation: children are copies of their parents


def simplex(n, m, g):
    """n points of the unit simplex (Dirichlet(1)), float64: none dominates another."""
    x = -torch.rand(n, m, generator=g, dtype=torch.float64).log()
    return x / x.sum(-1, keepdim=True)


def test_extreme_points_and_nadir_equal_pymoo_with_every_fallback():
    g = torch.Generator().manual_seed(0)
    for trial in range(30):
        f = torch.rand(40, 4, generator=g, dtype=torch.float64)
        if trial % 3 == 1:
            f = f.round(decimals=1)  # ties and translated values below 1e-3
        ideal = f.amax(0) + 0.1 * torch.rand(4, generator=g, dtype=torch.float64) * (trial % 2)
        previous = None if trial < 10 else f[torch.randperm(40, generator=g)[:4]] + 0.05
        ours = extreme_points(f, ideal, previous)
        theirs = get_extreme_points_c(-f.numpy(), -ideal.numpy(), None if previous is None else -previous.numpy())
        np.testing.assert_array_equal(-ours.numpy(), theirs)

    def both(extremes, ideal, worst, front, population):
        ours = nadir_point(extremes, ideal, worst, front, population)
        theirs = get_nadir_point(-extremes.numpy(), -ideal.numpy(), -worst.numpy(), -front.numpy(),
                                 -population.numpy())
        np.testing.assert_allclose(-ours.numpy(), theirs, rtol=1e-12)
        return ours

    ideal, worst = torch.ones(3, dtype=torch.float64), torch.zeros(3, dtype=torch.float64)
    front, population = torch.full((3,), 0.2, dtype=torch.float64), torch.full((3,), 0.1, dtype=torch.float64)
    plane = torch.tensor([[0.5, 0.9, 0.9], [0.9, 0.5, 0.9], [0.9, 0.9, 0.5]], dtype=torch.float64)
    solved = torch.full((3,), 0.3, dtype=torch.float64)  # translated rows (0.5, 0.1, 0.1), ...: intercepts 0.7
    assert torch.allclose(both(plane, ideal, worst, front, population), solved)
    beyond = both(plane, ideal, torch.tensor([0.5, 0.0, 0.0], dtype=torch.float64), front, population)
    assert float(beyond[0]) == 0.5  # never beyond the worst point seen
    singular = torch.tensor([[0.5, 0.9, 0.9], [0.5, 0.9, 0.9], [0.9, 0.9, 0.5]], dtype=torch.float64)
    assert torch.equal(both(singular, ideal, worst, front, population), front)  # the worst of the front
    negative = torch.tensor([[0.0, 1.0, 1.0], [1.0, 0.0, 1.0], [-1.0, -1.0, 0.0]], dtype=torch.float64)
    assert torch.equal(both(negative, ideal, worst, front, population), front)  # an intercept -1/3
    flat = both(singular, ideal, worst, torch.tensor([1.0, 0.3, 0.3], dtype=torch.float64), population)
    assert flat.tolist() == [0.1, 0.3, 0.3]  # a range <= 1e-6: the worst of the population
    for _ in range(20):  # random planes: solved or not, the same
        e = torch.rand(3, 3, generator=g, dtype=torch.float64)
        both(e, e.amax(0) + 0.01, torch.zeros(3, dtype=torch.float64), e.amin(0), e.amin(0) - 0.1)


def test_normalization_across_generations_equals_pymoo():
    """Ideal, worst, extreme and nadir points kept over eight pools, each updated with its first front,
    equal pymoo's HyperplaneNormalization's."""
    g = torch.Generator().manual_seed(1)
    ours, theirs = HyperplaneNormalization(4), PymooNormalization(4)
    for k in range(8):
        f = torch.rand(60, 4, generator=g, dtype=torch.float64) * (1 + k / 4) - k / 8
        if k == 3:
            f[:, 2] = 0.25  # one flat objective
        front = (fast_non_dominated_sort(f) == 0).nonzero().flatten()
        ours.update(f, front)
        theirs.update(-f.numpy(), nds=front.numpy())
        np.testing.assert_array_equal(-ours.ideal.numpy(), theirs.ideal_point)
        np.testing.assert_array_equal(-ours.worst.numpy(), theirs.worst_point)
        np.testing.assert_array_equal(-ours.extremes.numpy(), theirs.extreme_points)
        np.testing.assert_allclose(-ours.nadir.numpy(), theirs.nadir_point, rtol=1e-12)


def test_association_equals_pymoo():
    g = torch.Generator().manual_seed(2)
    directions = das_dennis(4, 4)
    for _ in range(10):
        f = torch.rand(200, 4, generator=g, dtype=torch.float64)
        ideal, nadir = f.amax(0), f.amin(0) + 0.2 * torch.rand(4, generator=g, dtype=torch.float64)
        nadir[1] = ideal[1]  # a zero range: divides by 1e-12
        niche, distance = associate(f, directions, ideal, nadir, chunk_elements=1000)  # several chunks
        their_niche, their_distance, _ = associate_to_niches(-f.numpy(), directions.numpy(), -ideal.numpy(),
                                                             -nadir.numpy())
        np.testing.assert_array_equal(niche.numpy(), their_niche)
        np.testing.assert_allclose(distance.numpy(), their_distance, rtol=1e-9, atol=1e-9)


def pymoo_survival(f, n, directions, survival, seed):
    """pymoo's survivors (indices into f) and its niche of each."""
    problem = Problem(n_var=1, n_obj=f.shape[1])
    pop = Population.new(F=-f.numpy())
    keep = survival.do(problem, pop, n_survive=n, random_state=np.random.default_rng(seed), return_indices=True)
    return np.array(keep), pop.get("niche")


def test_survival_niche_counts_equal_pymoo_when_the_last_front_is_split():
    """Random pools whose survival splits a front, one survival after another (the normalisation
    kept across them on both sides): the fronts before the split are kept whole on both sides, and
    each survivor's niche is pymoo's; which points of the split front survive is random (ties
    between directions, between points of a crowded niche), but its niche counts are not, beyond
    which of the least crowded directions the last pass picks: the counts, sorted, equal pymoo's,
    and no direction's count differs by more than one."""
    g = torch.Generator().manual_seed(3)
    directions = das_dennis(4, 4)  # 35
    ours_norm, survival = HyperplaneNormalization(4), ReferenceDirectionSurvival(directions.numpy())
    splits_with_earlier_fronts = 0
    for k in range(12):
        f = torch.rand(100, 4, generator=g, dtype=torch.float64) if k % 2 else simplex(100, 4, g)
        keep, ranks, niche = reference_direction_survival(f, 50, directions, ours_norm, g)
        their_keep, their_niche = pymoo_survival(f, 50, directions, survival, seed=k)
        assert keep.unique().numel() == 50 and len(set(their_keep.tolist())) == 50
        last = int(ranks[keep].max())
        assert (ranks <= last).sum() > 50  # the last front was split
        splits_with_earlier_fronts += last > 0
        assert set(keep[ranks[keep] < last].tolist()) == set(np.flatnonzero(ranks.numpy() < last).tolist())
        assert set(their_keep[ranks.numpy()[their_keep] < last].tolist()) == set(keep[ranks[keep] < last].tolist())
        taking_part = (ranks <= last).numpy()
        np.testing.assert_array_equal(niche.numpy()[taking_part], their_niche[taking_part])
        ours_count = torch.bincount(niche[keep], minlength=35).numpy()
        their_count = np.bincount(their_niche[their_keep].astype(int), minlength=35)
        np.testing.assert_array_equal(np.sort(ours_count), np.sort(their_count))
        assert np.abs(ours_count - their_count).max() <= 1
    assert splits_with_earlier_fronts >= 4  # the uniform pools: the split front follows whole ones


def test_survival_equals_pymoo_where_it_is_deterministic():
    """(1) the fronts fit exactly: every point of the first fronts survives; (2) one front, two
    points near each of the 35 directions, 35 survivors: each direction keeps its closer point.
    Both sides, whatever their random state, keep the same points."""
    g = torch.Generator().manual_seed(4)
    directions = das_dennis(4, 4)
    for k in range(5):
        f = torch.rand(100, 4, generator=g, dtype=torch.float64)
        ranks = fast_non_dominated_sort(f)
        n = int((ranks <= 1).sum())
        keep, _, _ = reference_direction_survival(f, n, directions, HyperplaneNormalization(4), g)
        their_keep, _ = pymoo_survival(f, n, directions, ReferenceDirectionSurvival(directions.numpy()), seed=k)
        assert set(keep.tolist()) == set(their_keep.tolist()) == set((ranks <= 1).nonzero().flatten().tolist())
    for k in range(5):
        noise = 0.02 * torch.randn(70, 4, generator=g, dtype=torch.float64)
        f = -(directions.repeat(2, 1) + noise - noise.mean(-1, keepdim=True))  # on sum(-f) = 1: one front
        norm = HyperplaneNormalization(4)
        keep, ranks, niche = reference_direction_survival(f, 35, directions, norm, torch.Generator().manual_seed(k))
        assert int(ranks.max()) == 0 and torch.bincount(niche, minlength=35).tolist() == [2] * 35  # as built
        _, distance = associate(f, directions, norm.ideal, norm.nadir)
        closer = torch.where(distance[:35] <= distance[35:], torch.arange(35), torch.arange(35, 70))
        their_keep, _ = pymoo_survival(f, 35, directions, ReferenceDirectionSurvival(directions.numpy()), seed=k)
        assert set(keep.tolist()) == set(their_keep.tolist()) == set(closer.tolist())


def test_ask_and_tell_by_hand():
    """Two objectives, four commands, four directions (3 partitions: (1, 0), (2/3, 1/3), (1/3, 2/3),
    (0, 1), at 0, 27, 63 and 90 degrees); no crossover or mutation, so children copy parents.

    Generation 0 (told A, B, C, D) keeps all four: ranks 0, 0, 0, 1 (C dominates D); ideal (1, 1),
    worst (0, 0), extreme points B (objective 0's axis: translated (1, 0)) and A; intercepts 1, nadir
    (0, 0); normalised A (0, 1), B (1, 0), C (0.4, 0.6) at 56 degrees, D (0.95, 0.6) at 32: niches
    3, 0, 2, 1.
    Generation 1 tells E, F, G, H: fronts {C, E, F}, {A, B, D}, {H}, {G}; ideal (1.1, 1.1), extreme
    points F and E, intercepts 1.05, nadir (0.05, 0.05); the first front's niches 2, 3, 0 leave
    direction 1 empty, and D (normalised (1, 0.67), 34 degrees) is the one of {A, B, D} in it: C, E,
    F, D survive, the parents a generation older."""
    c = NSGA3Curriculum(CommandSpace(), 4, num_objectives=2, crossover=NEVER, mutation=NEVER, strength=NEVER,
                        seed=0)
    assert c.partitions == 3 and torch.allclose(c.reference_directions[:, 0], torch.tensor([1, 2 / 3, 1 / 3, 0.0],
                                                                                          dtype=torch.float64))
    first = c.ask()
    assert torch.equal(c.ask()["command"], first["command"])  # the same until told
    told = [[1.0, 0.0], [0.0, 1.0], [0.6, 0.4], [0.05, 0.4]]  # A, B, C, D
    first["objectives"] = torch.tensor(told)
    c.tell(first)
    pop = c.population()
    assert sorted(pop.keys()) == ["age", "command", "generation", "niche", "objectives", "rank"]
    assert torch.equal(pop["command"], first["command"]) and pop["rank"].tolist() == [0, 0, 0, 1]
    assert pop["niche"].tolist() == [3, 0, 2, 1] and pop["age"].tolist() == [0] * 4
    assert pop["generation"].tolist() == [0] * 4
    norm = c.normalization
    assert norm.ideal.tolist() == [1.0, 1.0] and norm.worst.tolist() == [0.0, 0.0]
    assert norm.extremes.tolist() == [[0.0, 1.0], [1.0, 0.0]] and norm.nadir.tolist() == [0.0, 0.0]

    second = c.ask()
    assert second["generation"].tolist() == [1] * 4
    copied = (second["command"][:, None] == first["command"][None]).all(-1)  # [child, parent]
    assert (copied.sum(1) >= 1).all()  # every child a parent's copy
    second["objectives"] = torch.tensor([[1.1, 0.05], [0.05, 1.1], [0.0, 0.0], [0.01, 0.0]])  # E, F, G, H
    c.tell(second)
    pop = c.population()
    expected = [told[2], [1.1, 0.05], [0.05, 1.1], told[3]]  # C, E, F, D
    assert torch.equal(pop["objectives"], torch.tensor(expected))
    assert torch.equal(pop["command"], torch.cat((first["command"][2:3], second["command"][:2],
                                                  first["command"][3:4])))
    assert pop["rank"].tolist() == [0, 0, 0, 1] and pop["niche"].tolist() == [2, 3, 0, 1]
    assert pop["age"].tolist() == [1, 0, 0, 1] and pop["generation"].tolist() == [0, 1, 1, 0]
    assert norm.ideal.tolist() == pytest.approx([1.1, 1.1]) and norm.worst.tolist() == [0.0, 0.0]
    assert torch.allclose(norm.extremes, torch.tensor([[0.05, 1.1], [1.1, 0.05]], dtype=torch.float64))
    assert norm.nadir.tolist() == pytest.approx([0.05, 0.05])
    assert c.generation == 2


def test_parents_are_drawn_at_random_whatever_their_rank():
    """Deb & Jain's random mating: a dominated parent is copied as often as a non-dominated one
    (a tournament on rank, NSGA-II's, would copy the dominated one at most a quarter as often)."""
    n = 2000
    c = NSGA3Curriculum(CommandSpace(), n, crossover=NEVER, mutation=NEVER, strength=NEVER, seed=0)
    pop = c.ask()
    front = simplex(n, 4, torch.Generator().manual_seed(0)).float()
    front[: n // 2] -= 1.0  # half of them a front behind the other half
    pop["objectives"] = front
    c.tell(pop)
    parents = c.population()
    dominated = parents["rank"] > 0
    assert parents["rank"].tolist() == [1] * (n // 2) + [0] * (n // 2)
    children = c.ask()["command"]
    which = (children[:, None] == parents["command"][None]).all(-1).int().argmax(1)
    assert float(dominated[which].float().mean()) == pytest.approx(0.5, abs=0.04)  # sd 0.011


def test_the_default_reference_directions_fit_the_population():
    for n, m, partitions, count in [(50, 4, 4, 35), (56, 4, 5, 56), (55, 4, 4, 35), (3, 4, 1, 4), (100, 2, 99, 100),
                                    (10, 1, 1, 1)]:
        c = NSGA3Curriculum(CommandSpace(), n, num_objectives=m, seed=0)
        assert (c.partitions, c.reference_directions.shape) == (partitions, (count, m)), (n, m)
    assert NSGA3Curriculum(CommandSpace(), 50, partitions=5, seed=0).reference_directions.shape == (56, 4)


def measure(population):
    command = population["command"]
    population["objectives"] = torch.cat((command, -command.sum(-1, keepdim=True)), -1).float()  # a conflict
    return population


def test_checkpoint_round_trip_continues_identically(tmp_path):
    """A restored curriculum (state_dict, and TorchRL's Checkpoint on disk, as the recipe saves it)
    asks what the original asks, survives as it does and keeps the same normalisation; a
    curriculum never told restores too (no extreme points yet); another algorithm's state is refused."""
    a = NSGA3Curriculum(CommandSpace(), 30, seed=3)
    fresh = NSGA3Curriculum(CommandSpace(), 30, seed=9)
    Checkpoint(curriculum=a).save(tmp_path / "untold")
    Checkpoint(curriculum=fresh).load(tmp_path / "untold")
    assert torch.equal(fresh.ask()["command"], a.ask()["command"]) and fresh.normalization.extremes is None
    for _ in range(6):
        a.tell(measure(a.ask()))
    a.ask()  # asked, not told: restored too
    b = NSGA3Curriculum(CommandSpace(), 30, seed=99)
    b.load_state_dict(a.state_dict())
    Checkpoint(curriculum=a).save(tmp_path / "told")
    d = NSGA3Curriculum(CommandSpace(), 30, seed=98)
    Checkpoint(curriculum=d).load(tmp_path / "told")
    for _ in range(4):
        asked = [x.ask() for x in (a, b, d)]
        for x, pop in zip((a, b, d), asked):
            assert torch.equal(pop["command"], asked[0]["command"])
            x.tell(measure(pop))
    for x in (b, d):
        assert x.generation == a.generation == 10
        for key in ("command", "objectives", "rank", "niche", "age", "generation"):
            assert torch.equal(x.population()[key], a.population()[key]), key
        for key, value in a.normalization.state_dict().items():
            assert torch.equal(getattr(x.normalization, key), value), key
    with pytest.raises(ValueError, match="algorithm 'NSGA2Curriculum'"):
        b.load_state_dict(NSGA2Curriculum(CommandSpace(), 30, seed=0).state_dict())


def test_the_recipe_takes_nsga3_with_its_schedules_and_refuses_its_variants(capsys):
    from mol_torchrl.run import parse_config
    from mol_torchrl.run.build import make_curriculum

    cfg = parse_config(["--curriculum", "nsga3", "--num-envs", "20", "--crossover", "0.9,0.5,0.1"])
    c = make_curriculum(cfg, CommandSpace())
    assert isinstance(c, NSGA3Curriculum) and c.population_size == 20 and c.reference_directions.shape == (20, 4)
    assert (c.crossover(0), c.crossover(50), c.crossover(100), c.mutation(0)) == (0.9, 0.5, 0.1, 0.8)
    for label in ("nsga3+magnitude", "nsga3+spread"):
        with pytest.raises(SystemExit):
            parse_config(["--curriculum", label])
        assert "variants apply to the MOL curricula (nsga2, moead) only" in capsys.readouterr().err

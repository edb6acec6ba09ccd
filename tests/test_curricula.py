"""The four curricula behind one interface: ask/tell, checkpoints, errors, and each algorithm's rules."""

import numpy as np
import pytest
import torch
from pymoo.operators.survival.rank_and_crowding.metrics import calc_crowding_distance
from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting
from tensordict import TensorDict

from mol_torchrl.curriculum import (
    CURRICULA,
    ADRCurriculum,
    MOEADCurriculum,
    NSGA2Curriculum,
    ObjectiveSpace,
    Schedule,
    binary_tournament,
    das_dennis,
    gaussian_mutation,
    partitions_for,
    reflect_into,
    tchebycheff,
    uniform_crossover,
)
from mol_torchrl.task import CommandSpace

OBJECTIVES = ObjectiveSpace()


def measure(population, seed=0):
    """A stand-in for training: the robot reaches 70% of each command, better near the middle."""
    command = population["command"]
    velocity = 0.7 * command
    positive = (2.0 - command.norm(dim=-1)).clamp_min(0.0)
    population["objectives"] = OBJECTIVES.fitness(velocity, positive)
    population["positive"] = positive
    population["velocity"] = velocity
    return population


def run(curriculum, generations):
    for _ in range(generations):
        curriculum.tell(measure(curriculum.ask()))
    return curriculum


@pytest.mark.parametrize("name", sorted(CURRICULA))
def test_interface(name):
    c = CURRICULA[name](CommandSpace(), 50, seed=0)
    pop = c.ask()
    n = c.population_size
    assert pop["command"].shape == (n, 3) and (pop["command"].abs() <= 1).all()
    assert torch.equal(c.ask()["command"], pop["command"])  # idempotent until tell
    c.tell(measure(pop))
    assert c.generation == 1
    run(c, 5)
    population = c.population()
    assert population["command"].shape[1] == 3 and population["objectives"].shape[1] == 4
    assert population.shape[0] == n
    assert (population["command"].abs() <= 1 + 1e-6).all()


@pytest.mark.parametrize("name", sorted(CURRICULA))
def test_state_dict_restores_the_next_ask(name):
    a = run(CURRICULA[name](CommandSpace(), 40, seed=3), 7)
    a.ask()  # asked but not told: restored too
    state = a.state_dict()
    b = CURRICULA[name](CommandSpace(), 40, seed=99)
    b.load_state_dict(state)
    assert b.generation == a.generation
    for _ in range(3):
        pa, pb = a.ask(), b.ask()
        assert torch.equal(pa["command"], pb["command"])
        a.tell(measure(pa))
        b.tell(measure(pb))
    assert torch.equal(a.population()["command"], b.population()["command"])
    assert a.diagnostics() == b.diagnostics()


def test_adr_checkpoint_keeps_its_decided_means():
    a = run(ADRCurriculum(CommandSpace(), 40, buffer_size=3, seed=3), 4)
    assert sum(key.startswith("adr_decided_") for key in a.diagnostics()) == 6  # every bound decided
    b = ADRCurriculum(CommandSpace(), 40, buffer_size=3, seed=99)
    b.load_state_dict(a.state_dict())
    assert b.diagnostics() == a.diagnostics()


@pytest.mark.parametrize("name", sorted(CURRICULA))
def test_seeding(name):
    x = run(CURRICULA[name](CommandSpace(), 30, seed=1), 3).ask()["command"]
    y = run(CURRICULA[name](CommandSpace(), 30, seed=1), 3).ask()["command"]
    z = run(CURRICULA[name](CommandSpace(), 30, seed=2), 3).ask()["command"]
    assert torch.equal(x, y) and not torch.equal(x, z)


@pytest.mark.skipif(not torch.cuda.is_available(), reason="no CUDA device on this machine")
@pytest.mark.parametrize("name", sorted(CURRICULA))
def test_cuda_population(name):
    c = run(CURRICULA[name](CommandSpace(), 30, seed=0, device="cuda"), 3)
    assert c.ask()["command"].device.type == "cuda"


@pytest.mark.parametrize("name", sorted(CURRICULA))
@pytest.mark.parametrize("n", [0, -5])
def test_bad_population_size(name, n):
    with pytest.raises(ValueError, match=f"population_size={n}"):
        CURRICULA[name](CommandSpace(), n)


@pytest.mark.parametrize("name", sorted(CURRICULA))
def test_bad_tell(name):
    c = CURRICULA[name](CommandSpace(), 20, seed=0)
    stray = TensorDict(command=torch.zeros(c.population_size, 3), batch_size=[c.population_size])
    with pytest.raises(RuntimeError, match="before ask"):
        c.tell(measure(stray))
    pop = measure(c.ask())
    bad = pop.clone()
    bad["objectives"][3, 1] = float("nan")
    with pytest.raises(ValueError, match="NaN or inf"):
        c.tell(bad)
    bad = pop.clone()
    bad["objectives"] = pop["objectives"][:, :3]
    with pytest.raises(ValueError, match=rf"shape \({c.population_size}, 3\); expected \({c.population_size}, 4\)"):
        c.tell(bad)
    with pytest.raises(ValueError, match="batch size"):
        c.tell(pop[:5])
    c.tell(pop)  # the good one still works


def test_schedule():
    s = Schedule((0.8, 0.6, 0.4), at=(0, 50, 100))
    assert [s(g) for g in (0, 49, 50, 99, 100, 500)] == [0.8, 0.8, 0.6, 0.6, 0.4, 0.4]
    lin = Schedule((0.8, 0.6, 0.4), at=(0, 50, 100), mode="linear")
    assert lin(25) == pytest.approx(0.7) and lin(75) == pytest.approx(0.5) and lin(200) == pytest.approx(0.4)
    with pytest.raises(ValueError, match=r"strictly increasing; got at=\(0, 50, 50\)"):
        Schedule((1, 2, 3), at=(0, 50, 50))
    with pytest.raises(ValueError, match="strictly increasing"):
        Schedule((1, 2, 3), at=(0, 100, 50))
    with pytest.raises(ValueError, match="start at 0"):
        Schedule((1, 2), at=(10, 20))
    with pytest.raises(ValueError, match="one value per generation"):
        Schedule((1, 2), at=(0, 50, 100))


def test_operators():
    g = torch.Generator().manual_seed(0)
    a, b = torch.zeros(1000, 3), torch.ones(1000, 3)
    c1, c2 = uniform_crossover(a, b, 0.0, g)
    assert torch.equal(c1, a) and torch.equal(c2, b)
    c1, c2 = uniform_crossover(a, b, 1.0, g)
    assert torch.equal(c1 + c2, torch.ones_like(a))  # complementary children
    assert 0.45 < float(c1.mean()) < 0.55  # each gene from either parent, half the time
    x = torch.zeros(20000, 3)
    assert torch.equal(gaussian_mutation(x, 0.0, 0.1, torch.ones(3), g), x)
    y = gaussian_mutation(x, 0.8, 0.1, torch.ones(3), g)
    assert float((y != 0).float().mean()) == pytest.approx(0.8, abs=0.02)
    assert float(y[y != 0].std()) == pytest.approx(0.1, rel=0.05)
    space = CommandSpace()
    r = reflect_into(torch.tensor([[1.2, -1.5, 0.3], [5.0, -5.0, 0.0]]), space)
    assert torch.allclose(r, torch.tensor([[0.8, -0.5, 0.3], [1.0, -1.0, 0.0]]))
    rank, crowding = torch.tensor([0, 1, 1, 2]), torch.tensor([0.0, 5.0, 1.0, 9.0])
    winners = binary_tournament(rank, crowding, 4000, g)
    counts = torch.bincount(winners, minlength=4).float() / 4000
    # index 0 wins every tournament it enters (7/16 of them), 3 only against itself (1/16)
    assert float(counts[0]) == pytest.approx(7 / 16, abs=0.03) and float(counts[3]) == pytest.approx(1 / 16, abs=0.02)


def test_nsga2_improves_and_keeps_diversity():
    c = NSGA2Curriculum(CommandSpace(), 50, seed=0)
    first = measure(c.ask())["objectives"].amax(-1).mean()
    run(c, 40)
    pop = c.population()
    assert pop["objectives"].amax(-1).mean() > first
    assert (pop["rank"] >= 0).all() and "age" in pop.keys()
    assert torch.unique(OBJECTIVES.angles(0.7 * pop["command"]).argmin(-1)).numel() == 4  # every objective held


def test_moead_weights_and_tchebycheff():
    assert partitions_for(50, 4) == 5 and das_dennis(5, 4).shape == (56, 4)
    assert das_dennis(4, 4).shape == (35, 4)
    w = das_dennis(5, 4)
    assert torch.allclose(w.sum(-1), torch.ones(56, dtype=torch.float64))
    assert torch.unique(w, dim=0).shape[0] == 56
    c = MOEADCurriculum(CommandSpace(), 50, seed=0)
    assert c.population_size == 56 and c.partitions == 5
    f, ideal = torch.tensor([0.2, 0.5, 0.1, 0.0]), torch.tensor([1.0, 1.0, 1.0, 1.0])
    assert float(tchebycheff(f, torch.tensor([0.25, 0.25, 0.25, 0.25]), ideal)) == pytest.approx(0.25)
    assert float(tchebycheff(f, torch.tensor([0.0, 1.0, 0.0, 0.0]), ideal)) == pytest.approx(0.5)


def test_moead_replaces_only_with_better_solutions_and_tracks_the_ideal_point():
    c = run(MOEADCurriculum(CommandSpace(), 50, seed=0), 1)
    before = c.solutions.clone()
    g_before = tchebycheff(before["objectives"], c.weights, c.ideal)
    pop = measure(c.ask())
    c.tell(pop)
    assert torch.equal(c.ideal, torch.maximum(before["objectives"].amax(0), pop["objectives"].amax(0)))
    g_after = tchebycheff(c.solutions["objectives"], c.weights, c.ideal)
    g_old = tchebycheff(before["objectives"], c.weights, c.ideal)
    assert (g_after <= g_old + 1e-6).all()  # no subproblem got worse
    changed = (c.solutions["command"] != before["command"]).any(-1)
    assert changed.any()
    for j in changed.nonzero().flatten().tolist():  # a replacement is one of this generation's offspring
        assert (pop["command"] == c.solutions["command"][j]).all(-1).any()
    del g_before


def test_survivors_age_is_measured_for_nsga2_and_moead_alike():
    """generation_diagnostics dates MOEA/D's kept solutions by the generation they were simulated
    in (they carry no age), NSGA-II's by their age; a solution kept since generation 0 is 4 old
    after generation 4 was told."""
    from mol_torchrl.diagnostics import generation_diagnostics
    from mol_torchrl.metrics import command_grid

    for curriculum in (MOEADCurriculum(CommandSpace(), 50, seed=0), NSGA2Curriculum(CommandSpace(), 50, seed=0)):
        run(curriculum, 5)  # told generations 0..4
        population = curriculum.population()
        n = population.shape[0]  # MOEA/D's: its number of weight vectors
        batch = TensorDict(command=population["command"][:, None].expand(n, 2, 3),
                           next=TensorDict(terminated=torch.zeros(n, 2, 1, dtype=torch.bool), batch_size=[n, 2]),
                           batch_size=[n, 2])
        d = generation_diagnostics(batch, population, command_grid(), told_generation=4)
        if isinstance(curriculum, MOEADCurriculum):
            expected = (4 - population["generation"]).float()
        else:
            expected = population["age"].float()
        assert d["survivor_age_mean"] == pytest.approx(float(expected.mean())) and d["survivor_age_mean"] > 0
        assert d["survivor_age_max"] == float(expected.max()) <= 4
        # without the told generation MOEA/D's age is unknown: 0, as trials before 2026-12-14 logged
        if isinstance(curriculum, MOEADCurriculum):
            assert generation_diagnostics(batch, population, command_grid())["survivor_age_max"] == 0.0


def test_adr_bounds_move_after_m_boundary_episodes():
    space = CommandSpace()
    c = ADRCurriculum(space, 50, buffer_size=10, delta=0.1, t_low=0.5, t_high=1.5, initial_half_width=0.2, seed=0)
    assert torch.allclose(c.high, torch.full((3,), 0.2)) and torch.allclose(c.low, torch.full((3,), -0.2))

    def tell_all(performance):
        pop = c.ask()
        pop["positive"] = torch.full((pop.shape[0],), performance)
        pop["objectives"] = torch.zeros(pop.shape[0], 4)
        c.tell(pop)
        return pop

    pop = tell_all(2.0)  # good everywhere: bounds whose buffers filled widen
    widened = (c.high > 0.2 + 1e-6) | (c.low < -0.2 - 1e-6)
    counts = torch.stack(
        [((pop["boundary_dim"] == k) & (pop["boundary_side"] == s)).sum() for k in range(3) for s in (0, 1)]
    )
    assert widened.any() and counts.max() >= 10
    for _ in range(100):
        tell_all(2.0)
    assert torch.allclose(c.high, space.high) and torch.allclose(c.low, space.low)  # never past the space
    for _ in range(200):
        tell_all(0.0)  # bad everywhere: back to the initial ranges, never inside them
    assert torch.allclose(c.high, torch.full((3,), 0.2)) and torch.allclose(c.low, torch.full((3,), -0.2))
    for _ in range(5):
        tell_all(1.0)  # between the thresholds: no move
    assert torch.allclose(c.high, torch.full((3,), 0.2))


def test_adr_widens_exactly_after_m_results():
    c = ADRCurriculum(CommandSpace(), 1, buffer_size=3, delta=0.05, p_b=1.0, initial_half_width=0.0, seed=0)
    seen = {}
    for _ in range(200):
        pop = c.ask()
        k, s = int(pop["boundary_dim"][0]), int(pop["boundary_side"][0])
        high_before, low_before = c.high.clone(), c.low.clone()
        pop["positive"], pop["objectives"] = torch.tensor([2.0]), torch.zeros(1, 4)
        c.tell(pop)
        seen[(k, s)] = seen.get((k, s), 0) + 1
        moved = not torch.equal(high_before, c.high) or not torch.equal(low_before, c.low)
        assert moved == (seen[(k, s)] % 3 == 0)


def test_adr_boundary_rate_is_near_p_b():
    c = ADRCurriculum(CommandSpace(), 2000, p_b=0.3, seed=0)
    pop = c.ask()
    boundary = pop["boundary_dim"] >= 0
    assert float(boundary.float().mean()) == pytest.approx(0.3, abs=0.03)
    rows = boundary.nonzero().flatten()
    pinned = pop["command"][rows, pop["boundary_dim"][rows]]
    assert torch.allclose(pinned.abs(), torch.full_like(pinned, 0.1))  # on a bound of the initial range
    # the other dimensions of every command lie inside the current ranges
    assert (pop["command"].abs() <= 0.1 + 1e-6).all()


def test_adr_needs_its_performance():
    c = ADRCurriculum(CommandSpace(), 10, seed=0)
    pop = c.ask()
    pop["objectives"] = torch.zeros(10, 4)
    with pytest.raises(ValueError, match="'positive'"):
        c.tell(pop)


def test_adr_bounds_follow_the_rule_by_hand():
    """After every tell, ADR's ranges equal a hand model of the rule: each boundary result goes to
    its bound's buffer; when it holds m results, their mean >= t_high moves the bound outwards by
    delta (never past the space), <= t_low inwards by delta (never inside the initial range),
    anything between leaves it; the buffer empties. Boundary commands sit on the current bound.
    ``diagnostics()`` reports the bounds and each decided buffer's mean, as the model has them."""
    m, delta, t_low, t_high, half = 4, 0.25, 0.6, 1.2, 0.2
    c = ADRCurriculum(CommandSpace(), 12, buffer_size=m, delta=delta, t_low=t_low, t_high=t_high,
                      initial_half_width=half, seed=0)
    low, high = [-half] * 3, [half] * 3
    buffers = {(k, s): [] for k in range(3) for s in (0, 1)}
    decided = {}
    events = set()
    g = torch.Generator().manual_seed(1)
    for generation in range(60):
        pop = c.ask()
        command, dims, sides = pop["command"], pop["boundary_dim"].tolist(), pop["boundary_side"].tolist()
        assert (command >= torch.tensor(low) - 1e-6).all() and (command <= torch.tensor(high) + 1e-6).all()
        for i, (k, s) in enumerate(zip(dims, sides)):  # a boundary command: on its bound, as it stood at ask
            if k >= 0:
                assert float(command[i, k]) == pytest.approx(high[k] if s == 1 else low[k], abs=1e-6)
        # eighths, exact in float32: good (>= 1.375), then bad (<= 0.5), then anything in [0, 2]
        lo, hi = (11, 17) if generation < 20 else (0, 5) if generation < 40 else (0, 17)
        performance = torch.randint(lo, hi, (12,), generator=g) / 8
        pop["positive"], pop["objectives"] = performance, torch.zeros(12, 4)
        c.tell(pop)
        for i, (k, s) in enumerate(zip(dims, sides)):
            if k < 0:
                continue
            buffers[k, s].append(float(performance[i]))
            if len(buffers[k, s]) < m:
                continue
            mean = sum(buffers[k, s]) / m
            buffers[k, s], decided[k, s] = [], mean
            bounds = high if s == 1 else low
            outwards = 1.0 if s == 1 else -1.0
            if mean >= t_high:
                moved = bounds[k] + outwards * delta
                events.add("widen" if abs(moved) <= 1.0 else "widen, capped at the space")
                bounds[k] = outwards * min(abs(moved), 1.0)
            elif mean <= t_low:
                moved = bounds[k] - outwards * delta
                events.add("narrow" if abs(moved) >= half else "narrow, capped at the initial range")
                bounds[k] = outwards * max(abs(moved), half)
            else:
                events.add("hold")
        assert c.high.tolist() == pytest.approx(high, abs=1e-6), generation
        assert c.low.tolist() == pytest.approx(low, abs=1e-6), generation
        names, sides = ("vx", "vy", "wz"), ("low", "high")
        expected = {f"adr_{sides[s]}_{names[k]}": (low, high)[s][k] for k in range(3) for s in (0, 1)}
        expected.update({f"adr_decided_{sides[s]}_{names[k]}": mean for (k, s), mean in decided.items()})
        assert c.diagnostics() == pytest.approx(expected, abs=1e-6), generation
    assert events == {"widen", "widen, capped at the space", "narrow", "narrow, capped at the initial range", "hold"}


def test_adr_episodes_counts_every_rollout_by_hand():
    """adr+episodes: each boundary command adds its R per-rollout results to its bound's buffer, in
    rollout order; a full buffer decides mid-command and the rest go to the emptied buffer; bounds
    follow the hand model."""
    m, delta, t_low, t_high, half, n, rollouts = 4, 0.05, 0.6, 1.2, 0.1, 12, 3  # eighths / 4: exact means
    c = ADRCurriculum(CommandSpace(), n, buffer_size=m, delta=delta, t_low=t_low, t_high=t_high,
                      initial_half_width=half, per_rollout=True, seed=0)
    assert c.rollout_results
    low, high = [-half] * 3, [half] * 3
    buffers = {(k, s): [] for k in range(3) for s in (0, 1)}
    g = torch.Generator().manual_seed(2)
    moves, peak = 0, 0.0
    for generation in range(40):
        pop = c.ask()
        dims, sides = pop["boundary_dim"].tolist(), pop["boundary_side"].tolist()
        lo, hi = (10, 17) if generation < 25 else (0, 5)  # eighths: good, then bad
        results = torch.randint(lo, hi, (n, rollouts), generator=g) / 8
        pop["rollout_positive"], pop["positive"] = results, results[:, -1]
        pop["objectives"] = torch.zeros(n, 4)
        c.tell(pop)
        for i, (k, s) in enumerate(zip(dims, sides)):
            if k < 0:
                continue
            for r in results[i].tolist():
                buffers[k, s].append(r)
                if len(buffers[k, s]) == m:
                    mean = sum(buffers[k, s]) / m
                    buffers[k, s] = []
                    bounds, outwards = (high, 1.0) if s == 1 else (low, -1.0)
                    before = bounds[k]
                    if mean >= t_high:
                        bounds[k] = outwards * min(abs(bounds[k] + outwards * delta), 1.0)
                    elif mean <= t_low:
                        bounds[k] = outwards * max(abs(bounds[k] - outwards * delta), half)
                    moves += bounds[k] != before
        assert c.high.tolist() == pytest.approx(high, abs=1e-6), generation
        assert c.low.tolist() == pytest.approx(low, abs=1e-6), generation
        assert c.counts.tolist() == [[len(buffers[k, s]) for s in (0, 1)] for k in range(3)], generation
        peak = max(peak, *high)
    assert moves > 20 and peak > 0.5  # it does move within a few dozen generations
    with pytest.raises(ValueError, match="rollout_positive"):
        pop = c.ask()
        pop["positive"], pop["objectives"] = torch.ones(n), torch.zeros(n, 4)
        c.tell(pop)


def test_adr_episodes_is_a_named_variant_with_its_arithmetic():
    from mol_torchrl.curriculum.variants import ADR_VARIANTS, parse_curriculum, variant_options

    assert parse_curriculum("adr+episodes") == ("adr", ["episodes"])
    with pytest.raises(ValueError, match="ADR takes at most one variant"):
        parse_curriculum("adr+magnitude")
    options = variant_options(["episodes"], CommandSpace(), "adr")
    c = ADRCurriculum(CommandSpace(), 50, seed=0, **options)
    assert options == ADR_VARIANTS["episodes"] and c.buffer_size == 50 and c.delta == 0.05
    assert (c.t_low, c.t_high, c.p_b) == (0.6, 1.2, 0.5)  # the paper's ADR's thresholds and p_b
    # the docstring's arithmetic: 25 results a bound a generation, 18 widenings to the edge in 36 generations
    per_generation = 50 * c.p_b / (2 * 3) * 6
    assert per_generation == pytest.approx(25.0)
    widenings = round((1.0 - 0.1) / c.delta)
    assert widenings == 18 and widenings * c.buffer_size / per_generation == pytest.approx(36.0)
    assert not ADRCurriculum(CommandSpace(), 50, seed=0).rollout_results  # the paper's ADR: one per generation


def population_with_fronts(name):
    """Random or ADR after 5 generations told integer-rounded objectives that fall into many fronts."""
    c = CURRICULA[name](CommandSpace(), 20, seed=0)
    g = torch.Generator().manual_seed(0)
    for _ in range(5):
        pop = measure(c.ask())
        pop["objectives"] = (torch.randint(0, 8, (20, 1), generator=g) + 3 * torch.rand(20, 4, generator=g)).round()
        c.tell(pop)
    return c


@pytest.mark.parametrize("name", ["random", "adr"])
def test_random_and_adr_population_is_nsga2_survival_of_the_archive(name):
    """Random's and ADR's population is NSGA-II survival of every command told, against pymoo (which
    minimises: the objectives negated): each member's rank is pymoo's front index in the archive,
    whole fronts are kept in order, and the front that is split keeps its most crowded points
    (pymoo's crowding distance, which each member's crowding equals)."""
    c = population_with_fronts(name)
    archive = c.archive.data
    assert archive.shape == (100,)
    f = archive["objectives"].double().numpy()
    fronts, ranks = NonDominatedSorting().do(-f, return_rank=True)
    assert len(fronts) >= 4 and sum(len(front) for front in fronts[:2]) < 20  # survival has to choose
    crowding = np.empty(100)
    for front in fronts:
        crowding[front] = calc_crowding_distance(-f[front]) if len(front) > 2 else np.inf

    pop = c.population()
    assert pop.shape == (20,)
    matches = (pop["command"][:, None] == archive["command"][None]).all(-1)  # [20, 100]
    assert (matches.sum(1) == 1).all()  # every member is one archived command
    kept = matches.int().argmax(1).numpy()
    assert len(set(kept.tolist())) == 20
    assert torch.equal(pop["objectives"], archive["objectives"][kept])
    assert pop["rank"].tolist() == ranks[kept].tolist()
    np.testing.assert_allclose(pop["crowding"].double().numpy(), crowding[kept], rtol=1e-6)
    split = int(ranks[kept].max())
    assert set(np.flatnonzero(ranks < split).tolist()) <= set(kept.tolist())  # the better fronts, whole
    dropped = np.setdiff1d(fronts[split], kept)
    assert len(dropped) > 0 and crowding[kept][ranks[kept] == split].min() >= crowding[dropped].max()
    assert torch.equal(c.population()["command"], pop["command"])  # looking changes nothing


def test_artifacts_say_what_to_draw_and_only_what_there_is():
    """The paper's NSGA-II, MOEA/D and Random draw nothing beside their population; ADR draws its
    sampling bounds, as they are now (a copy: drawing them cannot move them)."""
    for name in ("nsga2", "moead", "random"):
        assert run(CURRICULA[name](CommandSpace(), 10, seed=0), 2).artifacts() == {}, name
    adr = run(ADRCurriculum(CommandSpace(), 10, seed=0), 2)
    bounds = adr.artifacts()["bounds"]
    assert torch.equal(bounds.low, adr.low) and torch.equal(bounds.high, adr.high)
    bounds.high.add_(1.0)
    assert not torch.equal(bounds.high, adr.high)

"""The named MOL variants: parsing, each one's effect against a hand computation, and that without
them NSGA-II and MOEA/D are the paper's method, draw for draw."""

import math

import pytest
import torch
from scripts import load
from tensordict import TensorDict

from mol_torchrl.curriculum import (
    Learnability,
    LearningProgress,
    MagnitudeFitness,
    MOEADCurriculum,
    NSGA2Curriculum,
    ObjectiveSpace,
    parse_curriculum,
)
from mol_torchrl.curriculum.variants import variant_options
from mol_torchrl.task import CommandSpace

SPACE = CommandSpace()
# the recipe runs of the viewer tests: what they draw is the curriculum's, so no grid evaluation during training
SHORT_SMOKE = ["--preset", "smoke", "--episode-steps", "10", "--eval-every", "0"]


def told(commands, velocity, positive):
    n = len(commands)
    return TensorDict(command=torch.tensor(commands), velocity=torch.tensor(velocity),
                      positive=torch.tensor(positive), batch_size=[n])


def test_labels_parse_and_bad_ones_are_refused():
    assert parse_curriculum("nsga2") == ("nsga2", [])
    assert parse_curriculum("moead+magnitude+immigrants") == ("moead", ["magnitude", "immigrants"])
    assert parse_curriculum("nsga2+magnitude+spread") == ("nsga2", ["magnitude", "spread"])
    for label, message in [("cmaes+magnitude", "'cmaes' is not one of"), ("nsga2+faster", "unknown variant 'faster'"),
                           ("random+magnitude", "MOL curricula"), ("nsga2+magnitude+progress", "at most one fitness"),
                           ("nsga2+immigrants+immigrants", "named twice"),
                           ("nsga2+immigrants+immigrants50", "at most one immigrant share"),
                           ("moead+spread", "change NSGA-II's survival")]:
        with pytest.raises(ValueError, match=message):
            parse_curriculum(label)


def test_magnitude_keeps_the_speed_algorithm_1_projects_away():
    """Same direction, twice the speed: Algorithm 1 scores both alike, the variant twice as high."""
    objective_space = ObjectiveSpace(3, SPACE)
    direction = objective_space.vertices[0].float()  # on vertex 0: closeness 1 there
    slow, fast = 0.3 * direction, 0.6 * direction
    population = told([[0.0, 0.0, 0.0]] * 2, torch.stack((slow, fast)).tolist(), [1.5, 1.5])
    paper = objective_space.fitness(population["velocity"], population["positive"])
    assert torch.allclose(paper[0], paper[1])  # the projection forgets the speed
    variant = MagnitudeFitness(SPACE)(population)
    assert variant[0, 0] == pytest.approx(1.5 * 0.3 / math.sqrt(3), rel=1e-5)
    assert variant[1, 0] == pytest.approx(2 * float(variant[0, 0]), rel=1e-5)


def test_learning_progress_is_the_change_since_the_nearest_earlier_command():
    fitness = LearningProgress(SPACE)
    v = [[0.5, 0.0, 0.0], [0.0, 0.5, 0.0]]
    first = fitness(told([[0.5, 0.0, 0.0], [0.0, 0.5, 0.0]], v, [0.4, 1.2]))
    closeness = ObjectiveSpace(3, SPACE).fitness(torch.tensor(v), torch.ones(2))
    assert torch.allclose(first, closeness * torch.tensor([[0.4], [1.2]]))  # nothing earlier: the reward
    # next generation: near the first command, improved by 0.5; near the second, worse by 0.1
    second = fitness(told([[0.45, 0.05, 0.0], [0.0, 0.6, 0.1]], v, [0.9, 1.1]))
    assert torch.allclose(second, closeness * torch.tensor([[0.5], [0.1]]), atol=1e-6)
    restored = LearningProgress(SPACE)
    restored.load_state_dict(fitness.state_dict())
    probe = told([[0.5, 0.0, 0.0]], [[0.5, 0.0, 0.0]], [1.0])
    assert torch.equal(restored.progress(probe["command"], probe["positive"]),
                       fitness.progress(probe["command"], probe["positive"]))


def test_learnability_peaks_at_half_tracked_commands():
    """4 q (1 - q), q = 1 - |v - c| / |c|: 0 standing still, walking backwards or tracking fully,
    1 at half the command, 0.75 at a quarter; near zero, |v - c| is judged against 0.25. The same
    score of the positive reward (r = positive / 2) would rank standing still at a slow command above
    half-tracking it; this does not."""
    c = [0.6, 0.0, 0.0]
    v = [[0.0, 0.0, 0.0], [-0.6, 0.0, 0.0], [0.6, 0.0, 0.0], [0.3, 0.0, 0.0], [0.15, 0.0, 0.0], [0.45, 0.0, 0.0]]
    fitness = Learnability(SPACE)
    population = told([c] * 6, v, [1.0] * 6)
    expected = torch.tensor([0.0, 0.0, 0.0, 1.0, 0.75, 0.75])
    closeness = ObjectiveSpace(3, SPACE).fitness(torch.tensor(v), torch.ones(6))
    assert torch.allclose(fitness(population), closeness * expected[:, None], atol=1e-6)
    assert torch.allclose(fitness.last, expected, atol=1e-6)
    near_zero = told([[0.05, 0.0, 0.0]], [[0.175, 0.0, 0.0]], [1.0])  # |v - c| = 0.125 = half of 0.25
    fitness(near_zero)
    assert float(fitness.last[0]) == pytest.approx(1.0)
    # a slow command: standing still scores 0 here, half-tracking 1; 4 r (1 - r) of the positive reward the reverse
    from mol_torchrl.task.tracking_reward import TrackingRewardConfig, positive_reward

    slow = torch.tensor([[0.3, 0.0, 0.0]] * 2)
    achieved = torch.tensor([[0.0, 0.0, 0.0], [0.15, 0.0, 0.0]])
    positive = positive_reward(slow, achieved, TrackingRewardConfig()).squeeze(-1)
    r = positive / 2
    assert (4 * r * (1 - r))[0] > 0.9 > (4 * r * (1 - r))[1]
    fitness(told(slow.tolist(), achieved.tolist(), positive.tolist()))
    assert fitness.last.tolist() == pytest.approx([0.0, 1.0])


@pytest.mark.parametrize("cls", [NSGA2Curriculum, MOEADCurriculum])
def test_without_variants_the_paper_method_draw_for_draw(cls):
    """immigrants=0 and no fitness draw nothing extra: same populations as the plain class."""
    g = torch.Generator().manual_seed(1)
    explicit_defaults = dict(fitness=None, immigrants=0.0, **({"spread": False} if cls is NSGA2Curriculum else {}))
    plain, explicit = cls(SPACE, 20, seed=3), cls(SPACE, 20, seed=3, **explicit_defaults)
    for _ in range(4):
        a, b = plain.ask(), explicit.ask()
        assert torch.equal(a["command"], b["command"])
        objectives = torch.rand(a.shape[0], 4, generator=g)
        plain.tell(a.set("objectives", objectives))
        explicit.tell(b.set("objectives", objectives.clone()))


def test_spread_survives_by_the_two_space_crowding():
    """nsga2+spread's survivors are rank_and_crowding's with the pool's commands as decisions (the
    same random tie-breaks), which differ here from the plain NSGA-II's; its first generation is
    the plain one's, draw for draw."""
    from mol_torchrl.curriculum.pareto import rank_and_crowding

    n = 30
    torch.manual_seed(0)
    first, second = (torch.distributions.Dirichlet(torch.ones(4)).sample((n,)).float() for _ in range(2))
    plain = NSGA2Curriculum(SPACE, n, seed=2)
    spread = NSGA2Curriculum(SPACE, n, seed=2, **variant_options(["spread"], SPACE))
    assert spread.spread and not plain.spread
    asked = [c.ask() for c in (plain, spread)]
    assert torch.equal(asked[0]["command"], asked[1]["command"])
    for curriculum, population in zip((plain, spread), asked):
        curriculum.tell(population.set("objectives", first.clone()))
    offspring = [c.ask() for c in (plain, spread)]
    pool = torch.cat((spread.parents["command"], offspring[1]["command"]))
    tie_breaks = torch.Generator()
    tie_breaks.set_state(spread.generator.get_state())
    keep, _, _ = rank_and_crowding(torch.cat((spread.parents["objectives"], second)), n, tie_breaks, decisions=pool)
    for curriculum, population in zip((plain, spread), offspring):
        curriculum.tell(population.set("objectives", second.clone()))
    assert torch.equal(spread.parents["command"], pool[keep])
    assert not torch.equal(plain.parents["command"], spread.parents["command"])


@pytest.mark.parametrize("name, share", [("immigrants", 0.25), ("immigrants50", 0.5)])
def test_immigrants_replace_their_share_of_the_offspring_with_uniform_draws(name, share):
    n = 40
    plain = NSGA2Curriculum(SPACE, n, seed=5)
    variant = NSGA2Curriculum(SPACE, n, seed=5, **variant_options([name], SPACE))
    for curriculum in (plain, variant):
        first = curriculum.ask()
        curriculum.tell(first.set("objectives", torch.rand(n, 4, generator=torch.Generator().manual_seed(9))))
    bred, mixed = plain.ask()["command"], variant.ask()["command"]
    k = round(share * n)
    assert variant.immigrants == share
    assert torch.equal(bred[: n - k], mixed[: n - k])  # the same offspring, then k immigrants
    assert (bred[n - k :] != mixed[n - k :]).any(-1).all()
    assert variant.ask()["immigrant"].tolist() == [False] * (n - k) + [True] * k  # marked for the viewer
    assert "immigrant" not in plain.ask().keys()


@pytest.mark.parametrize("cls", [NSGA2Curriculum, MOEADCurriculum])
def test_marked_immigrants_are_the_uniform_draws_of_bred_generations_only(cls):
    """The first generation (uniform draws all) marks none; from the second on, exactly the commands
    that differ from the plain curriculum's offspring are marked, round(share n) of them. MOEA/D (50
    asked: 56 Das-Dennis weights) places them at random subproblems, not always the last ones (whose
    weights all give objective 0 no weight)."""
    plain, variant = cls(SPACE, 50, seed=3), cls(SPACE, 50, seed=3, immigrants=0.5)
    objectives = torch.rand(variant.population_size, 4, generator=torch.Generator().manual_seed(1))
    first = variant.ask()
    assert not first["immigrant"].any()
    for curriculum in (plain, variant):
        curriculum.tell(curriculum.ask().set("objectives", objectives))
    assert not variant.last_told["immigrant"].any()
    bred, mixed = plain.ask(), variant.ask()
    marked, n = mixed["immigrant"], variant.population_size
    assert int(marked.sum()) == round(0.5 * n)
    assert torch.equal(bred["command"][~marked], mixed["command"][~marked])
    assert (bred["command"][marked] != mixed["command"][marked]).any(-1).all()
    if cls is MOEADCurriculum:
        assert variant.weights[marked, 0].max() > 0


def test_a_fitness_variant_replaces_the_objectives_the_algorithm_selects_on():
    curriculum = NSGA2Curriculum(SPACE, 8, seed=0, **variant_options(["magnitude"], SPACE))
    population = curriculum.ask()
    velocity = torch.rand(8, 3, generator=torch.Generator().manual_seed(2)) - 0.5
    positive = torch.full((8,), 1.2)
    paper = ObjectiveSpace(3, SPACE).fitness(velocity, positive)
    population.update({"velocity": velocity, "positive": positive, "objectives": paper})
    expected = MagnitudeFitness(SPACE)(population)
    assert not torch.allclose(expected, paper)
    curriculum.tell(population)
    kept = curriculum.parents  # all 8 survive the first generation, in survival order
    row = {tuple(c.tolist()): i for i, c in enumerate(population["command"])}
    order = torch.tensor([row[tuple(c.tolist())] for c in kept["command"]])
    assert torch.allclose(kept["objectives"], expected[order])
    assert "fitness" in curriculum.state_dict()


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory):
    """The paper's nsga2 at the viewer tests' settings, recorded once: every variant's negative
    control (its run directory and the recording's entity paths)."""
    from rerun.chunk import RrdReader

    ppo_mol = load("recipes/ppo_mol.py")
    out = tmp_path_factory.mktemp("paper")
    ppo_mol.main([*SHORT_SMOKE, "--rerun", f"save:{out / 'paper.rrd'}", "--out", str(out / "run")])
    return out / "run", {chunk.entity_path for chunk in RrdReader(str(out / "paper.rrd")).stream()}


@pytest.mark.xdist_group("variant_views")  # one worker runs the shared negative control once
@pytest.mark.parametrize("variant", ["magnitude", "progress", "learnability"])
def test_the_viewer_and_a_png_show_what_a_fitness_variant_saw(tmp_path, variant, paper_run):
    """A run of nsga2+VARIANT records, per generation, each told command's factor (magnitude: the
    achieved speed factor, which pulls the projected points inside the unit sphere by exactly that
    much) or learning progress, and writes variant.png; the paper's nsga2 writes neither."""

    import numpy as np
    from rerun.chunk import RrdReader

    ppo_mol = load("recipes/ppo_mol.py")

    recording = tmp_path / "run.rrd"
    ppo_mol.main([*SHORT_SMOKE, "--curriculum", f"nsga2+{variant}",
                  "--rerun", f"save:{recording}", "--out", str(tmp_path / "run")])
    points = {}
    for chunk in RrdReader(str(recording)).stream():
        batch = chunk.to_record_batch()
        for name in ("Points3D:positions", "Points3D:labels"):
            if name in batch.schema.names:
                points.setdefault((chunk.entity_path, name), []).extend(batch.column(name).to_pylist())
    positions = points[(f"/objective_space/{variant}", "Points3D:positions")]
    labels = points[(f"/objective_space/{variant}", "Points3D:labels")]
    assert len(positions) == 3 and all(len(p) == 8 for p in positions)  # smoke: 3 generations of 8
    assert len(points[(f"/command_space/{variant}", "Points3D:positions")]) == 3
    values = np.array([float(label.split()[-1]) for label in labels[-1]])
    norms = np.linalg.norm(np.array(positions[-1]), axis=1)
    if variant == "magnitude":
        assert np.allclose(norms, values, atol=6e-3)  # radius = the speed factor (labels: 2 decimals)
        assert (norms < 1).all()
    else:
        assert np.allclose(norms, 1, atol=1e-4) and (values >= 0).all()  # on the sphere, coloured by the value
        if variant == "learnability":
            assert (values <= 1).all()
    assert (tmp_path / "run" / "variant.png").is_file()
    paper, entities = paper_run
    assert not (paper / "variant.png").exists()
    assert "/objective_space/achieved" in entities  # recorded, but no variant's view
    views = {f"/{space}/{v}" for space in ("objective_space", "command_space")
             for v in ("magnitude", "progress", "learnability")}
    assert not views & entities, views & entities


@pytest.mark.xdist_group("variant_views")
def test_the_viewer_and_a_png_show_an_immigrants_variants_uniform_draws(tmp_path, paper_run):
    """A run of nsga2+immigrants50 records, for each bred generation, its uniform draws (half of 8)
    in command space, and writes immigrants.png; the paper's nsga2 does neither."""

    from rerun.chunk import RrdReader

    ppo_mol = load("recipes/ppo_mol.py")

    recording = tmp_path / "run.rrd"
    ppo_mol.main([*SHORT_SMOKE, "--curriculum", "nsga2+immigrants50",
                  "--rerun", f"save:{recording}", "--out", str(tmp_path / "run")])
    logged = []
    for chunk in RrdReader(str(recording)).stream():
        batch = chunk.to_record_batch()
        if chunk.entity_path == "/command_space/immigrants" and "Points3D:positions" in batch.schema.names:
            logged.extend(batch.column("Points3D:positions").to_pylist())
    assert [len(points) for points in logged] == [0, 4, 4]  # smoke: 3 generations of 8, the first not bred
    assert (tmp_path / "run" / "immigrants.png").is_file()
    paper, entities = paper_run
    assert not (paper / "immigrants.png").exists()
    assert "/command_space/immigrants" not in entities


def test_artifacts_hold_a_fitness_variants_values_and_the_immigrants():
    """Before any tell nothing; after one, a fitness variant's value for each told command (in
    told order) and an immigrants variant's told commands with its mask."""
    magnitude = NSGA2Curriculum(SPACE, 8, seed=0, **variant_options(["magnitude"], SPACE))
    assert magnitude.artifacts() == {}
    population = magnitude.ask()
    velocity = torch.rand(8, 3, generator=torch.Generator().manual_seed(2)) - 0.5
    population.update({"velocity": velocity, "positive": torch.full((8,), 1.2),
                       "objectives": ObjectiveSpace(3, SPACE).fitness(velocity, torch.full((8,), 1.2))})
    magnitude.tell(population)
    variant = magnitude.artifacts()["variant"]
    assert variant.name == "magnitude" and torch.equal(variant.commands, population["command"])
    speed = SPACE.normalize(velocity.double()).norm(dim=-1) / math.sqrt(3)
    assert torch.allclose(variant.values, speed.clamp(max=1.0).float())

    immigrants = NSGA2Curriculum(SPACE, 8, seed=0, **variant_options(["immigrants50"], SPACE))
    for generation in range(2):  # the first generation is all uniform draws, unmarked; the second is bred
        assert "immigrants" not in immigrants.artifacts(), generation
        asked = immigrants.ask()
        v = 0.7 * asked["command"]
        asked.update({"velocity": v, "positive": torch.ones(8),
                      "objectives": ObjectiveSpace(3, SPACE).fitness(v, torch.ones(8))})
        immigrants.tell(asked)
    drawn = immigrants.artifacts()["immigrants"]
    assert torch.equal(drawn.commands, asked["command"]) and torch.equal(drawn.mask, asked["immigrant"])
    assert int(drawn.mask.sum()) == 4

"""The declared family's report: descriptive while cells are missing, the two Holm families once
they are complete (checked by hand), and no pooling across commits not declared equivalent."""

import numpy as np
import pytest

from mol_torchrl.reporting.family import PRIMARY, SECONDARY, A, B, budget_lines, family_report, family_tests, missing
from mol_torchrl.reporting.statistics import holm, probability_of_improvement, welch
from mol_torchrl.reporting.trials import group

FROZEN = "f" * 40
RESAMPLES = 200  # of each bootstrap interval: the report's shape, not its precision
SEEDS = (0, 1, 2)
# MOL clearly better than random in run, clearly worse in limited, level in back; ADR worse everywhere
MEANS = {"random": {"limited": 0.6, "back": 0.9, "run": 0.9}, "nsga2": {"limited": 0.9, "back": 0.9, "run": 0.6},
         "moead": {"limited": 0.9, "back": 0.9, "run": 0.6}, "adr+episodes": {"limited": 1.1, "back": 1.1, "run": 1.1},
         "nsga2+magnitude+immigrants50": {"limited": 0.6, "back": 0.9}}
DECLARED = {(m, sc): SEEDS for m, by in MEANS.items() for sc in by}


def trial(method, scenario, seed, commit=FROZEN, host="h1"):
    value = MEANS[method][scenario] + (0.01, -0.02, 0.015)[seed]
    return {"method": method, "scenario": scenario, "seed": seed,
            "metrics": {PRIMARY: value, SECONDARY: value / 2,
                        "provenance": {"commit": commit, "dirty": False, "hostname": host, "cpu_model": "X"}}}


def all_trials(**changes):
    return [trial(m, sc, s, **changes) for (m, sc), seeds in DECLARED.items() for s in seeds]


def test_a_partial_family_is_descriptive_only():
    trials = [t for t in all_trials() if not (t["method"] == "moead" and t["seed"] == 2)]
    assert missing(trials, DECLARED) == {("moead", sc): [2] for sc in ("limited", "back", "run")}
    text = family_report(trials, DECLARED, FROZEN, resamples=RESAMPLES)
    assert "Partial: 39 of 42 declared trials finished. Descriptive only" in text
    assert "Family A" not in text and "Holm p" not in text
    assert "| moead | run | 2 (3) | 0.595 +- 0.021 |" in text  # 0.61 and 0.58: mean 0.595, sd 0.03 / sqrt(2)
    assert "| moead | run | 2 (3) | 0.595 +- 0.021 | [0.580, 0.610] | fffffff | h1 (X): 0,1 |" in text
    assert "Secondary metric, exploratory (H-population)" in text
    assert "| moead | run | 2 | 0.297 +- 0.011 |" in text  # half the primary's values: 0.305 and 0.29


def test_a_complete_family_runs_both_holm_families_with_their_answers():
    trials = all_trials()
    cells = group(trials)
    rows = family_tests(cells, A)
    assert [(r["method"], r["baseline"], r["scenario"]) for r in rows] == A and len(rows) == 12
    p = [welch([t["metrics"][PRIMARY] for t in cells[(m, sc)]], [t["metrics"][PRIMARY] for t in cells[(b, sc)]])[1]
         for m, b, sc in A]
    assert [r["p"] for r in rows] == pytest.approx(p)
    assert [r["holm"] for r in rows] == pytest.approx(holm(p))
    answers = {(r["method"], r["baseline"], r["scenario"]): r["answer"] for r in rows}
    assert answers[("nsga2", "random", "run")] == "reproduced"  # 0.6 against 0.9, sd 0.018: rejects after Holm
    assert answers[("moead", "random", "limited")] == "contradicted"  # 0.9 against 0.6
    assert answers[("nsga2", "random", "back")] == "not shown"  # the same values: t = 0
    assert all(answers[(m, "adr+episodes", sc)] == "reproduced" for m in ("nsga2", "moead")
               for sc in ("limited", "run"))
    diff = rows[0]["diff"]  # nsga2 - random in limited, by hand: the offsets cancel
    assert diff == pytest.approx(0.3) and rows[0]["low"] < diff < rows[0]["high"]
    b = family_tests(cells, B)
    assert [r["answer"] for r in b] == ["not shown", "not shown"]  # the variant equals random in both
    text = family_report(trials, DECLARED, FROZEN, resamples=RESAMPLES)
    assert "Partial" not in text and "## Family A (Holm over 12)" in text and "## Family B (Holm over 2)" in text
    assert text.count("| reproduced |") == sum(a == "reproduced" for a in answers.values())


def test_trials_of_another_commit_are_pooled_only_where_declared_equivalent():
    trials = all_trials()
    trials[0] = trial(trials[0]["method"], trials[0]["scenario"], trials[0]["seed"], commit="e" * 40)
    with pytest.raises(ValueError, match="not declared equivalent"):
        family_report(trials, DECLARED, FROZEN, resamples=RESAMPLES)
    text = family_report(trials, DECLARED, FROZEN, equivalent={"e" * 40: FROZEN}, resamples=RESAMPLES)
    assert "eeeeeee, fffffff" in text
    moved = all_trials(commit="e" * 40)  # every trial of another commit: refused too, not a silent relabel
    with pytest.raises(ValueError, match="beside the frozen"):
        family_report(moved, DECLARED, FROZEN, resamples=RESAMPLES)
    assert np.isfinite([r["holm"] for r in family_tests(group(moved), A)]).all()


def test_the_report_aggregates_each_method_over_the_scenarios_it_shares_with_random():
    text = family_report(all_trials(), DECLARED, FROZEN, resamples=RESAMPLES)
    rows = {line.split(" | ")[0].strip("| "): line.split(" | ") for line in text.splitlines()
            if line.startswith("| ") and " | limited, back" in line}
    assert set(rows) == set(MEANS) - {"random"}  # the adaptive ADR and the variant too; random is each row's side
    assert rows["nsga2+magnitude+immigrants50"][1] == "limited, back"  # its two scenarios, random's in them
    assert rows["adr+episodes"][1] == "limited, back, run"
    assert rows["adr+episodes"][4].startswith("0.00 [0.00, 0.00]")  # worse than random in every pairing
    # random's IQM over the variant's two scenarios, not its three: the six values 0.61 0.58 0.615 0.91
    # 0.88 0.915, whose middle half (trim 1 of 6 each side, scipy's trim_mean 0.25) is 0.61 0.615 0.88 0.91
    assert rows["nsga2+magnitude+immigrants50"][3].startswith(f"{(0.61 + 0.615 + 0.88 + 0.91) / 4:.3f} [")


def test_the_probability_of_improvement_is_that_of_a_lower_distance():
    from mol_torchrl.reporting.family import _aggregate_rows

    def runs(method, values):
        return [{"method": method, "scenario": "run", "seed": k, "metrics": {PRIMARY: v}} for k, v in enumerate(values)]

    # nsga2's distances below random's in 5 of the 6 pairings (0.7 > 0.65 the one above): P = 5/6;
    # reversed, or as P(higher), it would read 1/6
    cells = group(runs("random", [0.8, 0.9, 0.65]) + runs("nsga2", [0.6, 0.7]))
    (row,) = [line for line in _aggregate_rows(cells, RESAMPLES) if line.startswith("| nsga2 |")]
    assert row.split(" | ")[4].startswith(f"{5 / 6:.2f} [")
    assert probability_of_improvement({"run": [0.6, 0.7]}, {"run": [0.8, 0.9, 0.65]}) == pytest.approx(5 / 6)


def test_the_budget_is_read_from_the_trials_records():
    def record(simulations, generations):
        return {"metrics": {"simulations": simulations, "curriculum_curve": [{}] * generations},
                "config": {"control_period": 0.02, "episode_steps": 400, "schedule_at": "0,50,100"}}

    line, _ = budget_lines([record(20_000, 66), record(20_048, 59)])
    assert "20,000 / 20,048 simulations (the paper's 45,000: 0.44 / 0.45 of it)" in line
    assert "0.02 s control period (the paper's 0.1 s), 8 s episodes (the paper's 40 s)" in line
    assert "59 / 66 generations told the curriculum" in line
    assert "stages at generations 0, 50, 100, of which 0, 50 reached" in line
    assert "of which 0 reached" in budget_lines([record(2_000, 20)])[0]
    assert budget_lines(all_trials()) == []  # records without the fields: nothing stated, nothing guessed


def test_the_rough_design_reports_its_own_metric_baseline_and_family():
    from mol_torchrl.reporting.family import ROUGH

    means = {"terrain-uniform": 1.0, "terrain-levels": 0.8, "nsga3": 0.8, "nsga2": 0.9}
    offsets = (0.01, -0.02, 0.015, 0.0, -0.005)
    trials = [{"method": m, "scenario": "rough", "seed": s,
               "metrics": {ROUGH.primary: v + offsets[s], PRIMARY: 1.0,
                           "provenance": {"commit": FROZEN, "dirty": False, "hostname": "h1", "cpu_model": "X"}}}
              for m, v in means.items() for s in range(5)]
    declared = {(m, "rough"): range(5) for m in means}
    partial = family_report(trials[:-1], declared, FROZEN, resamples=RESAMPLES, design=ROUGH)
    assert partial.startswith("# The rough-terrain comparison") and "Partial: 19 of 20" in partial
    assert "Family R" not in partial and "standing still scores 1.36" in partial
    assert "| terrain-uniform's IQM, same scenarios | P(improvement over terrain-uniform) (95%) |" in partial
    text = family_report(trials, declared, FROZEN, resamples=RESAMPLES, design=ROUGH)
    rows = [line for line in text.splitlines() if line.startswith("| nsga3 | terrain-")]
    # 0.8 against 1.0 (sd 0.014): rejects after Holm; against terrain-levels the same values: t = 0
    assert len(rows) == 2 and rows[0].endswith("| supported |") and rows[1].endswith("| not shown |"), rows
    assert "| nsga2 | rough | 5 (5) | 0.900 +- 0.014 |" in text  # the terrain metric, not the flat grid's 1.0


def test_trials_declared_failed_are_not_waited_for_and_are_named():
    trials = [t for t in all_trials() if not (t["method"] == "moead" and t["seed"] == 2)]
    failed = [("moead", sc, 2) for sc in ("limited", "back", "run")]
    text = family_report(trials, DECLARED, FROZEN, resamples=RESAMPLES, failed=failed)
    assert "Partial" not in text and "## Family A (Holm over 12)" in text  # the tests run, on n = 2 for moead
    assert "Missing (failed three times, never replaced by another seed): moead back seed 2, moead limited seed 2, " \
           "moead run seed 2." in text
    assert "| moead | random | run | 2 vs 3 |" in text
    # an entry twice, one not declared, one that finished after all: counted once, ignored, ignored
    noisy = [*failed, failed[0], ("nsga2", "nominal", 7), ("random", "limited", 1)]
    partial = family_report(trials[1:], DECLARED, FROZEN, resamples=RESAMPLES, failed=noisy)
    assert "Partial: 38 of 42 declared trials finished." in partial  # 42 - 1 waited for - 3 failed
    assert "Missing (failed three times, never replaced by another seed): moead back seed 2, moead limited seed 2, " \
           "moead run seed 2." in partial


def test_unstable_simulations_are_counted_with_what_the_records_cover():
    trials = all_trials()[:3]
    trials[0]["metrics"]["unstable_resets"], trials[1]["metrics"]["unstable_resets"] = 3, 0
    trials[1]["metrics"]["evaluation_unstable_resets"] = {"draws": [1, 0], "curve_env": 2}
    trials[1]["metrics"]["provenance_resumed"] = [{"commit": FROZEN}]
    text = family_report(trials, DECLARED, FROZEN, resamples=RESAMPLES)
    # the two trials that recorded the training count, the one that recorded the evaluations', of 3
    assert "Unstable simulations in training (each env reset and counted): 3 in 1 of 2 trials (at most 3 in one); " \
           "in the final evaluations 1 episodes so ended, in 1 of 1 trials; the training curve's env reset 2 times; " \
           "the evaluations' counts are not in 2 trials' records (their commit predates that count). 1 of 3 trials " \
           "resumed: their training (and training-curve) counts start at their last resume." in text
    assert "Unstable" not in family_report(all_trials()[3:6], DECLARED, FROZEN, resamples=RESAMPLES)  # none recorded


def test_the_rough_report_breaks_the_terrain_set_down_by_tile():
    from mol_torchrl.reporting.family import ROUGH

    def tiles(shift):  # rough ground easy, steps hard; every level 0.1 harder than the one below
        return [{"type": kind, "difficulty": level, "mean_distance": base + 0.3 * level + shift}
                for kind, base in (("rough", 0.5), ("steps", 0.9)) for level in (1 / 3, 2 / 3, 1.0)]

    trials = [{"method": "nsga3", "scenario": "rough", "seed": s,
               "metrics": {ROUGH.primary: 0.8, "terrain_tiles": tiles(0.02 * s),
                           "provenance": {"commit": FROZEN, "dirty": False, "hostname": "h", "cpu_model": "X"}}}
              for s in range(2)]
    text = family_report(trials, {("nsga3", "rough"): range(2)}, FROZEN, resamples=RESAMPLES, design=ROUGH)
    assert "| method | scenario | n | rough | steps | level 0.33 | level 0.67 | level 1.00 |" in text
    # rough over its levels: 0.5 + 0.3 * 2/3 = 0.7 (seed 0), 0.72 (seed 1): 0.710 +- 0.014; level 1/3
    # over the types: (0.6 + 1.0) / 2 = 0.8 and 0.82
    assert "| nsga3 | rough | 2 | 0.710 +- 0.014 | 1.110 +- 0.014 | 0.810 +- 0.014 |" in text
    assert "By tile" not in family_report(all_trials(), DECLARED, FROZEN, resamples=RESAMPLES)  # the family: flat


def test_exploratory_cells_are_shown_labelled_and_never_waited_for():
    from mol_torchrl.reporting.family import ROUGH

    def trial(method, seed, value):
        return {"method": method, "scenario": "rough", "seed": seed,
                "metrics": {ROUGH.primary: value + 0.01 * seed,
                            "provenance": {"commit": FROZEN, "dirty": False, "hostname": "h", "cpu_model": "X"}}}

    declared = {(m, "rough"): range(2) for m in ("terrain-uniform", "terrain-levels", "nsga3")}
    trials = [trial(m, s, v) for m, v in (("terrain-uniform", 1.0), ("terrain-levels", 0.9), ("nsga3", 0.8))
              for s in range(2)] + [trial("nsga2", 0, 0.85)]  # the ablation: 1 of its 2 seeds
    text = family_report(trials, declared, FROZEN, resamples=RESAMPLES, design=ROUGH,
                         exploratory={("nsga2", "rough"): range(2)})
    assert "Partial" not in text and "## Family R (Holm over 2)" in text  # not waiting for nsga2's seed 1
    assert "| nsga2 (exploratory) | rough | 1 (2) | 0.850 |" in text
    assert "| nsga2 (exploratory) | rough | 0.850 [" in text  # its aggregates row, labelled too

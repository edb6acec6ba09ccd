"""recipes/compare.py's aggregation (t-tests, report, figures) on known values. Its trials (a
rerun, the Ray backend, faults) are tested in tests/test_compare_faults.py."""

import json
from pathlib import Path

import numpy as np
import pytest
import torch
from scripts import load

from mol_torchrl.reporting import report, summary, welch_tests
from mol_torchrl.run import upgrade

ROOT = Path(__file__).resolve().parents[1]
compare = load("recipes/compare.py")



def per_seed(trials):
    return {(t["method"], t["seed"]): (t["metrics"]["grid_mean_distance"], t["metrics"]["mean_reward_curve"])
            for t in trials}


def fake(method, scenario, seed, distance):
    return {"method": method, "scenario": scenario, "seed": seed,
            "metrics": {"grid_mean_distance": distance, "population_mean_distance": distance / 2,
                        "quadrant_density": 0.9, "mean_reward_curve": [0.1, 0.2]}}


def test_welch_t_tests_and_error_reduction_by_hand():
    mol = [0.50, 0.52, 0.48, 0.51]
    base = [0.70, 0.74, 0.69, 0.72]
    other = [0.80, 0.90, 0.85, 0.95]  # a worse baseline: the best baseline is random
    trials = [fake("nsga2", "limited", i, d) for i, d in enumerate(mol)] + [
        fake("random", "limited", i, d) for i, d in enumerate(base)] + [
        fake("adr", "limited", i, d) for i, d in enumerate(other)]
    rows = welch_tests(trials)
    assert [(r["baseline"], r["best"]) for r in rows] == [("random", False), ("adr", False), ("random", True)]
    row = rows[0]
    # Welch's t and its Welch-Satterthwaite degrees of freedom, by hand; p from the t distribution
    vx, vy = np.var(mol, ddof=1) / 4, np.var(base, ddof=1) / 4
    t = (np.mean(mol) - np.mean(base)) / np.sqrt(vx + vy)
    df = (vx + vy) ** 2 / (vx**2 / 3 + vy**2 / 3)
    from scipy.stats import t as student

    assert row["t"] == pytest.approx(t) and row["p"] == pytest.approx(2 * student.sf(abs(t), df)) and row["p"] < 0.001
    assert row["reduction"] == pytest.approx((np.mean(base) - np.mean(mol)) / np.mean(base))
    assert rows[2]["p"] == row["p"]  # the best baseline is random's row again
    s = summary(trials)
    assert s[("nsga2", "limited")]["grid_mean_distance"][0] == pytest.approx(np.mean(mol))
    assert s[("nsga2", "limited")]["grid_mean_distance"][1] == pytest.approx(np.std(mol, ddof=1))
    text = report(trials, "Test")
    assert "| limited | nsga2 | random |" in text and "+29%" in text  # (0.7125 - 0.5025) / 0.7125
    assert "| limited | nsga2 | random (best) |" in text


def test_a_test_of_one_seed_against_one_reads_n_a_not_nan():
    """Welch's test needs two runs a side: with one the report says n/a, and keeps the means."""
    text = report([fake("nsga2", "nominal", 0, 0.223), fake("random", "nominal", 0, 0.155)], "Test")
    row = next(line for line in text.splitlines() if line.startswith("| nominal | nsga2 | random | 1 vs 1 |"))
    assert row == "| nominal | nsga2 | random | 1 vs 1 | 0.223 | 0.155 | -44% | n/a | n/a |"
    assert "nan" not in text


def test_variant_labels_reach_the_statistics():
    """A MOL variant (nsga2:P-08-S-10, nsga2+magnitude) is tested against the baselines like its algorithm."""
    trials = [fake(m, "back", i, d + 0.01 * i) for m, d in (("nsga2:P-08-S-10", 0.4), ("nsga2+magnitude", 0.3),
                                                             ("random", 0.6)) for i in range(3)]
    rows = welch_tests(trials)
    assert {(r["mol"], r["baseline"]) for r in rows} == {("nsga2+magnitude", "random"), ("nsga2:P-08-S-10", "random")}


def test_the_report_splits_the_grid_error_and_averages_the_second_half_diagnostics():
    """fast_and_slow splits the 125-grid at |c_xy| = 1 (60 fast commands); the diagnostics are the
    means over the second half of the generations; both reach the report as mean +- std over seeds."""
    from mol_torchrl.metrics import command_grid
    from mol_torchrl.reporting.comparison import fast_and_slow, second_half_mean
    from mol_torchrl.task import CommandSpace

    grid = CommandSpace().grid(5)
    assert torch.equal(grid, command_grid())  # the order the recipe writes grid_distance_per_command in
    speed = grid[:, :2].norm(dim=1)
    metrics = {"grid_distance_per_command": speed.tolist(), "grid_fell_per_command": (speed > 1).tolist(),
               "curriculum_curve": [{"curriculum/grid_coverage": c} for c in (0.9, 0.9, 0.1, 0.3)]}
    split = fast_and_slow(metrics)
    assert split["fast_commands"] == 60 and split["fast_falls"] == 60 and split["slow_falls"] == 0
    assert split["fast_distance"] == pytest.approx(float(speed[speed > 1].mean()))
    assert split["slow_distance"] == pytest.approx(float(speed[speed <= 1].mean())) and split["slow_distance"] <= 1
    assert second_half_mean(metrics, "curriculum/grid_coverage") == pytest.approx(0.2)
    assert np.isnan(second_half_mean(metrics, "curriculum/cxy_q50"))
    with pytest.raises(ValueError, match="has 3 values; expected 125"):
        fast_and_slow({**metrics, "grid_distance_per_command": [0.1, 0.2, 0.3]})
    trials = [fake("random", "limited", seed, 0.6) for seed in (0, 1)]
    for seed, trial in enumerate(trials):
        trial["metrics"].update(metrics, grid_fell_per_command=[seed == 1] * 125)
    moead = fake("moead", "limited", 0, 0.8)  # MOEA/D, from code that logged no age: n/a, not 0
    moead["metrics"].update(metrics, curriculum_curve=[{"curriculum/survivor_age_mean": 0.0,
                                                        "curriculum/survivor_age_max": 0.0}] * 4)
    # Random's archive: measured in one trial (ages of its selection), logged as 0 (not measured) in another
    measured, unmeasured = fake("random", "back", 0, 0.7), fake("random", "back", 1, 0.8)
    for trial, ages in ((measured, (0.0, 5.0, 3.0, 3.0)), (unmeasured, (0.0,) * 4)):
        trial["metrics"].update(metrics, curriculum_curve=[{"curriculum/survivor_age_mean": a,
                                                            "curriculum/survivor_age_max": a} for a in ages])
    # read as compare.py reads metrics.json: through the schema's upgrade (these are schema 1)
    text = report([{**t, "metrics": upgrade(t["metrics"])} for t in (*trials, moead, measured, unmeasured)], "Test")
    assert "## Where the grid error is" in text and "grid distance, \\|c_xy\\| > 1 (60)" in text
    lines = text.splitlines()
    header = next(line for line in lines if line.startswith("| method |") and "falls at" in line)
    table = lines[lines.index(header) + 2:]
    row = next(line for line in table if line.startswith("| random | limited | 2 | "))
    cells = dict(zip(header.split(" | "), row.split(" | ")))
    assert cells["falls at \\|c_xy\\| > 1"] == "30.0 +- 42.4"  # 0 and 60 over the two seeds
    assert cells["falls at \\|c_xy\\| <= 1"] == "32.5 +- 46.0"  # 0 and 65
    assert cells["grid coverage"] == "0.200 +- 0.000"  # the second half's mean
    assert cells["trained \\|c_xy\\| median"] == "n/a"  # not logged by these trials
    moead_row = next(line for line in table if line.startswith("| moead | limited | 1 | "))
    assert moead_row.rstrip(" |").endswith("n/a")  # its survivors' age
    back_row = next(line for line in table if line.startswith("| random | back | 2 | "))
    assert back_row.rstrip(" |").endswith("3.0 +- 0.0 (1)")  # the measured trial's second half only


def test_the_schema_upgrade_drops_what_an_old_record_did_not_measure():
    """Schema 1 with ages 0 throughout: not measured, the age keys go (the record is copied, not
    changed); schema 2 keeps its zeros (it measured them); a newer schema is refused."""
    rows = [{"curriculum/survivor_age_mean": 0.0, "curriculum/survivor_age_max": 0.0, "curriculum/grid_coverage": 0.5}]
    old = {"curriculum_curve": rows}
    assert upgrade(old)["curriculum_curve"] == [{"curriculum/grid_coverage": 0.5}] and old["curriculum_curve"] == rows
    measured = {"curriculum_curve": [{**rows[0], "curriculum/survivor_age_max": 2.0}]}
    assert upgrade(measured) == measured
    assert upgrade({"schema_version": 2, "curriculum_curve": rows})["curriculum_curve"] == rows
    with pytest.raises(ValueError, match="schema version 3; this version reads up to 2"):
        upgrade({"schema_version": 3})


def test_the_report_lists_every_trial_with_its_seed():
    """The per-trial table: one row a trial in (scenario, method, seed) order, its own numbers, n/a
    where a trial logged no per-command grid or no diagnostics."""
    from mol_torchrl.metrics import command_grid

    speed = command_grid()[:, :2].norm(dim=1)
    logged = fake("random", "limited", 1, 0.6)
    logged["metrics"].update(grid_falls=7, grid_distance_per_command=speed.tolist(),
                             grid_fell_per_command=[False] * 125,
                             curriculum_curve=[{"curriculum/cxy_q50": q, "curriculum/grid_coverage": 0.3}
                                               for q in (0.1, 0.1, 0.8, 0.6)])
    bare = fake("nsga2", "limited", 0, 0.9)  # no per-command grid, no curriculum curve
    trials = [logged, bare, fake("adr", "back", 2, 1.1), fake("random", "limited", 0, 0.5)]  # seed 0 after seed 1
    lines = report(trials, "Test").splitlines()
    start = lines.index("## Per trial")
    rows = [line for line in lines[start:] if line.startswith("| ") and not line.startswith("| scenario")]
    assert [row.split(" | ")[:3] for row in rows] == [["| back", "adr", "2"], ["| limited", "nsga2", "0"],
                                                        ["| limited", "random", "0"], ["| limited", "random", "1"]]
    fast = float(speed[speed > 1].mean())
    assert rows[3] == f"| limited | random | 1 | 0.600 | 7 | {fast:.2f} | 0.300 | 0.70 | 0.300 |"
    assert rows[1] == "| limited | nsga2 | 0 | 0.900 | n/a | n/a | 0.450 | n/a | n/a |"
    assert lines[start + 2].startswith("<details>") and "</details>" in lines[start:]


def test_the_speed_profile_groups_the_grid_by_planar_speed(tmp_path):
    """speed_profile: the 125 commands fall in 6 |c_xy| groups; per group, the mean over the group's
    commands, then mean and std over runs; the figure draws a panel per scenario, and is removed
    when no trial logged per-command results (compare.py embeds whatever file is there)."""
    from mol_torchrl.metrics import command_grid
    from mol_torchrl.plots import plt
    from mol_torchrl.reporting.figures import figures, speed_profile

    grid = command_grid()
    speed, yaw = grid[:, :2].norm(dim=1), grid[:, 2].abs()  # every |c_xy| group holds every yaw rate
    runs = []
    for seed, shift in enumerate((0.0, 0.2)):
        run = fake("random", "limited", seed, 0.7)
        run["metrics"].update(grid_distance_per_command=(speed + yaw + shift).tolist(),
                              grid_fell_per_command=[0] * 125)
        runs.append(run)
    levels, mean, std = speed_profile(runs)
    assert levels == pytest.approx([0.0, 0.5, 2**-0.5, 1.0, 1.25**0.5, 2**0.5])
    assert mean == pytest.approx(levels + float(yaw.mean()) + 0.1) and std == pytest.approx(np.full(6, 0.1))
    assert speed_profile([*runs, fake("nsga2", "limited", 0, 0.9)]) is None  # one run without per-command results
    path, adr = tmp_path / "grid_by_speed.png", fake("adr", "back", 0, 1.1)
    for run in (*runs, adr):
        run["metrics"]["simulations"] = 200  # the reward curves' x axis
    profiles = tmp_path / "performance_profiles.png"  # drawn from the same per-command results
    drawn = figures([*runs, adr], tmp_path)
    assert path in drawn and path.stat().st_size > 10_000 and profiles in drawn
    assert plt.imread(path).shape[1] == plt.imread(profiles).shape[1] == 2 * 4 * 120  # 2 panels, 4 in at 120 dpi
    figures([adr], tmp_path)
    assert not path.exists() and not profiles.exists()


def test_the_report_correlates_the_grid_error_with_coverage_per_scenario(tmp_path):
    """Spearman's rho of the final grid distance with the second-half coverage (pooled, and within
    methods) and median |c_xy|, per scenario and over all trials, with exact small-sample p-values;
    a scenario of too few trials, or a constant side, is n/a; the scatter holds each trial's point."""
    from mol_torchrl.reporting.comparison import predictors_table, spearman
    from mol_torchrl.reporting.figures import coverage_points, figures

    def trial(method, scenario, seed, distance, coverage, median):
        t = fake(method, scenario, seed, distance)
        t["metrics"]["curriculum_curve"] = [{"curriculum/grid_coverage": coverage, "curriculum/cxy_q50": median}] * 2
        t["metrics"]["simulations"] = 100
        return t

    # limited, pooled: the method that covers more errs less (coverage ranks 3 4 2 1 against the
    # distance's 1 2 3 4: rho = 1 - 6 * 18 / 60 = -0.8; 8 of the 24 pairings are as extreme);
    # within methods Random's seed that covers more errs more (+1), NSGA-II's less (-1)
    limited = [trial("random", "limited", 0, 0.6, 0.30, 0.3), trial("random", "limited", 1, 0.7, 0.32, 0.1),
               trial("nsga2", "limited", 0, 0.9, 0.13, 0.4), trial("nsga2", "limited", 1, 1.0, 0.10, 0.2)]
    back = [trial("random", "back", 0, 0.8, 0.9, 0.5)]  # one trial: nothing to rank
    lines = predictors_table(limited + back)
    assert lines[0] == ("| scenario | grid coverage: rho (p, trials) | grid coverage within methods: mean rho "
                        "(negative, p) | trained \\|c_xy\\| median: rho (p, trials) |")
    rows = {line.split(" | ")[0].strip("| "): line for line in lines[2:]}
    assert set(rows) == {"back", "limited", "all"}
    assert rows["limited"] == "| limited | -0.80 (p = 0.33, 4) | +0.00 (1 of 2 negative, p = 1) | +0.00 (p = 1, 4) |"
    assert rows["back"] == "| back | n/a | n/a | n/a |"
    # all: back's trial joins the pooled columns (rho -0.6 and +0.1 by hand), not the within-method
    # one (a method and scenario of one trial has no seeds to rank)
    assert rows["all"].startswith("| all | -0.60 (p = ") and "| +0.00 (1 of 2 negative, p = 1) |" in rows["all"]
    assert rows["all"].endswith("| +0.10 (p = 0.95, 5) |")
    assert spearman([1, 2, 3, 4], [0.4, 0.3, 0.2, 0.1]) == (pytest.approx(-1.0), pytest.approx(1 / 12))  # 2 of 24
    assert predictors_table([fake("random", "limited", s, 0.5) for s in range(4)]) == []  # no diagnostics logged
    flat = [trial("random", "run", s, 0.5, 0.1 * s, 0.1 * s) for s in range(4)]  # a constant distance: no rank
    assert "| run | n/a | n/a | n/a |" in predictors_table(limited + flat) and "nan" not in "".join(
        predictors_table(limited + flat))
    noise = [trial("moead", "limited", s, 0.8 + 0.1 * s, 0.2216000016 + 4e-10 * s, 0.2) for s in range(2)]
    assert "| +0.00 (1 of 2 negative, p = 1) |" in predictors_table(limited + noise)[2]  # float32 noise ties
    assert "## What goes with a low grid distance" in report(limited + back, "Test")
    points = coverage_points(limited + back)
    assert points == {("random", "limited"): [(0.30, 0.6), (0.32, 0.7)],
                      ("nsga2", "limited"): [(0.13, 0.9), (0.10, 1.0)], ("random", "back"): [(0.9, 0.8)]}
    scatter = tmp_path / "grid_vs_coverage.png"
    assert scatter in figures(limited + back, tmp_path) and scatter.stat().st_size > 10_000


def test_presets_cover_the_paper_and_the_ablations():
    assert compare.PRESETS["paper"]["seeds"] == list(range(10))
    assert set(compare.PRESETS["paper"]["scenarios"]) == {"nominal", "limited", "back", "run"}
    assert len(compare.PRESETS["ablation-mutation"]["variants"]) == 6
    assert len(compare.PRESETS["ablation-rollouts"]["variants"]) == 6
    json.dumps(compare.PRESETS)


def test_help_describes_the_script_with_its_whole_first_paragraph(capsys):
    """--help's description is the docstring's first paragraph, not its first line cut mid-sentence."""
    with pytest.raises(SystemExit) as exit_info:
        compare.main(["--help"])
    assert exit_info.value.code == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "locally or on a Ray cluster, then tables, Welch t-tests and figures." in text


def test_interquartile_mean_and_its_bootstrap_interval():
    from mol_torchrl.reporting.comparison import iqm_interval

    x = np.array([0.9, 0.1, 0.5, 0.3, 5.0, 0.4, 0.2, 0.6])
    middle = np.sort(x)[2:6]  # 8 runs: drop the lowest and the highest two
    iqm, low, high = iqm_interval(x)
    assert iqm == pytest.approx(middle.mean()) and low <= iqm <= high and high < 5.0
    assert iqm_interval(x) == (iqm, low, high)  # seeded
    assert iqm_interval(np.array([0.2, 0.4])) == (pytest.approx(0.3), 0.2, 0.4)  # two runs: their range


def test_a_partial_report_says_so_in_its_readme_section(monkeypatch, tmp_path):
    written = {}
    monkeypatch.setattr(compare, "write_section",
                        lambda readme, name, body, command: written.update(name=name, body=body))
    text = "# Comparison quick (partial: 4 of 8 trials finished)\n\n4 trials.\n"
    compare.write_report_section("compare_quick", tmp_path, text, ["--preset", "quick", "--report-only"])
    assert written["name"] == "compare_quick"
    assert written["body"].startswith("Written by recipes/compare.py from the trials' metrics.json "
                                      "(partial: 4 of 8 trials finished).\n\n") and "4 trials." in written["body"]


def test_the_screening_reads_every_method_at_the_same_budget(tmp_path):
    """benchmarks/screen_variants.py: the last evaluation at or before the budget, per seed."""
    screen_variants = load("benchmarks/screen_variants.py")

    def trial(name, points):
        (tmp_path / name).mkdir()
        curve = [{"simulations": s, "curriculum/cxy_q50": 0.5, "curriculum/grid_coverage": 0.1} for s, _ in points]
        evals = [{"simulations": s, "grid_distance": d, "grid_falls": 1} for s, d in points]
        (tmp_path / name / "metrics.json").write_text(json.dumps({"eval_curve": evals, "curriculum_curve": curve}))

    trial("moead-limited-seed0", [(11_760, 0.9), (13_440, 0.8)])
    trial("nsga2+magnitude-limited-seed1", [(10_500, 0.95), (12_000, 0.7)])
    trial("random-limited-seed3", [(12_000, 0.6)])  # a seed not asked for
    trial("random-back-seed0", [(12_000, 0.6)])  # another scenario
    found = screen_variants.rows(tmp_path, "limited", [0, 1], 12_000)
    assert sorted(found) == ["moead", "nsga2+magnitude"]
    assert found["moead"][0][1]["grid_distance"] == 0.9 and found["nsga2+magnitude"][0][1]["grid_distance"] == 0.7
    assert found["nsga2+magnitude"][0][0] == 1
    assert screen_variants.plot(found, 12_000, tmp_path / "curves.png").stat().st_size > 10_000


def test_the_screening_correlates_the_grid_with_the_diagnostics():
    """Spearman's rho of the grid distance with each second-half diagnostic, over every trial:
    coverage rising as the distance falls gives -1, the median |c_xy| unrelated gives about 0."""
    screen_variants = load("benchmarks/screen_variants.py")

    def metrics(distance, coverage, median):
        curve = [{"simulations": s, "curriculum/grid_coverage": coverage, "curriculum/cxy_q50": median}
                 for s in (3_000, 6_000)]
        return {"simulations": 6_000, "grid_distance": distance}, {"curriculum_curve": curve}

    # coverage rises as the distance falls, but not linearly: Spearman -1 where Pearson is not
    runs = [metrics(d, c, m) for d, c, m in [(1.0, 0.10, 0.2), (0.9, 0.11, 0.4), (0.8, 0.12, 0.1), (0.7, 0.9, 0.3)]]
    found = {"a": [(0, *runs[0]), (1, *runs[1])], "b": [(0, *runs[2]), (1, *runs[3])]}
    text = screen_variants.predictors(found, 12_000)
    assert "all 4 (method, seed) trials" in text
    assert "grid coverage: Spearman rho -1.00" in text and "median: Spearman rho +0.00" in text
    assert "trained \\|c_xy\\| median" in text  # escaped for the markdown table it sits beside


def test_the_frozen_commit_is_read_from_its_protocol_and_failed_trials_are_checked(tmp_path, monkeypatch):
    monkeypatch.setattr(compare, "ROOT", tmp_path)
    (tmp_path / "p.md").write_text("Named here, as ``- Frozen commit: `SHA` ``.\n")
    assert compare.named_frozen("p.md") is None and compare.named_frozen("absent.md") is None
    (tmp_path / "p.md").write_text(f"# P\n- Frozen commit: `{'a' * 40}` (named 2026-12-21)\n")
    assert compare.named_frozen("p.md") == "a" * 40
    (tmp_path / "p.md").write_text(f"- Frozen commit: `{'a' * 40}`\n- Frozen commit: `{'b' * 40}`\n")
    with pytest.raises(ValueError, match="names 2 frozen commits"):
        compare.named_frozen("p.md")
    cells = {("nsga3", "rough"): [0, 1, 2, 3, 4]}
    missing = tmp_path / "missing.json"
    assert compare.failed_trials(missing, cells) == []
    missing.write_text(json.dumps([["nsga3", "rough", 2, "NaN actions at rollout 120, three times"]]))
    assert compare.failed_trials(missing, cells) == [("nsga3", "rough", 2)]
    for entry in ({"method": "nsga3", "scenario": "rough", "seed": 2}, ["nsga3", "rough", "2", "why"],
                  ["nsga2", "rough", 2, "the ablation: not declared"], ["nsga3", "rough", 9, "no such seed"]):
        missing.write_text(json.dumps([entry]))
        with pytest.raises(ValueError, match="expected \\[method, scenario, seed, why\\] of a declared trial"):
            compare.failed_trials(missing, cells)

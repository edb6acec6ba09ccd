"""The comparison's statistics against hand computations."""

import itertools
import math

import numpy as np
import pytest
from scipy import stats

from mol_torchrl.reporting import (
    bootstrap_interval,
    holm,
    iqm,
    performance_profile,
    performance_profile_interval,
    probability_of_improvement,
    probability_of_improvement_interval,
    stratified_iqm,
    welch,
    welch_interval,
)


def test_holm_by_hand():
    # sorted 0.01, 0.02, 0.04, 0.30 -> x4, x3, x2, x1 = 0.04, 0.06, 0.08, 0.30 (already monotone)
    assert holm([0.04, 0.01, 0.30, 0.02]) == pytest.approx([0.08, 0.04, 0.30, 0.06])
    # monotone: 0.03 x 2 = 0.06 exceeds 0.04 x 1, so the largest is raised to 0.06; capped at 1
    assert holm([0.01, 0.04, 0.03]) == pytest.approx([0.03, 0.06, 0.06])
    assert holm([0.5, 0.6]) == [1.0, 1.0]
    adjusted = holm([0.01, math.nan, 0.02])  # an undefined test counts in m and stays undefined
    assert adjusted[0] == pytest.approx(0.03) and math.isnan(adjusted[1]) and adjusted[2] == pytest.approx(0.04)


def test_welch_and_its_interval_match_scipy_and_the_formula():
    x, y = [1.0, 2.0, 3.0, 4.0], [2.0, 4.0, 6.0, 8.0, 10.0]
    t, p = welch(x, y)
    ref = stats.ttest_ind(x, y, equal_var=False)
    assert (t, p) == pytest.approx((ref.statistic, ref.pvalue))
    diff, low, high = welch_interval(x, y)
    vx, vy = np.var(x, ddof=1) / 4, np.var(y, ddof=1) / 5
    df = (vx + vy) ** 2 / (vx**2 / 3 + vy**2 / 4)
    half = stats.t.ppf(0.975, df) * math.sqrt(vx + vy)
    assert diff == pytest.approx(2.5 - 6.0) and (low, high) == pytest.approx((diff - half, diff + half))
    # the interval excludes 0 exactly when the two-sided test rejects at 0.05
    assert (high < 0) == (p < 0.05)
    assert math.isnan(welch([1.0], y)[1]) and math.isnan(welch([1.0, 1.0], [2.0, 2.0])[1])


def test_iqm_is_the_mean_of_the_middle_half():
    assert iqm([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 100.0]) == pytest.approx(np.mean([2.0, 3.0, 4.0, 5.0]))


def test_bootstrap_interval_matches_the_enumerated_bootstrap():
    x = np.array([0.2, 0.5, 0.9])
    means = sorted(np.mean(c) for c in itertools.product(x, repeat=3))  # all 27 equally likely resamples
    point, low, high = bootstrap_interval(x, resamples=20_000, seed=1)
    assert point == pytest.approx(x.mean())
    # the quantiles of that discrete distribution (each resample's mean, 1/27 each)
    exact_low, exact_high = np.quantile(means, [0.025, 0.975], method="inverted_cdf")
    assert low == pytest.approx(exact_low, abs=0.02) and high == pytest.approx(exact_high, abs=0.02)


def test_stratified_iqm_resamples_within_each_task():
    scores = {"limited": [1.0, 1.0, 1.0, 1.0], "run": [0.0, 0.0, 0.0, 0.0]}
    point, low, high = stratified_iqm(scores, resamples=500)
    # every stratified draw keeps four 1s and four 0s: the IQM of eight such values is always 0.5
    assert point == low == high == 0.5
    mixed = {"limited": [0.1, 0.9, 0.5, 0.3], "run": [0.2, 0.4, 0.6, 0.8]}
    point, low, high = stratified_iqm(mixed, resamples=2000)
    assert low < point < high and point == pytest.approx(iqm([*mixed["limited"], *mixed["run"]]))


def test_probability_of_improvement_by_hand():
    # lower is better; pairs (1, 1.5) (1, 3) (2, 1.5) (2, 3): x lower in 3 of 4
    assert probability_of_improvement({"a": [1.0, 2.0]}, {"a": [1.5, 3.0]}) == 0.75
    # ties count half; tasks are averaged, not pooled
    two = probability_of_improvement({"a": [1.0], "b": [5.0]}, {"a": [1.0], "b": [6.0], "c": [0.0]})
    assert two == pytest.approx((0.5 + 1.0) / 2)
    point, low, high = probability_of_improvement_interval({"a": [1.0, 2.0, 1.2]}, {"a": [1.5, 3.0, 2.5]},
                                                           resamples=2000)
    assert low <= point <= high and 0 <= low and high <= 1
    with pytest.raises(ValueError, match="share no task"):
        probability_of_improvement({"a": [1.0]}, {"b": [1.0]})


def test_performance_profile_counts_distances_at_or_below_each_threshold():
    d = [[0.1, 0.5], [0.2, 1.0]]
    assert performance_profile(d, [0.0, 0.1, 0.5, 2.0]).tolist() == [0.0, 0.25, 0.75, 1.0]


def test_performance_profile_interval_resamples_whole_runs():
    # two runs: at tau 0.2 run 0 tracks 1 of 2 commands, run 1 none; at 0.6, 2 of 2 and 1 of 2. A
    # bootstrap draw of two runs is (0, 0), (0, 1) or (1, 1): its mean 0.5, 0.25 or 0 at tau 0.2 (with
    # chance 1/4, 1/2, 1/4), so the 95% band is [0, 0.5]; at tau 0.6 it is [0.5, 1]
    runs = [[0.1, 0.5], [0.3, 1.0]]
    point, low, high = performance_profile_interval(runs, [0.0, 0.2, 0.6, 2.0], resamples=2_000)
    assert point == pytest.approx(performance_profile(runs, [0.0, 0.2, 0.6, 2.0]))
    assert point == pytest.approx([0.0, 0.25, 0.75, 1.0])
    assert low == pytest.approx([0.0, 0.0, 0.5, 1.0]) and high == pytest.approx([0.0, 0.5, 1.0, 1.0])
    # were the commands resampled apart from their runs, a draw could hold run 0's first command
    # twice and reach 1.0 at tau 0.2: the band's top stays at run 0's own 0.5
    one = performance_profile_interval([[0.1, 0.5]], [0.2])
    assert one[0].tolist() == [0.5] and np.isnan(one[1]).all() and np.isnan(one[2]).all()
    with pytest.raises(ValueError, match=r"shape \(2,\); expected \(runs, commands\)"):
        performance_profile_interval([0.1, 0.5], [0.2])


def _trial(seed, commit, host="h1", dirty=False, start=None):
    record = {"commit": commit, "dirty": dirty, "hostname": host, "cpu_model": "X"}
    metrics = {"provenance": record}
    if start is not None:
        metrics["provenance_start"] = {**record, "commit": start}
    return {"method": "random", "scenario": "run", "seed": seed, "metrics": metrics}


def test_cells_of_one_commit_pool_and_others_are_refused_unless_declared_equivalent():
    from mol_torchrl.reporting.pooling import UNKNOWN, cell_provenance, check_poolable, hosts_line

    same = [_trial(0, "a"), _trial(1, "a", host="h2")]
    check_poolable({("random", "run"): same})
    info = cell_provenance(same)
    assert info["commits"] == ["a"] and info["seeds_by_host"] == {"h1 (X)": [0], "h2 (X)": [1]}
    moved = _trial(2, "a", host="h2")  # started on h1, resumed and finished on h2: both hosts trained it
    moved["metrics"]["provenance_start"] = {**moved["metrics"]["provenance"], "hostname": "h1"}
    moved["metrics"]["provenance_resumed"] = [moved["metrics"]["provenance"]]
    assert cell_provenance([*same, moved])["seeds_by_host"] == {"h1 (X)": [0, 2], "h2 (X)": [1, 2]}
    booted = _trial(3, "a")  # two machines of one name and CPU, told apart by their boots
    booted["metrics"]["provenance"] = {**booted["metrics"]["provenance"], "boot_id": "c61cf14f-b4d2"}
    assert cell_provenance([same[0], booted])["seeds_by_host"] == {"h1 (X)": [0], "h1 (X, boot c61cf14f)": [3]}
    assert hosts_line([booted]) == []
    assert hosts_line([same[0], booted])[0].startswith("Hosts: each record's host name and CPU model (and boot, "
                                                      "where recorded); 1 of 2 trials' records hold no boot id")
    mixed = [_trial(0, "a"), _trial(1, "b")]
    with pytest.raises(ValueError, match=r"random / run: its trials come from commits \['a', 'b'\]"):
        check_poolable({("random", "run"): mixed})
    check_poolable({("random", "run"): mixed}, equivalent={"b": "a"})  # declared bit-identical
    resumed = [_trial(0, "a", start="b")]  # started by one commit, finished by another
    with pytest.raises(ValueError, match="commits"):
        check_poolable({("random", "run"): resumed})
    old = [{"method": "random", "scenario": "run", "seed": 0, "metrics": {}}, _trial(1, "a")]
    assert UNKNOWN in cell_provenance(old)["commits"]
    with pytest.raises(ValueError):
        check_poolable({("random", "run"): old})
    with pytest.raises(ValueError, match="dirty"):
        check_poolable({("random", "run"): [_trial(0, "a", dirty=True)]})

"""The budget sensitivity's runner and report (benchmarks/run_sensitivity.py): which family trials
it extends, in a copy, by the frozen worktree's recipe, what it skips on a rerun, what it counts
missing, and the report's numbers by hand. A stand-in recipe writes the extended metrics (a real
finished run resumed to a longer budget is tests/test_resume.py's)."""

import argparse
import json
import shutil
import subprocess
import tarfile
from pathlib import Path

import pytest
import torch
from scripts import load
from torchrl.checkpoint import Checkpoint, CheckpointRotation

from mol_torchrl.reporting.family import FROZEN, PRIMARY
from mol_torchrl.reporting.sensitivity import CELLS, ranking_rows, sensitivity_rows
from mol_torchrl.trials import last_checkpoint

run_sensitivity = load("benchmarks/run_sensitivity.py")
ROOT = Path(__file__).resolve().parents[1]

# the frozen worktree's recipe, standing in: each start logged; a resume "extends" the run (its
# config records the resume, its metrics reach --total-simulations, nsga2's end 0.1 lower); a start
# without --resume trains afresh (a curve of its own); a run named in FAIL never finishes
RECIPE = '''
import json, os, sys
from pathlib import Path
args = sys.argv[1:]
out, total = Path(args[args.index("--out") + 1]), int(args[args.index("--total-simulations") + 1])
with (out / "starts.jsonl").open("a") as log:
    log.write(json.dumps({"argv": args, "pythonpath": os.environ.get("PYTHONPATH"), "cwd": os.getcwd()}) + "\\n")
if out.name in os.environ.get("FAIL", "").split(","):
    sys.exit(1)
if "--resume" not in args:
    m = {"simulations": total, "eval_curve": [{"simulations": total, "grid_distance": 0.5}]}
else:
    config = json.loads((out / "config.json").read_text())
    config["resumed"].append({"commit": "s" * 40})
    (out / "config.json").write_text(json.dumps(config))
    m = json.loads((out / "metrics.json").read_text())
    end = m["eval_curve"][-1]["grid_distance"] - (0.1 if out.name.startswith("nsga2") else 0.0)
    m["eval_curve"] = m["eval_curve"] + [{"simulations": total, "grid_distance": end}]
m.update(simulations=total, provenance={"commit": "s" * 40, "dirty": False, "hostname": "h2", "cpu_model": "Y"})
m[os.environ["PRIMARY"]] = m["eval_curve"][-1]["grid_distance"]
(out / "metrics.json").write_text(json.dumps(m))
'''


def family_trial(trials: Path, method: str, scenario: str, seed: int, value: float) -> Path:
    trial = trials / f"{method}-{scenario}-seed{seed}"
    CheckpointRotation(trial / "checkpoints", keep_last=2).save(Checkpoint(w=torch.nn.Linear(1, 1)), step=400)
    curve = [{"simulations": 10_000, "grid_distance": value + 0.2}, {"simulations": 20_000, "grid_distance": value}]
    (trial / "metrics.json").write_text(json.dumps({"schema_version": 2, PRIMARY: value, "simulations": 20_000,
                                                     "eval_curve": curve}))
    (trial / "config.json").write_text(json.dumps({"curriculum": method, "scenario": scenario, "seed": seed,
                                                    "resumed": []}))
    (trial / "eval_curve.png").write_bytes(b"a figure the report redraws")
    return trial


@pytest.fixture
def frozen(tmp_path) -> Path:
    recipe = tmp_path / "frozen" / "recipes" / "ppo_mol.py"
    recipe.parent.mkdir(parents=True)
    recipe.write_text(RECIPE)
    return tmp_path / "frozen"


def test_finished_family_trials_are_extended_in_copies_and_a_rerun_runs_nothing(tmp_path, frozen, monkeypatch):
    family, out = tmp_path / "family", tmp_path / "sensitivity"
    values = {("random", 0): 0.90, ("nsga2", 0): 0.70, ("random", 1): 0.94, ("nsga2", 1): 0.66}
    for (method, seed), value in values.items():
        family_trial(family, method, "run", seed, value)
    before = {p: p.read_bytes() for p in family.rglob("*") if p.is_file()}
    monkeypatch.setenv("FAIL", "nsga2-run-seed1")
    monkeypatch.setenv("PRIMARY", PRIMARY)
    args = ["--frozen", str(frozen), "--any-worktree", "--family", str(family), "--out", str(out), "--no-section"]
    text = run_sensitivity.main(args)
    assert {p: p.read_bytes() for p in family.rglob("*") if p.is_file()} == before  # the family only read
    copy = out / "trials" / "random-run-seed0"
    starts = [json.loads(line) for line in (copy / "starts.jsonl").read_text().splitlines()]
    assert len(starts) == 1 and starts[0]["argv"][-1] == "--resume"  # run_trial's: the copy holds a checkpoint
    assert starts[0]["argv"][:4] == ["--out", str(copy), "--total-simulations", "45000"]
    assert starts[0]["pythonpath"] == starts[0]["cwd"] == str(frozen.resolve())  # the frozen package, not this one
    assert (copy / "checkpoints").is_dir() and not (copy / "eval_curve.png").exists()
    assert len((out / "trials" / "nsga2-run-seed1" / "starts.jsonl").read_text().splitlines()) == 3  # three tries
    waiting = [f"{m}-{sc}-seed{s}" for m, sc, s in CELLS if not (sc == "run" and s < 2)]
    assert f"**Partial: 3 of 12 extensions finished.** Waiting: {', '.join(waiting)}. Failed three times " \
           "(missing): nsga2-run-seed1." in text
    assert "| random | run | 2 | 0.920 +- 0.028 | 0.920 +- 0.028 | 0.000 +- 0.000 | sssssss | h2 (Y): 0,1 |" in text
    assert "| nsga2 | run | 1 | 0.700 | 0.600 | -0.100 |" in text
    assert (out / "eval_curves.png").stat().st_size > 10_000 and (out / "report.md").read_text() == text

    monkeypatch.setenv("FAIL", "")
    stamp = (copy / "metrics.json").stat().st_mtime_ns
    again = run_sensitivity.main(args)
    assert (copy / "metrics.json").stat().st_mtime_ns == stamp
    assert len((copy / "starts.jsonl").read_text().splitlines()) == 1  # finished: not started again
    assert "**Partial: 4 of 12" in again and "Failed" not in again  # the failed one, run again, finished
    assert "| nsga2 | run | 2 | 0.680 +- 0.028 | 0.580 +- 0.028 | -0.100 +- 0.000 |" in again
    assert "| run | family's (20,000) | -0.240 " in again and "| run | extended (45,000) | -0.340 " in again

    # a copy holding only the shorter run's records (cut short, or committed and cloned elsewhere)
    # is remade from the family trial and resumed, never started afresh with the recipe's defaults
    shutil.rmtree(copy)
    copy.mkdir()
    for record in ("metrics.json", "config.json"):
        shutil.copy(family / "random-run-seed0" / record, copy / record)
    third = run_sensitivity.main(args)
    assert json.loads((copy / "starts.jsonl").read_text())["argv"][-1] == "--resume" and last_checkpoint(copy)
    assert "| random | run | 2 | 0.920 +- 0.028 | 0.920 +- 0.028 | 0.000 +- 0.000 |" in third
    config = json.loads((copy / "config.json").read_text())
    (copy / "config.json").write_text(json.dumps({**config, "seed": 7}))  # another trial's extension
    with pytest.raises(ValueError, match="is not an extension of .*random-run-seed0: config .*7"):
        run_sensitivity.main([*args, "--report-only"])


def test_on_a_new_machine_an_extension_starts_from_the_archived_checkpoint(tmp_path, frozen, monkeypatch):
    """--archive keeps a finished trial's last checkpoint, logs and records in one file; where the
    family trial's checkpoints are gone (a new machine: git kept its records only), the copy is made
    from that file and resumes; a trial with neither is reported missing, never trained afresh."""
    family, out = tmp_path / "family", tmp_path / "sensitivity"
    monkeypatch.setenv("PRIMARY", PRIMARY)
    for method in ("random", "nsga2"):
        (family_trial(family, method, "limited", 0, 0.8) / "logs").mkdir()
    (family / "random-limited-seed0" / "logs" / "mean_reward.csv").write_text("8,0.5\n")
    run_sensitivity.main(["--archive", "--family", str(family), "--out", str(out)])
    saved = out / "sources" / "random-limited-seed0.tar.gz"
    with tarfile.open(saved) as tar:
        names = tar.getnames()
    assert {"config.json", "metrics.json", "logs/mean_reward.csv", "checkpoints/checkpoint-000000000400"} <= set(names)
    (out / "sources" / "nsga2-limited-seed0.tar.gz").unlink()  # nsga2's: never archived
    for method in ("random", "nsga2"):
        shutil.rmtree(family / f"{method}-limited-seed0" / "checkpoints")
    text = run_sensitivity.main(["--frozen", str(frozen), "--any-worktree", "--family", str(family),
                                 "--out", str(out), "--no-section"])
    copy = out / "trials" / "random-limited-seed0"
    assert json.loads((copy / "starts.jsonl").read_text())["argv"][-1] == "--resume"  # the archive's checkpoint
    assert (copy / "logs" / "mean_reward.csv").read_text() == "8,0.5\n"
    assert "No checkpoint to resume (neither on this machine nor archived; missing): nsga2-limited-seed0." in text
    assert not (out / "trials" / "nsga2-limited-seed0").exists()
    assert "| random | limited | 1 | 0.800 | 0.800 | 0.000 |" in text


def test_only_the_frozen_commit_unchanged_may_extend(tmp_path, frozen, capsys):
    git = ["git", "-c", "user.name=t", "-c", "user.email=t@t"]
    subprocess.run([*git, "init", "-q"], cwd=frozen, check=True)
    subprocess.run([*git, "add", "."], cwd=frozen, check=True)
    subprocess.run([*git, "commit", "-qm", "another commit"], cwd=frozen, check=True)
    with pytest.raises(SystemExit):
        run_sensitivity.main(["--frozen", str(frozen), "--out", str(tmp_path / "out"), "--no-section"])
    assert f"not the frozen {FROZEN}" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        run_sensitivity.main(["--frozen", str(tmp_path), "--out", str(tmp_path / "out"), "--no-section"])
    assert "expected the frozen commit's worktree" in capsys.readouterr().err
    clone = tmp_path / "clone"  # the frozen commit itself, from this repository's history
    if subprocess.run(["git", "clone", "-q", "--shared", "--no-checkout", str(ROOT), str(clone)]).returncode or \
            subprocess.run(["git", "checkout", "-q", FROZEN], cwd=clone).returncode:
        pytest.skip(f"this checkout's history lacks the frozen commit {FROZEN[:7]}")
    run_sensitivity.check_frozen(argparse.ArgumentParser(), clone, any_worktree=False)  # accepted
    (clone / "recipes" / "ppo_mol.py").write_text("# changed\n")
    with pytest.raises(SystemExit):
        run_sensitivity.check_frozen(argparse.ArgumentParser(), clone, any_worktree=False)
    assert "has changes to tracked files" in capsys.readouterr().err


def test_the_ranking_at_each_budget_by_hand():
    def trial(method, seed, value, simulations):
        return {"method": method, "scenario": "limited", "seed": seed,
                "metrics": {PRIMARY: value, "simulations": simulations}}

    # limited: nsga2 worse than random at 20 000 (0.9 against 0.6), better at 45 000 (0.4 against 0.5)
    short = {("nsga2", 0): 0.88, ("nsga2", 1): 0.92, ("random", 0): 0.58, ("random", 1): 0.62}
    long = {("nsga2", 0): 0.38, ("nsga2", 1): 0.42, ("random", 0): 0.52, ("random", 1): 0.48}
    pairs = [(trial(m, s, short[(m, s)], 20_000), trial(m, s, long[(m, s)], 45_000)) for m, s in short]
    rows = ranking_rows(pairs)
    assert rows[2].startswith("| limited | family's (20,000) | +0.300 [") and rows[2].endswith("| random |")
    assert rows[3].startswith("| limited | extended (45,000) | -0.100 [") and rows[3].endswith("| nsga2 |")
    low, high = (float(v) for v in rows[3].split("[")[1].split("]")[0].split(", "))
    # Welch by hand: variances 0.0008 and 0.0008 over 2 each, df 2: t(0.975, 2) = 4.303 times 0.02828
    assert (low, high) == pytest.approx((-0.100 - 4.303 * 0.02828, -0.100 + 4.303 * 0.02828), abs=2e-3)
    table = sensitivity_rows(pairs)
    # random's changes per seed: 0.52 - 0.58 and 0.48 - 0.62, mean -0.10, sd 0.04 * sqrt(2)
    assert "| random | limited | 2 | 0.600 +- 0.028 | 0.500 +- 0.028 | -0.100 +- 0.057 | unknown |" in "\n".join(table)

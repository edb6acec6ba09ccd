"""A run's record cannot be corrupted: resume takes the run's own config and refuses changes,
a corrupt checkpoint falls back to the previous one, a kill at any moment (20 of them, one test)
loses nothing, and every refusal is one line on stderr with exit code 2."""

import json
import os
import random
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scripts import load
from torchrl.checkpoint import CheckpointRotation

from mol_torchrl.run import parse_config

ppo_mol = load("recipes/ppo_mol.py")

ROOT = Path(__file__).resolve().parents[1]
RECIPE = ROOT / "recipes" / "ppo_mol.py"


SAME = ("grid_mean_distance", "population_mean_distance", "quadrant_density", "mean_reward_curve", "simulations",
        "eval_curve", "curriculum_curve", "grid_distance_per_command")


def smoke(out, *args):
    """Smoke with 10-step episodes and no PNGs: a resume's bookkeeping needs neither."""
    return ppo_mol.main(["--preset", "smoke", "--episode-steps", "10", "--no-figures", "--out", str(out), *args])


def refused(capsys, argv) -> str:
    """Run the recipe's main on ``argv``: it must exit with code 2 and one line on stderr."""
    with pytest.raises(SystemExit) as exit_info:
        ppo_mol.main(argv)
    assert exit_info.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    return err


def test_resume_takes_the_runs_own_config_and_refuses_changes(tmp_path, capsys):
    run = tmp_path / "run"
    first = smoke(run, "--seed", "3")
    capsys.readouterr()  # the run's own output
    files = {p: p.read_bytes() for p in (run / "config.json", run / "metrics.json")}
    err = refused(capsys, ["--out", str(run), "--resume", "--num-envs", "20", "--gamma", "0.9"])
    assert "--num-envs 20 (the run has 8)" in err and "--gamma 0.9 (the run has 0.99)" in err
    assert all(p.read_bytes() == content for p, content in files.items())  # nothing written
    # the README's command: --out RUN --resume alone continues the run as it was configured
    again = ppo_mol.main(["--out", str(run), "--resume"])
    assert again["mean_reward_curve"] == first["mean_reward_curve"]
    assert json.loads((run / "config.json").read_text())["num_envs"] == 8


@pytest.fixture(scope="module")
def longer(tmp_path_factory) -> dict:
    """The smoke run at 64 simulations, uninterrupted: what a 48-simulation run resumed to 64 must equal."""
    return smoke(tmp_path_factory.mktemp("longer") / "run", "--total-simulations", "64")


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> Path:
    """A finished smoke run (48 simulations), which the tests below copy before resuming it."""
    out = tmp_path_factory.mktemp("finished") / "run"
    smoke(out)
    return out


@pytest.mark.xdist_group("resumed")  # one worker makes the module's two reference runs
def test_resume_extends_a_run_as_if_it_had_been_longer(tmp_path, longer, finished):
    shutil.copytree(finished, tmp_path / "extended")
    extended = ppo_mol.main(["--out", str(tmp_path / "extended"), "--resume", "--total-simulations", "64"])
    for key in SAME:
        assert extended[key] == longer[key], key
    rows = (tmp_path / "extended" / "logs" / "scalars" / "mean_reward.csv").read_text().splitlines()
    assert [int(r.split(",")[0]) for r in rows] == [8 * k for k in range(1, 9)]  # every rollout logged once


@pytest.mark.xdist_group("resumed")  # one worker makes the module's two reference runs
def test_a_trial_parked_on_one_machine_resumes_on_the_next_as_if_never_stopped(tmp_path, longer, finished,
                                                                              monkeypatch):
    """benchmarks/park_trials.py: a running family trial (the 48-simulation run, its budget 64) is
    archived; on a "new machine" its directory holds config.json only (a recovered checkout's); the
    archive is unpacked there and the queue's resume ends with the uninterrupted run's metrics. A
    finished trial is not parked, a trial with its own checkpoint here is not overwritten, an
    unreadable archive is passed over, the same checkpoint is not parked twice, and unparking is
    refused while a trial runs."""
    park_trials = load("benchmarks/park_trials.py")
    results = tmp_path / "results"
    running, done = results / "family" / "trials" / "nsga2-nominal-seed0", results / "family" / "trials" / "done"
    shutil.copytree(finished, running)
    shutil.copytree(finished, done)
    config = json.loads((running / "config.json").read_text())
    (running / "config.json").write_text(json.dumps({**config, "total_simulations": 64}))
    (running / "metrics.json").unlink()  # a trial stopped mid-run: a checkpoint, no metrics
    parked = park_trials.main(["--park", "--results", os.path.relpath(results), "--no-commit"])  # relative, too
    assert [p.resolve() for p in parked] == [results / "parked" / "family" / "nsga2-nominal-seed0.tar.gz"]
    assert park_trials.unpark(results) == []  # its checkpoint is here (main refuses beside running trials)
    records = (running / "config.json").read_text()
    shutil.rmtree(running)  # the next machine
    running.mkdir()
    (running / "config.json").write_text(records)
    broken = results / "parked" / "family" / "random-nominal-seed0.tar.gz"
    broken.write_bytes(b"not a gzip")  # reported, left, and the others unpacked
    assert park_trials.unpark(results) == [running]
    assert not (results / "family" / "trials" / "random-nominal-seed0").exists()
    assert park_trials.main(["--park", "--results", str(results), "--no-commit"]) == []  # the same checkpoint
    with monkeypatch.context() as patch:
        patch.setattr(park_trials, "running_trials", lambda: ["4242 python recipes/ppo_mol.py --out elsewhere"])
        with pytest.raises(SystemExit) as refused:  # a running trial's first minutes look like a recovered one
            park_trials.main(["--unpark", "--results", str(results)])
        assert refused.value.code == 2
    resumed = ppo_mol.main(["--out", str(running), "--resume"])
    for key in SAME:
        assert resumed[key] == longer[key], key
    assert len(json.loads((running / "config.json").read_text())["resumed"]) == 1


def test_resume_without_a_run_or_a_checkpoint_is_refused(tmp_path, capsys):
    capsys.readouterr()
    assert "holds no run" in refused(capsys, ["--out", str(tmp_path / "nothing"), "--resume"])
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / "config.json").write_text(json.dumps(parse_config(["--preset", "smoke"]).flags()))
    assert "holds no checkpoint" in refused(capsys, ["--out", str(tmp_path / "empty"), "--resume"])


@pytest.mark.xdist_group("resumed")  # one worker makes the module's two reference runs
def test_a_corrupt_latest_checkpoint_falls_back_to_the_previous_one(tmp_path, longer, finished):
    run = tmp_path / "run"
    shutil.copytree(finished, run)
    rotation = CheckpointRotation(run / "checkpoints", keep_last=2)
    latest, previous = rotation.checkpoints()[-1], rotation.checkpoints()[-2]
    policy = next(p for p in latest.rglob("*") if p.is_file() and "policy" in str(p.relative_to(latest)))
    policy.write_bytes(os.urandom(policy.stat().st_size))
    with pytest.warns(UserWarning, match=f"checkpoint {latest.name} does not load .*trying {previous.name}"):
        resumed = ppo_mol.main(["--out", str(run), "--resume", "--total-simulations", "64"])
    for key in SAME:
        assert resumed[key] == longer[key], key


def _train_in_child(argv: list[str], log: str) -> None:
    """A forked child's whole life: the recipe's main on ``argv``, its output to ``log``."""
    fd = os.open(log, os.O_WRONLY | os.O_CREAT | os.O_APPEND)
    os.dup2(fd, 1)
    os.dup2(fd, 2)
    ppo_mol.main(argv)


def test_twenty_kills_at_random_moments_lose_nothing(tmp_path):
    """SIGKILL at random moments of a run's life (startup, training, checkpoint writes, the final
    evaluation), then the same command again, resuming whenever a complete checkpoint exists: the
    final metrics equal an uninterrupted run's. Each attempt is a child forked from a forkserver
    that has imported torch, TorchRL, MuJoCo and the recipe once (a fresh interpreter per attempt
    paid those imports twenty times, and a kill during them writes nothing): the child runs the
    recipe's ``main`` from its first line, as the command would. Kill times are drawn around the
    time an uninterrupted run takes to write its first checkpoint (startup and a generation), so
    that they land before, during and after checkpoint writes whatever this machine's speed, and
    most attempts end killed before the run could finish; every other kill waits for a checkpoint
    to exist first (a loaded machine, slower than the reference's, would otherwise kill every
    attempt before its first checkpoint)."""
    import multiprocessing

    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(["torch", "torchrl", "mujoco", "mol_torchrl.run", "test_resume"])
    # the grid evaluated every 4th generation, not every one as in smoke: 5 times during the run, not 20
    args = ["--preset", "smoke", "--episode-steps", "20", "--total-simulations", "320", "--eval-every", "4",
            "--seed", "5", "--no-figures"]

    class Attempt:
        """One forked run, with the subprocess-like calls the loop below makes."""

        def __init__(self, out, resume):
            argv = [*args, "--out", str(out), *(["--resume"] * resume)]
            self.process = context.Process(target=_train_in_child, args=(argv, str(out.parent / f"{out.name}.log")))
            self.process.start()

        def poll(self):
            return self.process.exitcode

        def wait(self, timeout=None):
            self.process.join(timeout)
            if self.process.exitcode is None:
                raise subprocess.TimeoutExpired("forked recipe run", timeout)
            return self.process.exitcode

        def send_signal(self, sig):
            os.kill(self.process.pid, sig)

        @property
        def returncode(self):
            return self.process.exitcode

    launch = Attempt
    warm = context.Process(target=os.getpid)  # start the forkserver (its imports) before timing anything
    warm.start()
    warm.join()
    tick, first = time.perf_counter(), None
    proc = launch(tmp_path / "reference", False)
    while proc.poll() is None:
        if first is None and CheckpointRotation(tmp_path / "reference" / "checkpoints", keep_last=2).latest():
            first = time.perf_counter() - tick
        time.sleep(0.02)
    assert proc.returncode == 0 and first is not None
    reference = json.loads((tmp_path / "reference" / "metrics.json").read_text())

    def same_as_reference(out):
        final = json.loads((out / "metrics.json").read_text())
        for key in SAME:
            assert final[key] == reference[key], (out.name, key)

    # a run that finishes before its 20th kill (this machine faster than the reference's start) is
    # checked like the last one, and a fresh run takes the remaining kills
    rng, runs = random.Random(0), 0
    kills = kills_after_a_checkpoint = 0
    out = tmp_path / "killed-0"
    while kills < 20 or not (out / "metrics.json").exists():
        if (out / "metrics.json").exists():
            same_as_reference(out)
            runs += 1
            out = tmp_path / f"killed-{runs}"
        proc = launch(out, resume=CheckpointRotation(out / "checkpoints", keep_last=2).latest() is not None)
        if kills < 20:
            delay = rng.uniform(0.2, 1.2) * first
            try:
                if kills % 2:  # every other kill once a checkpoint exists, however loaded the machine
                    while proc.poll() is None and CheckpointRotation(out / "checkpoints", keep_last=2).latest() is None:
                        time.sleep(0.02)
                    delay -= 0.2 * first
                proc.wait(timeout=delay)
            except subprocess.TimeoutExpired:
                kills_after_a_checkpoint += CheckpointRotation(out / "checkpoints", keep_last=2).latest() is not None
                proc.send_signal(signal.SIGKILL)
                kills += 1
        assert proc.wait(timeout=600) in (0, -signal.SIGKILL), (out.parent / f"{out.name}.log").read_text()[-2000:]
    assert kills == 20 and kills_after_a_checkpoint >= 5
    same_as_reference(out)


@pytest.mark.parametrize(
    "args, message",
    [
        (["--gamma", "1.5"], "--gamma 1.5: expected a discount in (0, 1]"),
        (["--lr", "nan"], "--lr nan: expected a finite number > 0"),
        (["--lr", "abc"], "--lr 'abc': expected a number"),
        (["--lr"], "--lr: expected a value after it"),
        (["--control-period", "0.003"], "--control-period 0.003: must be a positive multiple of timestep=0.005"),
        (["--lmbda", "0"], "--lmbda 0.0: expected a GAE lambda in (0, 1]"),
        (["--init-std", "-1"], "--init-std -1.0: expected a finite number > 0"),
        (["--clip", "inf"], "--clip inf: expected a finite number > 0"),
        (["--device", "tpu"], "--device 'tpu': expected cpu or cuda[:N]"),
        (["--minibatches", "100000"], "--minibatches 100000: expected between 1 and the samples of a rollout"),
        (["--mutation", "1.5,0.6,0.4"], "--mutation '1.5,0.6,0.4': expected values in [0, 1]"),
        (["--schedule-at", "0,50"], "expected one value per --schedule-at (2)"),
        (["--schedule-at", "0,100,50"], "strictly increasing"),
        (["--curriculum", "nsga2+faster"], "--curriculum 'nsga2+faster': unknown variant 'faster'; expected one of"),
        (["--threads", "-1"], "--threads -1: expected >= 0"),
        (["--num-envs", "2.5"], "--num-envs '2.5': expected an integer"),
    ],
)
def test_every_bad_value_is_a_one_line_refusal(tmp_path, capsys, args, message):
    err = refused(capsys, ["--preset", "smoke", "--out", str(tmp_path / "run"), *args])
    assert message in err
    assert not (tmp_path / "run").exists()  # refused before anything is written


def test_an_out_that_cannot_be_created_is_a_one_line_refusal(tmp_path, capsys):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    assert "expected a directory, not a file" in refused(capsys, ["--preset", "smoke", "--out", str(blocker)])
    assert "cannot write there" in refused(capsys, ["--preset", "smoke", "--out", str(blocker / "run")])


FIELD_VALUES = {  # valid and invalid values of every field a user sets; small enough to run in seconds
    "curriculum": ["nsga2", "moead", "adr", "random", "nsga2+magnitude", "cmaes", "", "random+immigrants"],
    "scenario": ["nominal", "limited", "back", "run", "uphill"],
    "seed": [0, 1, -3],
    "num_envs": [-1, 0, 1, 3, 8],
    "total_simulations": [-5, 0, 1, 8, 24],
    "rollouts_per_generation": [-1, 0, 1, 2],
    "updates_per_rollout": [0, 1, 2],
    "minibatches": [0, 1, 3, 10_000_000],
    "episode_steps": [-1, 0, 1, 2, 10],
    "control_period": [0.02, 0.1, 0.0, -0.02, 0.003, float("nan")],
    "std": ["learned", "fixed", "wide"],
    "init_std": [0.5, 0.0, -1.0, float("inf")],
    "lr": [3e-4, 0.0, -1.0, float("nan")],
    "lr_late": [1e-4, 0.0],
    "lr_drop_at": [-1, 0, 16],
    "gamma": [0.99, 1.0, 1.5, 0.0, -0.5],
    "lmbda": [0.95, 1.0, 0.0, 2.0],
    "clip": [0.2, 0.0, float("inf")],
    "advantage": ["gae", "nstep", "td"],
    "nstep": [0, 1, 4],
    "entropy_coeff": [0.0, 0.01, -0.1],
    "reward_scale": [1.0, 0.0, 0.02],
    "critic_loss": ["smooth_l1", "l2", "huber"],
    "reward": ["exp_kernel", "paper", "sparse"],
    "fall_penalty": [0.0, 5.0, -1.0],
    "crossover": ["0.5,0.3,0.0", "0.5", "a,b,c", "1.5,0.3,0.0"],
    "mutation": ["0.8,0.6,0.4", "nan,0.6,0.4"],
    "strength": ["0.1,0.05,0.01", "-0.1,0.05,0.01"],
    "schedule_at": ["0,50,100", "0,1,2", "1,50,100", "0,0.5,1"],
    "max_grad_norm": [1.0, 0.0],
    "eval_every": [-1, 0, 1, 2],
    "threads": [-1, 0, 1],
    "backend": ["cpu", "gpu"],
    "device": ["cpu", "cuda", "tpu", "cuda:x"],
    "logger": ["csv", "neptune"],
    "robot": ["quadruped", "cheetah"],
    "friction": ["", "0.5,1.25", "1,a", "2,1"],
    "added_mass": ["", "0,2", "1"],
    "push_every": [0, 5, -1],
    "push_velocity": [0.0, 0.5, float("nan")],
    "obs_noise": [0.0, 1.0, -1.0],
    "rerun": ["off", "save:", "spawnit"],
}


@given(choice=st.fixed_dictionaries({k: st.sampled_from(v) for k, v in FIELD_VALUES.items()}),
       fields=st.sets(st.sampled_from(sorted(FIELD_VALUES)), min_size=1, max_size=6))
@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
def test_every_config_either_runs_or_is_a_one_line_refusal(tmp_path_factory, capsys, choice, fields):
    """Any combination of the CLI's fields, valid or not: the smoke run completes, or the recipe
    exits with code 2 and one line on stderr. Never a traceback."""
    out = tmp_path_factory.mktemp("run")
    argv = ["--preset", "smoke", "--out", str(out / "run"), "--no-compile", "--episode-steps", "10",
            "--total-simulations", "16", "--no-figures"]  # the chosen fields come after, and win
    for name in sorted(fields):
        argv += [f"--{name.replace('_', '-')}", str(choice[name])]
    capsys.readouterr()
    try:
        metrics = ppo_mol.main(argv)
    except SystemExit as exit_info:
        err = capsys.readouterr().err.strip()
        assert exit_info.code == 2, (argv, err)
        assert len(err.splitlines()) == 1 and err.startswith("ppo_mol.py: error: "), (argv, err)
        return
    assert metrics["simulations"] > 0 and (out / "run" / "metrics.json").is_file(), argv

"""recipes/ppo_mol.py end to end: smoke runs of every curriculum, scenario and flag, outputs, bad
configs (kills and resumes: tests/test_resume.py)."""

import json
import shlex
from pathlib import Path

import pytest
from scripts import load
from torchrl.checkpoint import CheckpointRotation

from mol_torchrl.run import Config, build, parse_config

compare = load("recipes/compare.py")
load("benchmarks/report.py")  # the module a benchmark imports as its sibling `report`
grid_reevaluation = load("benchmarks/grid_reevaluation.py")
bit_identity = load("benchmarks/bit_identity.py")
ppo_mol = load("recipes/ppo_mol.py")

ROOT = Path(__file__).resolve().parents[1]



def smoke(tmp_path, *args):
    return ppo_mol.main(["--preset", "smoke", "--out", str(tmp_path), *args])


def short_smoke(tmp_path, *args):
    """Smoke with 10-step episodes and no grid evaluation during training (the final one still
    runs): what a test of a flag's plumbing needs, at a quarter of smoke's cost. A test of the
    evaluation curve passes smoke's own ``--eval-every 1`` (the last value of a flag wins)."""
    return smoke(tmp_path, "--episode-steps", "10", "--eval-every", "0", *args)


def test_smoke_writes_every_output(tmp_path):
    metrics = smoke(tmp_path)
    for name in ("config.json", "metrics.json", "reward_curve.png", "population.png"):
        assert (tmp_path / name).is_file(), name
    assert len(list((tmp_path / "checkpoints").iterdir())) >= 1
    scalars = list((tmp_path / "logs").rglob("*.csv"))
    assert any(p.stem == "mean_reward" for p in scalars)
    saved = json.loads((tmp_path / "metrics.json").read_text())
    for key in ("grid_mean_distance", "population_mean_distance", "quadrant_density", "mean_reward_curve"):
        assert key in saved
    assert saved["simulations"] == 48 and len(saved["mean_reward_curve"]) == 6
    assert 0 < saved["grid_mean_distance"] < 3 and 0 <= saved["quadrant_density"] <= 1
    assert 100 < saved["peak_rss_mb"] < 8000  # torch, torchrl and MuJoCo loaded: hundreds of MiB
    assert metrics["grid_mean_distance"] == saved["grid_mean_distance"]
    config = json.loads((tmp_path / "config.json").read_text())
    assert config["preset"] == "smoke" and config["control_period"] == 0.02


def test_no_figures_draws_no_png_and_changes_nothing_else(tmp_path):
    drawn = short_smoke(tmp_path / "drawn", "--total-simulations", "16", "--eval-every", "1")
    undrawn = short_smoke(tmp_path / "undrawn", "--total-simulations", "16", "--eval-every", "1", "--no-figures")
    assert sorted(p.name for p in (tmp_path / "drawn").glob("*.png")) == ["eval_curve.png", "population.png",
                                                                          "reward_curve.png"]
    assert not list((tmp_path / "undrawn").glob("*.png"))
    assert bit_identity.compare(drawn, undrawn) == ([], [])  # every key but the machine's own measurements


def test_the_final_evaluation_keeps_each_draw_and_the_record_its_provenance(tmp_path):
    """K reset-noise draws, each kept: draw 0 is the single draw earlier runs reported (the same
    number), the others differ; config.json and metrics.json record where the run ran, and a
    resume adds its own record without losing the first."""
    from mol_torchrl.provenance import provenance

    here = provenance()
    metrics = short_smoke(tmp_path, "--eval-draws", "3", "--total-simulations", "32")
    draws = metrics["grid_mean_distance_draws"]
    assert metrics["schema_version"] == 2 and len(draws) == 3 and len(metrics["grid_falls_draws"]) == 3
    assert draws[0] == metrics["grid_mean_distance"] and len(set(draws)) == 3
    assert metrics["grid_mean_distance_over_draws"] == pytest.approx(sum(draws) / 3)
    assert metrics["population_mean_distance_draws"][0] == metrics["population_mean_distance"]
    assert metrics["eval_draw_seeds"] == [10_000, 11_000, 12_000]
    assert metrics["physics_s"]["training"] > 0 and metrics["physics_s"]["evaluation"] > 0
    config = json.loads((tmp_path / "config.json").read_text())
    for record in (config["provenance"], metrics["provenance"], metrics["provenance_start"]):
        assert record["commit"] == here["commit"] and record["cores"] == here["cores"]
        assert record["versions"]["torchrl"].startswith("0.14") and record["cpu_model"]
    assert config["resumed"] == [] and metrics["provenance_resumed"] == []
    resumed = ppo_mol.main(["--out", str(tmp_path), "--resume", "--total-simulations", "48"])
    config = json.loads((tmp_path / "config.json").read_text())
    assert len(config["resumed"]) == 1 and config["provenance"] == metrics["provenance_start"]
    assert resumed["provenance_resumed"] == config["resumed"]


def test_smoke_adr_episodes_tells_every_rollout(tmp_path):
    """The recipe builds adr+episodes as named (its buffer, step and counting), and it trains; a
    generation's every rollout reaches its buffers: after the smoke preset's 3 generations of 2
    rollouts each, a bound's count is twice what the paper's ADR gets from the same draws."""
    counts = {}
    for name in ("adr", "adr+episodes"):
        cfg = parse_config(["--preset", "smoke", "--episode-steps", "10", "--curriculum", name,
                                    "--out", str(tmp_path / name)])
        run = build(cfg)
        for _rollout in run.collector:
            pass
        counts[name] = run.curriculum.counts.sum().item()
        if name == "adr+episodes":
            assert run.curriculum.per_rollout and run.curriculum.buffer_size == 50 and run.curriculum.delta == 0.05
    assert counts["adr+episodes"] == 2 * counts["adr"] > 0
    metrics = short_smoke(tmp_path / "trained", "--curriculum", "adr+episodes")
    assert metrics["simulations"] >= 48


@pytest.mark.parametrize("curriculum", ["nsga2", "moead", "nsga3", "adr", "random", "nsga2+magnitude+immigrants",
                                        "moead+progress"])
def test_smoke_every_curriculum(tmp_path, curriculum):
    metrics = short_smoke(tmp_path, "--curriculum", curriculum, "--no-figures")
    assert metrics["simulations"] >= 48


def test_evaluation_during_training_is_logged_and_changes_nothing_else(tmp_path):
    """Every generation (smoke: --eval-every 1) a grid evaluation point in metrics.json, the CSV
    logs and the PNG; the training itself is the same as without evaluations."""
    with_eval = short_smoke(tmp_path / "eval", "--seed", "2", "--eval-every", "1")
    without = short_smoke(tmp_path / "none", "--seed", "2")
    assert with_eval["mean_reward_curve"] == without["mean_reward_curve"]
    assert with_eval["grid_mean_distance"] == without["grid_mean_distance"]
    points = with_eval["eval_curve"]
    assert [p["generation"] for p in points] == [0, 1, 2] and [p["simulations"] for p in points] == [16, 32, 48]
    assert all(0 < p["grid_distance"] < 3 and 0 <= p["grid_falls"] <= 125 for p in points)
    assert without["eval_curve"] == []
    logged = (tmp_path / "eval" / "logs" / "scalars" / "eval" / "grid_distance.csv").read_text().splitlines()
    assert len(logged) == 3 and float(logged[-1].split(",")[-1]) == pytest.approx(points[-1]["grid_distance"])
    assert (tmp_path / "eval" / "eval_curve.png").is_file()
    # the curriculum's diagnostics, one row per generation
    rows = with_eval["curriculum_curve"]
    assert len(rows) == 3 and 0 < rows[0]["curriculum/grid_coverage"] <= 1
    assert rows[0]["curriculum/cxy_q10"] <= rows[0]["curriculum/cxy_q50"] <= rows[0]["curriculum/cxy_q90"]
    assert (tmp_path / "eval" / "logs" / "scalars" / "curriculum" / "survivor_age_mean.csv").is_file()


def test_the_final_policy_is_checkpointed(tmp_path):
    """A budget that ends mid-generation: the last checkpoint is of the last rollout, the policy
    the final evaluation saw (7 rollouts of 8 envs, generations of 2)."""
    short_smoke(tmp_path, "--total-simulations", "56")
    steps = sorted(int(p.name.split("-")[-1]) for p in (tmp_path / "checkpoints").iterdir())
    assert steps[-1] == 7 and 6 in steps


def compare_trial_flags(preset, shrink=("--total-simulations",)):
    """The recipe flags compare.py gives every trial of ``preset``, less those in ``shrink`` (with their value)."""
    args, kept = shlex.split(compare.PRESETS[preset]["trial_args"]), []
    while args:
        flag = args.pop(0)
        if flag in shrink:
            args.pop(0)
        else:
            kept.append(flag)
    return kept


@pytest.mark.parametrize(
    "flags",
    [
        ["--advantage", "nstep"],
        ["--std", "fixed"],
        ["--reward", "paper"],
        ["--fall-penalty", "5"],
        ["--reward-scale", "0.02"],
        ["--critic-loss", "l2"],
        # cpu-small's trials at smoke scale: its --total-simulations 3000 dropped (smoke's 48 kept); its
        # --lr-drop-at 2000 and --schedule-at 0,3,6 kept (past smoke's budget, they cost nothing)
        compare_trial_flags("cpu-small"),
        # quick's trials (--preset quick, 20 000 simulations, shrunk to --preset smoke): their --threads 1
        compare_trial_flags("quick"),
    ],
    ids=["nstep", "std-fixed", "reward-paper", "fall-penalty", "reward-scale", "critic-l2", "compare-cpu-small",
         "compare-quick"],
)
def test_smoke_with_each_flag(tmp_path, flags):
    """Each flag lands in config.json (as its field's type, and unlike smoke's own value), and the run
    completes: metrics.json, the plots and a checkpoint, smoke's 48 simulations."""
    pairs = dict(zip(flags[::2], flags[1::2]))
    assert len(pairs) * 2 == len(flags) and pairs
    smoke_config = parse_config(["--preset", "smoke"]).flags()
    metrics = short_smoke(tmp_path, *flags)
    config = json.loads((tmp_path / "config.json").read_text())
    for flag, value in pairs.items():
        key = flag[2:].replace("-", "_")
        expected = Config.from_flags(**{key: value}).flags()[key]  # "5" -> 5.0, "0,3,6" -> (0, 3, 6)
        expected = list(expected) if isinstance(expected, tuple) else type(smoke_config[key])(expected)
        assert config[key] == expected != smoke_config[key], flag
    assert config["preset"] == "smoke" and config["total_simulations"] == 48
    saved = json.loads((tmp_path / "metrics.json").read_text())
    assert saved["simulations"] == metrics["simulations"] == 48 and len(saved["mean_reward_curve"]) == 6
    assert (tmp_path / "population.png").is_file()
    assert CheckpointRotation(tmp_path / "checkpoints", keep_last=2).latest() is not None


@pytest.mark.parametrize("scenario", ["limited", "back", "run"])
def test_smoke_every_scenario(tmp_path, scenario):
    metrics = short_smoke(tmp_path, "--scenario", scenario, "--no-figures")
    assert metrics["simulations"] == 48


def test_paper_preset_settings():
    cfg = parse_config(["--preset", "paper"])
    env, ppo = cfg.env, cfg.ppo
    paper = (env.control_period, ppo.std, ppo.init_std, ppo.advantage, cfg.reward.kind)
    assert paper == (0.1, "fixed", 0.5, "nstep", "paper")
    assert (cfg.total_simulations, ppo.lr, ppo.lr_late, ppo.lr_drop_at, ppo.gamma, ppo.clip) == (
        45_000, 3e-4, 1e-4, 30_000, 0.99, 0.2)
    assert (ppo.rollouts_per_generation, ppo.updates_per_rollout, env.num_envs, env.episode_steps) == (6, 2, 50, 400)
    default = parse_config([])
    assert (default.env.control_period, default.ppo.std, default.reward.kind) == (0.02, "learned", "exp_kernel")


@pytest.mark.parametrize(
    "args, message",
    [
        (["--curriculum", "cmaes"], "--curriculum 'cmaes': 'cmaes' is not one of"),
        (["--total-simulations", "-5"], "--total-simulations -5: expected a positive budget"),
        (["--seed", "-3"], "--seed -3: expected a non-negative integer"),
        (["--rollouts-per-generation", "0"], "--rollouts-per-generation 0: expected >= 1"),
        (["--updates-per-rollout", "0"], "--updates-per-rollout 0: expected >= 1"),
        (["--scenario", "uphill"], "--scenario 'uphill': expected one of nominal, limited, back, run, rough."),
        (["--num-envs", "many"], "--num-envs 'many': expected an integer"),
        (["--crossover", "0.5,x,0"], "--crossover '0.5,x,0': expected comma-separated numbers"),
        (["--control-period", "0.013"], "--control-period 0.013: must be a positive multiple of timestep=0.005"),
        (["--fall-penalty", "nan"], "--fall-penalty nan: expected a finite number >= 0"),
        (["--friction", "1"], "--friction '1.0': expected 'low,high' (two numbers)"),
        (["--robot", "nowhere.xml"], "--robot 'nowhere.xml': expected one of the named robots or the path of an MJCF"),
        (["--control-period", "nan"], "--control-period nan: timestep=0.005: expected finite positive seconds"),
        (["--preset", "huge"], "--preset 'huge': expected one of smoke, quick, paper."),
    ],
)
def test_bad_config_is_refused_before_any_work(args, message, capsys):
    with pytest.raises(SystemExit) as exit_info:
        parse_config(args)
    assert exit_info.value.code == 2
    assert message in capsys.readouterr().err


def test_out_that_is_a_file_is_refused(tmp_path, capsys):
    path = tmp_path / "a_file"
    path.write_text("")
    with pytest.raises(SystemExit):
        parse_config(["--out", str(path)])
    assert "expected a directory, not a file" in capsys.readouterr().err


def test_existing_run_needs_resume(tmp_path, capsys):
    short_smoke(tmp_path)
    capsys.readouterr()
    with pytest.raises(SystemExit) as exit_info:
        short_smoke(tmp_path)
    assert exit_info.value.code == 2 and "already holds a run; pass --resume" in capsys.readouterr().err


def test_grid_reevaluation_reproduces_the_recipes_own_evaluation(tmp_path):
    """benchmarks/grid_reevaluation.py, given the recipe's evaluation seed, gives its metrics.json."""
    metrics = short_smoke(tmp_path, "--seed", "3")
    text = grid_reevaluation.main([str(tmp_path), "--seeds", "10003", "10004", "--no-write"])
    row = next(line for line in text.splitlines() if line.startswith(f"| {tmp_path.parent.name}/"))
    recorded, reevaluated = row.split("|")[2:4]
    assert float(recorded) == pytest.approx(metrics["grid_mean_distance"], abs=5e-4)
    assert float(reevaluated.split("/")[0]) == pytest.approx(metrics["grid_mean_distance"], abs=5e-4)


def test_grid_reevaluation_under_a_runs_training_perturbations(tmp_path, capsys):
    """--perturb-as RUN evaluates every run under RUN's robustness options: the nominal run's policy,
    same seed, gets another distance than in its nominal evaluation, and the options that are on are
    named; a run trained without them is refused as RUN. (The script's main, in this process: the
    command line is the same, without an interpreter's start per call.)"""
    robust, nominal = tmp_path / "robust", tmp_path / "nominal"
    short_smoke(robust, "--push-every", "3", "--push-velocity", "0.5", "--obs-noise", "1.0")
    short_smoke(nominal)

    def mean_distance(*extra):
        text = grid_reevaluation.main([str(nominal), "--seeds", "7", "--no-write", *extra])
        row = next(line for line in text.splitlines() if line.startswith(f"| {tmp_path.name}/nominal"))
        return float(row.split("|")[3]), text

    plain, _ = mean_distance()
    perturbed, text = mean_distance("--perturb-as", str(robust))
    assert perturbed != pytest.approx(plain, abs=1e-4)
    assert "(push_every 3, push_velocity 0.5, obs_noise 1.0)" in text  # friction, added mass: off, unnamed
    noise_only, text = mean_distance("--perturb-as", str(robust), "--only", "obs_noise")
    assert "(obs_noise 1.0)" in text and noise_only != pytest.approx(perturbed, abs=1e-4)
    _, text = mean_distance("--perturb-as", str(robust), "--only", "push_every")
    assert "(push_every 3, push_velocity 0.5)" in text  # a push needs its size too
    refusals = [([str(nominal), "--perturb-as", str(robust), "--only", "friction"], "none of these is on"),
                ([str(nominal), "--only", "obs_noise"], "give --perturb-as"),
                ([str(robust), "--perturb-as", str(nominal)], "has no robustness option on")]
    for args, message in refusals:
        capsys.readouterr()
        with pytest.raises(SystemExit) as exit_info:
            grid_reevaluation.main([*args, "--no-write"])
        err = capsys.readouterr().err
        assert exit_info.value.code == 2 and message in err, err


def test_help_gives_every_flag_a_meaning_and_its_default(capsys, monkeypatch):
    """``--help`` (tyro's, from the config's own field comments): every flag, each with a meaning,
    its default and, for a choice, the choices."""
    from mol_torchrl.run.config import flags

    monkeypatch.setenv("COLUMNS", "110")  # one panel a row: a wrapped line continues on the next
    with pytest.raises(SystemExit) as exit_info:
        parse_config(["--help"])
    assert exit_info.value.code == 0
    text = " ".join(capsys.readouterr().out.replace("│", " ").split())
    defaults = parse_config([]).flags()
    for name in flags():
        flag = f"--{name.replace('_', '-')}"
        start = text.index(flag + ("," if isinstance(defaults[name], bool) else " "))  # "--compile, --no-compile"
        meaning = text[start:text.index("(default:", start)].split()[2:]  # less the flag and its metavar
        assert len(meaning) >= 3 and not any(word.startswith("--") for word in meaning[:1]), (flag, meaning)
    assert ("--scenario {nominal,limited,back,run,rough} the paper's four command spaces, or rough (the nominal "
            "robot on terrain tiles) (default: nominal)") in text
    assert "control steps of a simulation (>= 2) (default: 400)" in text
    assert "--preset {smoke,quick,paper} values set before the flags given" in text  # no None among the choices
    assert "--compile, --no-compile" in text


def test_a_refusal_names_the_flag_the_user_gave(capsys):
    """``--episode-steps 0`` is refused as itself, not as the minibatches it leaves no room for."""
    with pytest.raises(SystemExit):
        parse_config(["--episode-steps", "0"])
    assert "--episode-steps 0: must be a positive integer" in capsys.readouterr().err


def test_every_recipe_says_its_version(capsys):
    """``--version``: the package metadata's version (pyproject.toml, the one place it is written)."""
    from importlib.metadata import version

    for script in ("recipes/ppo_mol.py", "recipes/compare.py", "recipes/play.py", "recipes/export.py"):
        with pytest.raises(SystemExit) as exit_info:
            load(script).main(["--version"])
        out = capsys.readouterr().out
        assert exit_info.value.code in (0, None) and f"(mol_torchrl {version('mol_torchrl')})" in out, (script, out)

"""mol_torchrl.run's records and run directory without training: what play and export are
refused with, atomic writes, metrics.json's schema, and the deprecated analysis module."""

import dataclasses
import importlib
import json
import sys

import pytest

from mol_torchrl.cli import Refusal
from mol_torchrl.run import SCHEMA_VERSION, Config, FinalMetrics, RolloutRecord, RunDir


def test_open_refuses_what_is_not_a_run(tmp_path):
    with pytest.raises(Refusal, match="no config.json found in it or two levels above"):
        RunDir.open(tmp_path / "nowhere" / "checkpoints" / "x")
    (tmp_path / "config.json").write_text(json.dumps(Config.from_flags(out=str(tmp_path)).flags()))
    with pytest.raises(Refusal, match="the run holds no checkpoint yet"):
        RunDir.open(tmp_path)


def test_prepare_records_where_the_run_started_and_the_config_reads_back(tmp_path):
    cfg = Config.from_flags(out=str(tmp_path / "run"), seed=7)
    run_dir = RunDir.prepare(cfg)
    assert run_dir.config() == cfg
    records = run_dir.records()
    assert records["resumed"] == [] and "commit" in records["provenance"]
    resumed = RunDir.prepare(cfg.with_flags(resume=True))
    assert resumed.records()["provenance"] == records["provenance"] and len(resumed.records()["resumed"]) == 1


def test_writes_are_whole_or_absent(tmp_path):
    run_dir = RunDir(tmp_path)
    run_dir.write("metrics.json", "{}")
    assert (tmp_path / "metrics.json").read_text() == "{}"
    assert [p.name for p in tmp_path.iterdir()] == ["metrics.json"]  # no partial file left behind


def test_truncate_logs_drops_the_rows_after_the_last_checkpoint(tmp_path):
    scalars = tmp_path / "logs" / "scalars"
    scalars.mkdir(parents=True)
    (scalars / "mean_reward.csv").write_text("8,0.1\n16,0.2\n24,0.3\n")
    RunDir(tmp_path).truncate_logs(last_step=16)
    assert (scalars / "mean_reward.csv").read_text() == "8,0.1\n16,0.2\n"


def test_a_rollout_record_is_the_flat_row_the_logger_keeps():
    record = RolloutRecord(rollout=3, generation=1, simulations=32, mean_reward=0.5, falls=2, std=0.4,
                           reward_terms={"tracking": 0.3}, losses={"loss_objective": -0.1})
    assert record.row() == {"rollout": 3, "generation": 1, "simulations": 32, "mean_reward": 0.5, "falls": 2,
                            "std": 0.4, "reward/tracking": 0.3, "loss_objective": -0.1}
    record.population_distance, record.population_density = 0.9, 0.5
    record.curriculum, record.evaluation = {"grid_coverage": 0.2}, {"grid_distance": 0.8}
    assert list(record.row())[-4:] == ["population_distance", "population_density", "curriculum/grid_coverage",
                                       "eval/grid_distance"]


def test_metrics_json_reads_back_and_other_schemas_are_refused(tmp_path):
    fields = {f.name: 0 for f in dataclasses.fields(FinalMetrics) if f.name != "schema_version"}
    metrics = FinalMetrics(**fields)
    path = tmp_path / "metrics.json"
    path.write_text(metrics.to_json())
    assert next(iter(json.loads(path.read_text()))) == "schema_version"
    assert FinalMetrics.read(path) == metrics and metrics.schema_version == SCHEMA_VERSION
    path.write_text(json.dumps({**fields, "schema_version": 1}))
    with pytest.raises(ValueError, match="schema version 1"):
        FinalMetrics.read(path)


def test_the_moved_analysis_module_still_imports_and_warns():
    sys.modules.pop("mol_torchrl.analysis", None)
    with pytest.warns(DeprecationWarning, match="mol_torchrl.reporting"):
        analysis = importlib.import_module("mol_torchrl.analysis")
    assert analysis.METRICS[0] == ("grid_mean_distance", "grid distance")
    assert callable(analysis.report) and callable(analysis.figures)


@pytest.mark.parametrize("old, new, name", [("mol_torchrl.envs.simulator", "mol_torchrl.envs.physics", "QuadrupedSim"),
                                            ("mol_torchrl.envs.warp_simulator", "mol_torchrl.envs.physics.warp",
                                             "WarpQuadrupedSim")])
def test_the_moved_simulator_modules_still_import_and_warn(old, new, name):
    sys.modules.pop(old, None)
    with pytest.warns(DeprecationWarning, match=new.replace(".", r"\.")):
        module = importlib.import_module(old)
    assert getattr(module, name) is getattr(importlib.import_module(new), name)


def test_the_package_imports_without_the_warp_backend_or_a_shim_and_a_run_without_rerun_or_matplotlib():
    """``import mol_torchrl.envs`` leaves mujoco-warp alone (its extra may be absent) and loads no
    deprecated module: no import circle between the backends. A training run's code
    (``mol_torchrl.run``) imports neither the Rerun SDK nor matplotlib until it streams or draws."""
    code = ("import sys, mol_torchrl.envs, mol_torchrl.run; "
            "print([m for m in ('rerun', 'matplotlib') if m in sys.modules]); "
            "import mol_torchrl.reporting; "
            "print(sorted(m for m in sys.modules if m in ('mol_torchrl.envs.physics.warp', 'mol_torchrl.analysis', "
            "'mol_torchrl.envs.simulator', 'mol_torchrl.envs.warp_simulator', 'warp', 'mujoco_warp')))")
    import subprocess

    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.split() == ["[]", "[]"]


def test_the_trial_runner_holds_no_torch_and_sees_the_checkpoints_torchrls_rotation_published(tmp_path):
    """``mol_torchrl.trials``, what a Ray worker imports to run a trial's process, imports no torch;
    its ``has_checkpoint`` sees the checkpoints TorchRL's rotation published (directory or archive
    format), where ``last_checkpoint`` finds them, and not a stage being written, another name or a
    checkpoint whose manifest is truncated."""
    import subprocess

    import torch
    from torchrl.checkpoint import Checkpoint, CheckpointRotation

    from mol_torchrl.trials import has_checkpoint, last_checkpoint

    code = "import sys, mol_torchrl.trials; print(sorted(m for m in ('torch', 'torchrl') if m in sys.modules))"
    imported = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert imported.split() == ["[]"]
    for format in ("directory", "archive"):
        run = tmp_path / format
        assert not has_checkpoint(run) and last_checkpoint(run) is None
        (run / "checkpoints" / ".checkpoint-000000000003.stage").mkdir(parents=True)  # a write cut short
        (run / "checkpoints" / "checkpoint-latest").mkdir()
        assert not has_checkpoint(run) and last_checkpoint(run) is None
        rotation = CheckpointRotation(run / "checkpoints", keep_last=2)
        rotation.save(Checkpoint(format=format, policy=torch.nn.Linear(2, 2)), step=3)
        assert has_checkpoint(run) and last_checkpoint(run).name.startswith("checkpoint-000000000003"), format
        # a truncated manifest (a crash after the rename): neither takes it for a checkpoint
        published = last_checkpoint(run)
        if format == "directory":
            manifest = published / "manifest.json"
            manifest.write_text(manifest.read_text()[:20])
        else:
            published.write_bytes(published.read_bytes()[:100])
        assert not has_checkpoint(run) and last_checkpoint(run) is None, format

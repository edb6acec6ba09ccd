"""recipes/ppo_mol.py --logger: TorchRL's get_logger backends write what the CSV logger writes,
read back from their own files (tensorboard's event files, wandb's offline run)."""

import csv
import json
import struct
from pathlib import Path

import pytest
from scripts import load

ppo_mol = load("recipes/ppo_mol.py")

ROOT = Path(__file__).resolve().parents[1]



def smoke(out, *args):
    """Smoke with 10-step episodes and no PNGs: a logger's plumbing needs neither."""
    return ppo_mol.main(["--preset", "smoke", "--episode-steps", "10", "--no-figures", "--out", str(out), *args])


def csv_rows(out, name="mean_reward"):
    with (out / "logs" / "scalars" / f"{name}.csv").open() as f:
        return [(int(float(step)), float(value)) for step, value in csv.reader(f)]


def wandb_history(path: Path) -> list[dict]:
    """The history rows of a wandb offline run file: a LevelDB-style log (32 KiB blocks of
    checksum/length/type-framed chunks after a 7-byte ':W&B' header) of wandb Record protobufs."""
    from wandb.proto import wandb_internal_pb2

    data, rows, pos, record = path.read_bytes(), [], 7, b""
    assert data[:4] == b":W&B", data[:7]
    while pos + 7 <= len(data):
        if 32768 - pos % 32768 < 7:  # a block's tail too short for a chunk header is padding
            pos += 32768 - pos % 32768
            continue
        _, length, kind = struct.unpack("<IHB", data[pos:pos + 7])
        record += data[pos + 7:pos + 7 + length]
        pos += 7 + length
        if kind in (1, 4):  # a full record, or the last chunk of one
            parsed = wandb_internal_pb2.Record()
            parsed.ParseFromString(record)
            if parsed.WhichOneof("record_type") == "history":
                rows.append({item.key or "/".join(item.nested_key): json.loads(item.value_json)
                             for item in parsed.history.item})
            record = b""
    return rows


def test_tensorboard_event_files_hold_every_rollouts_reward(tmp_path):
    event_accumulator = pytest.importorskip("tensorboard.backend.event_processing.event_accumulator")
    smoke(tmp_path / "csv")
    smoke(tmp_path / "tb", "--logger", "tensorboard")
    events = list((tmp_path / "tb" / "logs").rglob("events.out.tfevents.*"))
    assert events, "no tensorboard event file under logs/"
    reader = event_accumulator.EventAccumulator(str(events[0].parent))
    reader.Reload()
    assert {"mean_reward", "eval/grid_distance"} <= set(reader.Tags()["scalars"])
    logged = [(e.step, e.value) for e in reader.Scalars("mean_reward")]
    expected = csv_rows(tmp_path / "csv")
    assert [s for s, _ in logged] == [s for s, _ in expected] == [8 * k for k in range(1, 7)]
    assert [v for _, v in logged] == pytest.approx([v for _, v in expected], rel=1e-6)  # same run, float32 events


def test_wandb_offline_run_is_written(tmp_path, monkeypatch):
    pytest.importorskip("wandb")
    monkeypatch.setenv("WANDB_MODE", "offline")
    monkeypatch.setenv("WANDB_SILENT", "true")
    metrics = smoke(tmp_path, "--logger", "wandb")
    runs = list((tmp_path / "wandb").glob("offline-run-*"))
    assert len(runs) == 1, list((tmp_path / "wandb").iterdir())
    (record,) = runs[0].glob("run-*.wandb")
    rewards = [(row["step"], row["mean_reward"]) for row in wandb_history(record) if "mean_reward" in row]
    assert [step for step, _ in rewards] == [8 * k for k in range(1, 7)] and metrics["simulations"] == 48
    assert rewards[-1][1] == pytest.approx(metrics["mean_reward_curve"][-1], rel=1e-5)
    assert not (tmp_path / "logs" / "scalars").exists()  # wandb took the scalars, not a CSV beside it


def test_an_unknown_logger_is_refused(capsys):
    with pytest.raises(SystemExit) as exit_:
        ppo_mol.main(["--preset", "smoke", "--logger", "neptune"])
    assert exit_.value.code == 2
    assert "--logger 'neptune': expected one of csv, tensorboard, wandb, mlflow." in capsys.readouterr().err

"""A run's directory: its config.json (the settings and where the run ran), its checkpoints, its
CSV logs and its metrics.json, each written atomically; what resume, play and export read.

    run_dir/
        config.json       the settings and records of the run (provenance, each resume)
        checkpoints/      TorchRL's Checkpoint, the last two kept
        logs/scalars/     TorchRL's CSV logger, one file a key
        metrics.json      the final metrics (its presence means finished) and the PNGs beside it
"""

from __future__ import annotations

import json
import os
import warnings
from pathlib import Path

import torch
from torchrl.checkpoint import Checkpoint, CheckpointRotation

from mol_torchrl.cli import Refusal
from mol_torchrl.ppo import make_actor_critic
from mol_torchrl.provenance import provenance
from mol_torchrl.run.config import RECORDS, Config


def write_atomically(path: Path, text: str) -> None:
    """Write ``path`` whole or not at all: a kill mid-write leaves the old file (or none)."""
    partial = path.with_name(f".{path.name}.partial")
    partial.write_text(text)
    os.replace(partial, path)


class RunDir:
    """The directory of one run (see the module's docstring for its layout).

    Args:
        path: the directory (it need not exist yet).
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.rotation = CheckpointRotation(self.path / "checkpoints", keep_last=2)

    def __repr__(self) -> str:
        return f"RunDir({str(self.path)!r})"

    @property
    def metrics_path(self) -> Path:
        return self.path / "metrics.json"

    def write(self, name: str, text: str) -> Path:
        """Write the file ``name`` of the run atomically (see :func:`write_atomically`)."""
        path = self.path / name
        write_atomically(path, text)
        return path

    # ---------------------------------------------------------------- config.json
    def records(self) -> dict:
        """The records config.json keeps beside the settings (``RECORDS``), or none."""
        try:
            saved = json.loads((self.path / "config.json").read_text())
        except (OSError, json.JSONDecodeError):
            return {}
        return {k: saved[k] for k in RECORDS if k in saved}

    def config(self, **changes) -> Config:
        """The config config.json holds (its records left out), with ``changes``."""
        saved = json.loads((self.path / "config.json").read_text())
        return Config.from_flags(**{k: v for k, v in saved.items() if k not in RECORDS}).with_flags(**changes)

    @classmethod
    def prepare(cls, cfg: Config) -> RunDir:
        """The run directory of ``cfg``, created, with config.json (the settings, and the provenance
        of the process that started the run and of each that resumed it): after every check of the
        config, before any training. Refused if it holds a run and ``cfg`` does not resume it."""
        run_dir = cls(cfg.io.out)
        if not cfg.io.resume and run_dir.has_checkpoint():
            raise Refusal(f"{run_dir.path} already holds a run; pass --resume to continue it or choose another --out.")
        records = run_dir.records() if cfg.io.resume else {}
        here = provenance()
        # a run started before provenance was recorded keeps None there (the report calls it unknown)
        records = {"provenance": records.get("provenance") if cfg.io.resume else here,
                   "resumed": [*records.get("resumed", []), here] if cfg.io.resume else []}
        try:
            run_dir.path.mkdir(parents=True, exist_ok=True)
            write_atomically(run_dir.path / "config.json", json.dumps({**cfg.flags(), **records}, indent=2))
        except OSError as err:
            raise Refusal(f"--out {cfg.io.out!r}: cannot write there ({err.strerror or err}).") from None
        return run_dir

    # ---------------------------------------------------------------- checkpoints
    def has_checkpoint(self) -> bool:
        """Whether the directory holds a complete checkpoint (a write cut short leaves none: TorchRL
        publishes a checkpoint by renaming it into place)."""
        return self.rotation.latest() is not None

    def save(self, checkpoint: Checkpoint, step: int) -> None:
        """A checkpoint at ``step`` (rollouts), the oldest beyond the last two removed."""
        self.rotation.save(checkpoint, step=step)

    def restore(self, checkpoint: Checkpoint) -> Path:
        """Load the newest checkpoint that loads into ``checkpoint``; a corrupt or partial one is
        skipped with a warning naming it and the one tried next. None loading is a refusal."""
        saved = list(reversed(self.rotation.checkpoints()))
        if not saved:
            raise Refusal(f"--resume: {self.path} holds no checkpoint to resume from; start it without --resume.")
        for k, path in enumerate(saved):
            try:
                checkpoint.load(path)
            except Exception as err:  # noqa: BLE001 (any failure to read: try the previous checkpoint)
                following = f"; trying {saved[k + 1].name}" if k + 1 < len(saved) else ""
                warnings.warn(f"checkpoint {path.name} does not load ({type(err).__name__}: {err}){following}.",
                              stacklevel=2)
                continue
            return path
        raise Refusal(f"--resume: none of {self.path}'s checkpoints loads ({', '.join(p.name for p in saved)}).")

    # ---------------------------------------------------------------- logs
    def truncate_logs(self, last_step: int) -> None:
        """Drop the CSV rows logged after ``last_step`` (by a run killed after its last checkpoint),
        so that the resumed run logs each step once."""
        for path in (self.path / "logs").rglob("*.csv"):
            rows = path.read_text().splitlines()
            kept = [row for row in rows if int(float(row.split(",", 1)[0])) <= last_step]
            if len(kept) != len(rows):
                write_atomically(path, "".join(f"{row}\n" for row in kept))

    # ---------------------------------------------------------------- play and export
    @classmethod
    def open(cls, path: str | Path) -> tuple[RunDir, Path]:
        """The run directory and the checkpoint of ``path``: a run directory (its latest checkpoint)
        or a checkpoint inside one. Refused when neither."""
        path = Path(path)
        root = path if (path / "config.json").exists() else path.parents[1] if len(path.parents) > 1 else path
        if not (root / "config.json").exists():
            raise Refusal(f"--checkpoint {str(path)!r}: no config.json found in it or two levels above.")
        run_dir = cls(root)
        if path == root:
            path = run_dir.rotation.latest()
            if path is None:
                raise Refusal(f"--checkpoint {str(root)!r}: the run holds no checkpoint yet.")
        return run_dir, path

    @staticmethod
    def load_actor(cfg: Config, env, checkpoint: Path) -> torch.nn.Module:
        """The trained actor of ``checkpoint`` for ``env`` (the run's network, its weights loaded)."""
        actor, _, _ = make_actor_critic(env.action_spec, env.base_env.observation_dim, std=cfg.ppo.std,
                                        init_std=cfg.ppo.init_std)
        Checkpoint(policy=actor).load(checkpoint, components=["policy"])
        return actor

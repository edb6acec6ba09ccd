"""Running one trial of recipes/ppo_mol.py to completion, in its own process: what
recipes/compare.py hands to local workers or Ray tasks (Ray imports it from this package)."""

from __future__ import annotations

import ctypes
import json
import signal
import subprocess
import sys
from pathlib import Path

from torchrl.checkpoint import CheckpointRotation


def _die_with_parent() -> None:
    """In the trial's process, before it runs: be killed when the runner dies (Linux), so that a
    killed Ray worker or compare process leaves no orphan writing the trial's directory."""
    if sys.platform.startswith("linux"):
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, int(signal.SIGKILL))  # PR_SET_PDEATHSIG


def finished(out: str | Path, simulations: int | None = None) -> bool:
    """Whether the run in ``out`` wrote its metrics.json (with at least ``simulations`` recorded,
    when given: a finished run being extended has the shorter run's metrics until it ends)."""
    metrics = Path(out) / "metrics.json"
    return metrics.exists() and (simulations is None or json.loads(metrics.read_text())["simulations"] >= simulations)


def run_trial(out: str, command: list[str], retries: int = 2, simulations: int | None = None,
              cwd: str | Path | None = None, env: dict | None = None) -> dict:
    """Run ``command`` (a recipe run writing to ``out``, in ``cwd`` with ``env``) until it has
    :func:`finished` (to ``simulations``, when given), resuming from the last checkpoint after a
    crash; return the metrics. A finished trial is not run again."""
    out = Path(out)
    for _ in range(retries + 1):
        if finished(out, simulations):
            break
        # resume from the last complete checkpoint; a trial killed before its first starts afresh
        resume = ["--resume"] if CheckpointRotation(out / "checkpoints", keep_last=2).latest() is not None else []
        with (out.parent / f"{out.name}.log").open("a") as log:
            subprocess.run([*command, *resume], stdout=log, stderr=subprocess.STDOUT, check=False, cwd=cwd, env=env,
                           preexec_fn=_die_with_parent)
    if not finished(out, simulations):
        raise RuntimeError(f"trial {out.name} failed {retries + 1} times; see {out.parent / (out.name + '.log')}")
    return json.loads((out / "metrics.json").read_text())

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


def run_trial(out: str, command: list[str], retries: int = 2) -> dict:
    """Run ``command`` (a recipe run writing to ``out``) until ``out/metrics.json`` exists,
    resuming from the last checkpoint after a crash; return the metrics. A finished trial is
    not run again."""
    out = Path(out)
    metrics = out / "metrics.json"
    for _ in range(retries + 1):
        if metrics.exists():
            break
        # resume from the last complete checkpoint; a trial killed before its first starts afresh
        resume = ["--resume"] if CheckpointRotation(out / "checkpoints", keep_last=2).latest() is not None else []
        with (out.parent / f"{out.name}.log").open("a") as log:
            subprocess.run([*command, *resume], stdout=log, stderr=subprocess.STDOUT, check=False,
                           preexec_fn=_die_with_parent)
    if not metrics.exists():
        raise RuntimeError(f"trial {out.name} failed {retries + 1} times; see {out.parent / (out.name + '.log')}")
    return json.loads(metrics.read_text())

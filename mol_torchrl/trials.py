"""Running one trial of recipes/ppo_mol.py to completion, in its own process: what
recipes/compare.py hands to local workers or Ray tasks (Ray imports it from this package); and
a finished trial's resumable state in one file, for a machine that lacks its checkpoints."""

from __future__ import annotations

import ctypes
import json
import re
import shutil
import signal
import subprocess
import sys
import tarfile
import zipfile
from pathlib import Path

# the names TorchRL's CheckpointRotation publishes a checkpoint under (its stages are dot-files)
_ROTATED = re.compile(r"checkpoint-\d+(\.torchrl)?")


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
              cwd: str | Path | None = None, env: dict | None = None, fresh: bool = True) -> dict:
    """Run ``command`` (a recipe run writing to ``out``, in ``cwd`` with ``env``) until it has
    :func:`finished` (to ``simulations``, when given), resuming from the last checkpoint after a
    crash; return the metrics. A finished trial is not run again. ``fresh=False``: ``out`` must
    resume (an extension of a finished run), never start from scratch."""
    out = Path(out)
    for _ in range(retries + 1):
        if finished(out, simulations):
            break
        # resume from the last complete checkpoint; a trial killed before its first starts afresh
        checkpointed = has_checkpoint(out)
        if not checkpointed and not fresh:
            raise RuntimeError(f"trial {out.name} holds no checkpoint to resume from, and may not start afresh")
        resume = ["--resume"] if checkpointed else []
        with (out.parent / f"{out.name}.log").open("a") as log:
            subprocess.run([*command, *resume], stdout=log, stderr=subprocess.STDOUT, check=False, cwd=cwd, env=env,
                           preexec_fn=_die_with_parent)
    if not finished(out, simulations):
        raise RuntimeError(f"trial {out.name} failed {retries + 1} times; see {out.parent / (out.name + '.log')}")
    return json.loads((out / "metrics.json").read_text())


def has_checkpoint(out: str | Path) -> bool:
    """Whether the run has written a checkpoint (an entry of TorchRL's rotation, renamed into
    place once complete, whose manifest.json reads), found without importing torchrl: a process
    that only runs trials (a Ray worker) then holds no torch: ~7 CPU-s of imports and ~270 MB
    spared. ``--resume`` loads the newest that loads."""
    folder = Path(out) / "checkpoints"
    return folder.is_dir() and any(_ROTATED.fullmatch(e.name) and _manifest_reads(e) for e in folder.iterdir())


def _manifest_reads(checkpoint: Path) -> bool:
    """Whether a checkpoint's manifest.json (at its root, in either of TorchRL's formats: a
    directory or a zip archive) is there and parses: what a machine's crash after the rename can
    leave truncated."""
    try:
        if checkpoint.is_dir():
            json.loads((checkpoint / "manifest.json").read_text())
        else:
            with zipfile.ZipFile(checkpoint) as archived:
                json.loads(archived.read("manifest.json"))
    except (OSError, ValueError, KeyError, zipfile.BadZipFile):
        return False
    return True


def last_checkpoint(out: str | Path) -> Path | None:
    """The run's newest complete checkpoint (TorchRL's rotation), or None."""
    from torchrl.checkpoint import CheckpointRotation

    return CheckpointRotation(Path(out) / "checkpoints", keep_last=2).latest()


def _plain(member: tarfile.TarInfo) -> tarfile.TarInfo:
    member.uid = member.gid = 0
    member.uname = member.gname = ""
    return member


def archive(out: str | Path, path: str | Path) -> Path:
    """The finished run ``out`` as a resume needs it, in one ``.tar.gz`` at ``path``: config.json,
    metrics.json, logs/ and the last checkpoint (the previous one, a fallback for a corrupt last,
    left out: the archive is checked once, when made). Written under another name, then renamed."""
    out, path = Path(out).resolve(), Path(path)  # resolved as the rotation's checkpoint paths are
    checkpoint = last_checkpoint(out)
    if checkpoint is None or not (out / "config.json").is_file():
        raise ValueError(f"archive: {out} holds no finished run to archive (config.json and a checkpoint).")
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(path.name + ".partial")
    with tarfile.open(partial, "w:gz") as tar:
        for member in (out / "config.json", out / "metrics.json", out / "logs", checkpoint):
            if member.exists():
                tar.add(member, arcname=str(member.relative_to(out)), filter=_plain)
    partial.rename(path)
    return path


def unpack(path: str | Path, out: str | Path) -> Path:
    """An :func:`archive` unpacked into the new directory ``out`` (made under another name, then
    renamed: a cut-short unpack is never taken for a run)."""
    out = Path(out)
    partial = out.with_name(out.name + ".unpacking")
    shutil.rmtree(partial, ignore_errors=True)
    with tarfile.open(path) as tar:
        tar.extractall(partial, filter="data")  # no absolute paths, links out or device files
    partial.rename(out)
    return out

"""Where a run ran: the code's commit (and whether the tree was dirty), the machine (CPU model and
flags, cores, host, boot) and the library versions: what a trial's record needs for its result
to be traced, and pooled only with trials trained the same way.

A host name does not tell machines apart where they are made from one image (this project's
machines are all named ``vm``, with one CPU model): ``boot_id`` (Linux's, new at each boot) does,
one boot of one machine from any other.

Examples:
    >>> from mol_torchrl.provenance import provenance
    >>> sorted(provenance())
    ['boot_id', 'commit', 'cores', 'cpu_flags', 'cpu_model', 'dirty', 'hostname', 'python', 'versions']
"""

from __future__ import annotations

import importlib.metadata
import os
import platform
import socket
import subprocess
from pathlib import Path

PACKAGE_ROOT = Path(__file__).resolve().parents[1]  # the checkout, when run from one
LIBRARIES = ("torch", "torchrl", "tensordict", "mujoco", "numpy", "mol_torchrl")


def _git(*args: str) -> str | None:
    try:
        done = subprocess.run(["git", "-C", str(PACKAGE_ROOT), *args], capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return done.stdout.strip() if done.returncode == 0 else None


def code_version() -> tuple[str | None, bool | None]:
    """The commit of the checkout this package runs from and whether its tracked files differ from
    it (``git status --porcelain --untracked-files=no``); (None, None) outside a git checkout (an
    installed wheel: its version is in ``versions``)."""
    commit = _git("rev-parse", "HEAD")
    if commit is None:
        return None, None
    status = _git("status", "--porcelain", "--untracked-files=no")
    return commit, bool(status) if status is not None else None


def cpu() -> tuple[str, str]:
    """The CPU's model name and flags (Linux's /proc/cpuinfo; the platform's processor string elsewhere)."""
    model, flags = platform.processor() or platform.machine(), ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            if key.strip() == "model name" and model in ("", platform.processor() or platform.machine()):
                model = value.strip()
            elif key.strip() in ("flags", "Features") and not flags:
                flags = value.strip()
    except OSError:
        pass
    return model, flags


def boot_id() -> str | None:
    """This boot's id (Linux: /proc/sys/kernel/random/boot_id), or None where there is none."""
    try:
        return Path("/proc/sys/kernel/random/boot_id").read_text().strip() or None
    except OSError:
        return None


def versions() -> dict[str, str | None]:
    out = {}
    for name in LIBRARIES:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = None
    return out


def provenance() -> dict:
    """The record of where and with what this process runs (JSON-serialisable)."""
    commit, dirty = code_version()
    model, flags = cpu()
    return {"commit": commit, "dirty": dirty, "cpu_model": model, "cpu_flags": flags, "cores": os.cpu_count(),
            "hostname": socket.gethostname(), "boot_id": boot_id(), "python": platform.python_version(),
            "versions": versions()}

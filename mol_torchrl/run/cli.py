"""The recipe's command line, generated from :class:`~mol_torchrl.run.config.Config` by tyro.

Values resolve as the config's defaults, then the preset's, then the flags given. With
``--resume``, the run directory's own config.json is the truth: a flag that would change it is
refused, naming each differing setting, unless it is one a resumed run may change
(``CHANGEABLE_ON_RESUME``: extending the budget, say). Every refusal is one line, exit code 2.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from pathlib import Path

import mol_torchrl
from mol_torchrl.cli import Refusal, refusals, refuse, tyro_cli
from mol_torchrl.run.config import CHANGEABLE_ON_RESUME, PRESETS, RECORDS, Config, flag, flags, validate

PROG = "ppo_mol.py"  # the recipe the refusals name
DESCRIPTION = "Train a command-following quadruped with PPO and a Multi-Objective Learning curriculum."


def given_flags(argv: Sequence[str]) -> set[str]:
    """The settings ``argv`` names (``--no-compile`` names ``compile``), by flat name."""
    names = set()
    for token in argv:
        if token.startswith("--"):
            name = token[2:].split("=", 1)[0].replace("-", "_")
            names.add(name[3:] if name.startswith("no_") and name[3:] in flags() else name)
    return names & set(flags())


def _preset(argv: Sequence[str]) -> str | None:
    """The preset ``argv`` names (the last, as for any flag given twice)."""
    preset = None
    for k, token in enumerate(argv):
        if token == "--preset" and k + 1 < len(argv):
            preset = argv[k + 1]
        elif token.startswith("--preset="):
            preset = token.split("=", 1)[1]
    return preset


def parse_config(argv: Sequence[str] | None = None) -> Config:
    """The config of a new run, or of the run ``--out`` holds with ``--resume``; refused (one line,
    exit code 2) if invalid, before anything is written."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if "--version" in argv:
        print(f"{PROG} (mol_torchrl {mol_torchrl.__version__})")
        raise SystemExit(0)
    preset = _preset(argv)
    if preset is not None and preset not in PRESETS:
        refuse(PROG, f"--preset {preset!r}: expected one of {', '.join(PRESETS)}.")
    preset_values = PRESETS.get(preset, {})
    default = Config.from_flags(**preset_values, preset=preset)
    cfg = tyro_cli(Config, argv, default=default, prog=PROG, description=DESCRIPTION)
    with refusals(PROG):
        if cfg.io.resume:
            cfg = resumed(cfg, given=set(preset_values) | given_flags(argv))
        validate(cfg)
    return cfg


def resumed(cfg: Config, given: set[str]) -> Config:
    """The config of the run in ``cfg.io.out``, with the changeable settings ``given`` by ``cfg``."""
    saved_path = Path(cfg.io.out) / "config.json"
    if not saved_path.is_file():
        raise Refusal(f"--resume: {str(cfg.io.out)!r} holds no run (no config.json); "
                      "start it without --resume, or give the run's --out.")
    try:
        saved = json.loads(saved_path.read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise Refusal(f"--resume: {saved_path} is unreadable ({err}).") from None
    saved = {k: v for k, v in saved.items() if k not in RECORDS}
    unknown = sorted(set(saved) - set(flags()))
    if unknown:
        raise Refusal(f"--resume: {saved_path} has fields this version does not know: {unknown}.")
    try:
        run = Config.from_flags(**saved)
    except (TypeError, ValueError) as err:
        raise Refusal(f"--resume: {saved_path} holds a setting this version cannot read ({err}).") from None
    mine, theirs = cfg.flags(), run.flags()
    differing = sorted(name for name in given if name not in CHANGEABLE_ON_RESUME and mine[name] != theirs[name])
    if differing:
        detail = ", ".join(f"{flag(n)} {mine[n]!r} (the run has {theirs[n]!r})" for n in differing)
        allowed = ", ".join(flag(n) for n in sorted(set(CHANGEABLE_ON_RESUME) - {"resume", "out"}))
        raise Refusal(f"--resume would change the run: {detail}. A resumed run keeps its config; "
                      f"only {allowed} may change.")
    changes = {name: mine[name] for name in given if name in CHANGEABLE_ON_RESUME}
    return run.with_flags(**{**changes, "out": cfg.io.out, "resume": True})

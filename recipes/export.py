"""Export a trained policy for a robot or another simulator: ONNX and/or TorchScript, and a JSON.

    python recipes/export.py --checkpoint runs/ppo_mol                 # both formats, to runs/ppo_mol/export
    python recipes/export.py --checkpoint runs/x/checkpoints/... --format onnx --out policy/

``--checkpoint`` is a run directory (its latest checkpoint) or a checkpoint path. The exported
model is the deterministic actor with its observation normalisation inside: inputs ``observation``
[B, 45] and ``command`` [B, 3] (float32), output ``action`` [B, 12], the Gaussian's mean. Beside it:
``policy.json`` (observation layout, joints, standing pose, action scale, target limits, control
period, command bounds), ``model.xml`` and ``model.mjb`` (the env's compiled MuJoCo model, with the
sensors the observation reads). ``recipes/sim2sim_example.py`` drives it in a plain MuJoCo loop.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import torch
from torchrl.checkpoint import Checkpoint, CheckpointRotation

sys.path.insert(0, str(Path(__file__).parent))
import ppo_mol  # noqa: E402  (the run's config and env are the recipe's)

from mol_torchrl.envs import OBSERVATION_DIM  # noqa: E402
from mol_torchrl.export import write_export  # noqa: E402
from mol_torchrl.ppo import make_actor_critic  # noqa: E402


def resolve(parser: argparse.ArgumentParser, checkpoint: str) -> tuple[Path, Path]:
    """The run directory and the checkpoint path of ``--checkpoint`` (as recipes/play.py reads it)."""
    path = Path(checkpoint)
    run = path if (path / "config.json").exists() else path.parents[1]
    if not (run / "config.json").exists():
        parser.error(f"--checkpoint {checkpoint!r}: no config.json found in it or two levels above.")
    if path == run:
        latest = CheckpointRotation(run / "checkpoints", keep_last=2).latest()
        if latest is None:
            parser.error(f"--checkpoint {checkpoint!r}: the run holds no checkpoint yet.")
        path = latest
    return run, path


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--checkpoint", required=True, help="a run directory or a checkpoint path")
    parser.add_argument("--format", choices=("onnx", "torchscript", "both"), default="both")
    parser.add_argument("--out", default=None, help="directory to write to (default: RUN/export)")
    args = parser.parse_args(argv)

    run, path = resolve(parser, args.checkpoint)
    # the model runs on the CPU whatever trained it; the env here only describes the robot (one simulation)
    cfg = ppo_mol.load_config(run, rerun="off", resume=False, device="cpu", backend="cpu")
    env = ppo_mol.make_env(cfg, 1, seed=0)
    actor, _, _ = make_actor_critic(env.action_spec, OBSERVATION_DIM, std=cfg.std, init_std=cfg.init_std)
    Checkpoint(policy=actor).load(path, components=["policy"])

    out = Path(args.out) if args.out else run / "export"
    formats = ("onnx", "torchscript") if args.format == "both" else (args.format,)
    with torch.no_grad():
        meta = write_export(actor, env, out, formats, checkpoint=str(path.resolve()))
    env.close()
    print(f"exported {path} to {out}: {', '.join(meta['files'].values())}, policy.json, model.xml, model.mjb")
    return meta


if __name__ == "__main__":
    main()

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
from pathlib import Path

import torch

import mol_torchrl
from mol_torchrl.cli import Refusal, first_paragraph
from mol_torchrl.export import write_export
from mol_torchrl.run import RunDir, make_env


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=first_paragraph(__doc__))
    parser.add_argument("--version", action="version", version=f"%(prog)s (mol_torchrl {mol_torchrl.__version__})")
    parser.add_argument("--checkpoint", required=True, help="a run directory or a checkpoint path")
    parser.add_argument("--format", choices=("onnx", "torchscript", "both"), default="both")
    parser.add_argument("--out", default=None, help="directory to write to (default: RUN/export)")
    args = parser.parse_args(argv)

    try:
        run_dir, path = RunDir.open(args.checkpoint)
    except Refusal as err:
        parser.error(str(err))
    # the model runs on the CPU whatever trained it; the env here only describes the robot (one simulation)
    cfg = run_dir.config(rerun="off", resume=False, device="cpu", backend="cpu")
    env = make_env(cfg, 1, seed=0)
    actor = RunDir.load_actor(cfg, env, path)

    out = Path(args.out) if args.out else run_dir.path / "export"
    formats = ("onnx", "torchscript") if args.format == "both" else (args.format,)
    with torch.no_grad():
        meta = write_export(actor, env, out, formats, checkpoint=str(path.resolve()))
    env.close()
    print(f"exported {path} to {out}: {', '.join(meta['files'].values())}, policy.json, model.xml, model.mjb")
    return meta


if __name__ == "__main__":
    main()

"""Drive an exported policy in a plain MuJoCo loop: mujoco, numpy and onnxruntime only (no torch,
TorchRL or mol_torchrl), as a robot's controller would run it.

    python recipes/export.py --checkpoint runs/ppo_mol --format onnx     # writes runs/ppo_mol/export
    python recipes/sim2sim_example.py runs/ppo_mol/export --command 0.5 0 0 --steps 500

The observation is built from ``MjData`` as the env builds it, from the sensors the exported
model carries (``mol_*``: a velocimeter and a gyro at the base, the world's z axis in the base frame,
joint positions and velocities): on a robot, its state estimator, IMU and joint encoders.
``--init`` starts from a saved ``qpos``/``qvel`` (.npz) instead of the standing keyframe;
``--record`` saves the observations and actions (.npz).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import mujoco
import numpy as np
import onnxruntime as ort


def observation(data: mujoco.MjData, meta: dict, last_action: np.ndarray) -> np.ndarray:
    """The 45 features of ``meta["observation_layout"]`` at the current state."""
    sensor = lambda name: data.sensor(f"mol_{name}").data  # noqa: E731
    joints = meta["joint_names"]
    return np.concatenate([
        sensor("lin_vel"),  # base linear velocity, base frame
        sensor("ang_vel"),  # base angular velocity, base frame
        -sensor("world_z"),  # projected gravity: the world's -z axis in the base frame
        np.concatenate([sensor(f"{j}_pos") for j in joints]) - meta["stand"],  # joint angles minus standing
        np.concatenate([sensor(f"{j}_vel") for j in joints]),
        last_action,  # the previous step's action as applied (clipped, dead zone)
    ]).astype(np.float32)


def run(export: Path, command, steps: int, init: Path | None = None) -> dict:
    meta = json.loads((export / "policy.json").read_text())
    model = mujoco.MjModel.from_xml_path(str(export / meta["model_xml"]))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(meta["keyframe"]).id)
    if init is not None:
        state = np.load(init)
        data.qpos[:], data.qvel[:] = state["qpos"], state["qvel"]
    mujoco.mj_forward(model, data)  # the sensors of the starting state
    policy = ort.InferenceSession(str(export / meta["files"]["onnx"]), providers=["CPUExecutionProvider"])
    actuators = [model.actuator(name).id for name in meta["actuator_names"]]
    stand, scale, deadzone = np.asarray(meta["stand"]), meta["action_scale"], meta["action_deadzone"]
    low = np.array([-np.inf if v is None else v for v in meta["ctrl_low"]])  # None: unlimited
    high = np.array([np.inf if v is None else v for v in meta["ctrl_high"]])
    substeps = round(meta["control_period"] / model.opt.timestep)
    command = np.asarray(command, dtype=np.float32)[None]

    last_action = np.zeros(len(actuators), dtype=np.float32)
    observations, actions = [observation(data, meta, last_action)], []
    for _ in range(steps):
        action = policy.run(["action"], {"observation": observations[-1][None], "command": command})[0][0]
        last_action = np.clip(action, -1.0, 1.0)
        last_action[np.abs(last_action) < deadzone] = 0.0
        data.ctrl[actuators] = np.clip(stand + scale * last_action, low, high)
        mujoco.mj_step(model, data, nstep=substeps)
        # mj_step leaves the sensors at the state before its last substep; the policy sees the new state
        mujoco.mj_forward(model, data)
        observations.append(observation(data, meta, last_action))
        actions.append(action)
    return {"observations": np.stack(observations), "actions": np.stack(actions), "qpos": data.qpos.copy(),
            "base_height": float(data.sensor("mol_base_pos").data[2])}


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=" ".join(__doc__.split("\n\n")[0].split()))  # no mol_torchrl here
    parser.add_argument("export", type=Path, help="the directory recipes/export.py wrote")
    parser.add_argument("--command", type=float, nargs=3, default=[0.0, 0.0, 0.0], metavar=("VX", "VY", "WZ"))
    parser.add_argument("--steps", type=int, default=250, help="control steps")
    parser.add_argument("--init", type=Path, default=None, help=".npz with the starting qpos and qvel")
    parser.add_argument("--record", type=Path, default=None, help=".npz to save observations and actions to")
    args = parser.parse_args(argv)
    result = run(args.export, args.command, args.steps, args.init)
    if args.record:
        np.savez(args.record, **result)
    obs = result["observations"]
    print(f"{args.steps} steps: base height {result['base_height']:.3f} m, "
          f"mean base velocity {np.round(obs[1:, :3].mean(0).astype(float), 3).tolist()} (body frame)")
    return result


if __name__ == "__main__":
    main()

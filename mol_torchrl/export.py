"""Taking a trained policy out of the project: the deterministic actor as ONNX and TorchScript,
with what a robot (or another simulator) needs to run it written beside it.

The exported model is the actor's network alone, as a plain ``nn.Module``: ``(observation [B, 45],
command [B, 3]) -> action [B, 12]`` (the observation is the env's: 45 features, plus the height
scan's points on a terrain that has one), the Gaussian's mean ``loc`` (the action the recipe
evaluates with). The observation normalisation (:class:`~mol_torchrl.ppo.RunningNorm`'s running mean and
variance, buffers of the network) is inside it, so it takes the raw features. What it leaves to the
caller, the JSON spells out: the feature layout, ``ctrl = clip(stand + action_scale * a, ctrl_low,
ctrl_high)`` with ``a = clip(action, -1, 1)`` (and the scenario's dead zone), the control period.

Examples:
    >>> import torch
    >>> from torchrl.data import Bounded
    >>> from mol_torchrl.ppo import make_actor_critic
    >>> from mol_torchrl.export import DeterministicActor
    >>> actor, _, _ = make_actor_critic(Bounded(-1.0, 1.0, shape=(4, 12)), 45)
    >>> DeterministicActor.of(actor)(torch.zeros(2, 45), torch.zeros(2, 3)).shape
    torch.Size([2, 12])
"""

from __future__ import annotations

import copy
import json
import math
import warnings
from pathlib import Path

import mujoco
import torch
from torch import nn

from mol_torchrl.envs import OBSERVATION_DIM
from mol_torchrl.envs.model import DEFAULT_MODEL, add_feature_sensors
from mol_torchrl.ppo import NormalizedMLP
from mol_torchrl.task import velocity_command_of

INPUTS, OUTPUT = ("observation", "command"), "action"
# opset 18: what the installed onnx and onnxruntime support and torch's exporter emits natively, and old enough
# for the onnxruntime builds robots carry (1.14 and later)
OPSET = 18
FORMATS = {"onnx": "policy.onnx", "torchscript": "policy.pt"}
FEATURE_UNITS = {  # what each observation feature is, for whoever builds it on a robot
    "lin_vel": "base linear velocity in the base frame (m/s)",
    "ang_vel": "base angular velocity in the base frame (rad/s): a gyro",
    "projected_gravity": "unit gravity vector (world -z) in the base frame",
    "joint_offset": "joint angles minus the standing pose (rad), joint_names order",
    "joint_vel": "joint velocities (rad/s), joint_names order",
    "last_action": "the previous step's action after clip to [-1, 1] and the dead zone (0 after a reset)",
    "height_scan": "the base's height above the terrain (m) at a grid of points around it, turned with its yaw "
                   "(mol_torchrl.envs.terrain.Terrain.scan)",
}


class DeterministicActor(nn.Module):
    """The actor's mean action: RunningNorm then the MLP, without the Gaussian's scale (both of
    :func:`~mol_torchrl.ppo.make_actor_critic`'s scale heads pass ``loc`` through unchanged), so that
    the graph traces to plain tensor ops. Shares the actor's parameters and normaliser buffers.
    ``observation_dim``: the env's (``env.observation_dim``), the rest of the input is the command."""

    def __init__(self, net: NormalizedMLP, observation_dim: int = OBSERVATION_DIM):
        super().__init__()
        self.norm, self.mlp = net.norm, net.mlp
        self.observation_dim = observation_dim

    @classmethod
    def of(cls, actor, observation_dim: int = OBSERVATION_DIM) -> DeterministicActor:
        """The deterministic actor of a :func:`~mol_torchrl.ppo.make_actor_critic` actor (the network
        :func:`~mol_torchrl.ppo.collection_policy` calls)."""
        return cls(actor.module[0].module, observation_dim)

    def forward(self, observation: torch.Tensor, command: torch.Tensor) -> torch.Tensor:
        return self.mlp(self.norm(observation, command))


def _example(module: DeterministicActor, batch: int) -> tuple[torch.Tensor, torch.Tensor]:
    command_dim = module.norm.mean.shape[0] - module.observation_dim
    return torch.zeros(batch, module.observation_dim), torch.zeros(batch, command_dim)


def export_onnx(module: DeterministicActor, path: str | Path, opset: int = OPSET) -> Path:
    """ONNX through torch's dynamo exporter (``torch.export``, then onnxscript), batch axis dynamic."""
    batch = torch.export.Dim("batch")
    with warnings.catch_warnings():  # the exporter notes that both inputs share the one batch axis: they do
        warnings.filterwarnings("ignore", message=".*shares the same shape constraints")
        # an example batch of 2: torch.export specialises a dimension of size 1
        torch.onnx.export(module, _example(module, 2), str(path), input_names=list(INPUTS), output_names=[OUTPUT],
                          opset_version=opset, dynamo=True, external_data=False, verbose=False,
                          dynamic_shapes={name: {0: batch} for name in INPUTS})
    return Path(path)


def export_torchscript(module: DeterministicActor, path: str | Path) -> Path:
    """TorchScript by ``torch.jit.trace`` (loadable from C++ by ``torch::jit::load``): the network has no
    control flow, so the trace is the whole computation, for any batch size (checked on a second one)."""
    with torch.no_grad():
        traced = torch.jit.trace(module, _example(module, 2), check_inputs=[_example(module, 5)])
    traced.save(str(path))
    return Path(path)


def model_xml(env, model_path: str | Path = DEFAULT_MODEL) -> str:
    """The MJCF of the env's compiled model: ``model_path`` with the feature sensors and timestep
    :func:`~mol_torchrl.envs.load_quadruped` adds, and the compiled model's values (a scenario's
    confined joints) copied back. XML keeps 6-7 significant digits and the compiler rederives the
    constants of a confined joint's new armature: exact only for unconfined scenarios, where the
    MJB beside it (:func:`write_export`) is exact for every scenario but tied to this MuJoCo version.
    On a terrain, its heightfield replaces the floor here too (its heights inline: megabytes)."""
    quadruped = env.base_env.quadruped
    spec = mujoco.MjSpec.from_file(str(model_path))
    spec.option.timestep = quadruped.mj.opt.timestep
    add_feature_sensors(spec, quadruped.base_body_id, quadruped.joint_names)
    if quadruped.terrain is not None:
        quadruped.terrain.attach(spec)
    spec.compile()
    spec.copy_back(quadruped.mj)
    return spec.to_xml()


def _finite_or_none(values) -> list:
    return [float(v) if math.isfinite(v) else None for v in values]  # JSON has no infinity; None: unlimited


def metadata(env) -> dict:
    """What running the policy needs, from the recipe's env (``TransformedEnv(QuadrupedEnv, VelocityCommand)``)."""
    base, space = env.base_env, velocity_command_of(env).space
    quadruped, cfg = base.quadruped, base.config
    layout, start = [], 0
    for name, size in base.observation_layout:
        layout.append({"name": name, "start": start, "size": size, "what": FEATURE_UNITS[name]})
        start += size
    actuators = [mujoco.mj_id2name(quadruped.mj, mujoco.mjtObj.mjOBJ_ACTUATOR, int(i)) for i in quadruped.act_idx]
    return {
        "inputs": {"observation": [None, start], "command": [None, space.dim]},
        "output": {OUTPUT: [None, len(actuators)]},
        "normalisation": "inside the model: feed the raw features",
        "observation_layout": layout,
        "command": {"names": list(space.names), "low": space.low.tolist(), "high": space.high.tolist()},
        "joint_names": list(quadruped.joint_names),
        "actuator_names": actuators,  # position actuators, same order
        "stand": quadruped.stand.tolist(),
        "action_scale": cfg.action_scale,
        "action_deadzone": base.scenario.action_deadzone,
        "ctrl_low": _finite_or_none(quadruped.ctrl_low),  # the scenario's confinements included
        "ctrl_high": _finite_or_none(quadruped.ctrl_high),
        "position_target": "clip(stand + action_scale * a, ctrl_low, ctrl_high), a = clip(action, -1, 1) "
                           "with |a| < action_deadzone set to 0",
        "control_period": cfg.control_period,
        "timestep": cfg.timestep,
        "substeps": cfg.substeps,
        "scenario": base.scenario.name,
        "keyframe": mujoco.mj_id2name(quadruped.mj, mujoco.mjtObj.mjOBJ_KEY, quadruped.keyframe),
        "fall": {"tilt_degrees": cfg.fall_tilt_degrees, "height": cfg.fall_height},
    }


def write_export(actor, env, out: str | Path, formats=("onnx", "torchscript"), **extra) -> dict:
    """Export ``actor`` in ``formats`` to ``out``, with ``policy.json`` (:func:`metadata`, the files,
    ``extra``), ``model.xml`` (:func:`model_xml`) and ``model.mjb`` (the compiled model, exact)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    # a copy: eval mode leaves the actor as it was
    module = copy.deepcopy(DeterministicActor.of(actor, env.base_env.observation_dim)).eval()
    writers = {"onnx": export_onnx, "torchscript": export_torchscript}
    files = {fmt: writers[fmt](module, out / FORMATS[fmt]).name for fmt in formats}
    (out / "model.xml").write_text(model_xml(env))
    mujoco.mj_saveModel(env.base_env.quadruped.mj, str(out / "model.mjb"), None)
    meta = {"files": files, "model_xml": "model.xml", "model_mjb": "model.mjb", **extra, **metadata(env)}
    (out / "policy.json").write_text(json.dumps(meta, indent=2, allow_nan=False))
    return meta

"""Batched quadruped simulation on mujoco-warp: the physics on a CUDA GPU (or Warp's CPU device).

:class:`WarpQuadrupedSim` is :class:`~mol_torchrl.envs.physics.cpu.QuadrupedSim`'s counterpart under
the same :class:`~mol_torchrl.envs.physics.base.Simulator` contract (whose actions-to-targets mapping,
step counter, instability handling and fall rule it shares), with
every array a torch view of mujoco-warp's own device memory (``wp.to_torch``: no copy, no trip
through the host). On CUDA, warp works on its own stream ordered against torch's current stream
by events (no host wait), and the substeps of a control step are captured once as a CUDA graph;
a step synchronises with the host once, to learn whether any simulation went unstable.

Warp simulates in float32 (MuJoCo's C engine in float64), so the two backends agree closely, not
bit for bit (``tests/test_warp.py`` states the tolerance).
"""

from __future__ import annotations

from contextlib import contextmanager

import numpy as np
import torch

from mol_torchrl.envs.config import QuadrupedConfig
from mol_torchrl.envs.model import QuadrupedModel
from mol_torchrl.envs.physics.base import Simulator
from mol_torchrl.envs.scenarios import Scenario

# MuJoCo's C engine resets a simulation whose qpos, qvel or qacc is NaN, inf or beyond 1e10
# (mjMAXVAL); mujoco-warp does not check, so this backend does it in torch after each control step.
_MAX_VALUE = 1e10


def import_warp():
    """warp and mujoco_warp, or an error that says how to get them."""
    try:
        import mujoco_warp
        import warp
    except ImportError as err:
        raise ImportError(
            f"backend='warp' needs mujoco-warp and warp-lang ({err}); install them with "
            "`pip install -e '.[warp]'`, or use backend='cpu'."
        ) from None
    warp.config.log_level = warp.LOG_WARNING  # no line per compiled or loaded module
    return warp, mujoco_warp


def warp_device(device: torch.device) -> str:
    """The Warp device of a torch device, with a clear error when it is not usable."""
    if device.type == "cuda":
        if not torch.cuda.is_available():
            raise RuntimeError(f"device={str(device)!r}: torch sees no CUDA device; use device='cpu' (Warp's CPU "
                               "device, slow) or backend='cpu'.")
        return f"cuda:{device.index if device.index is not None else torch.cuda.current_device()}"
    if device.type == "cpu":
        return "cpu"
    raise ValueError(f"device={str(device)!r}: the warp backend runs on 'cuda' or 'cpu'.")


class WarpQuadrupedSim(Simulator):
    """N simulations of one quadruped model on mujoco-warp, stepped together.

    Args:
        model, num_envs, scenario, config: see :class:`~mol_torchrl.envs.physics.base.Simulator`.
        device: ``"cuda"`` (or Warp's slow ``"cpu"`` device, for tests).
        seed: seed of the reset noise (a torch generator on the device).
        nconmax, njmax: contacts and constraint rows allocated per world (mujoco-warp preallocates).
    """

    def __init__(
        self,
        model: QuadrupedModel,
        num_envs: int,
        scenario: Scenario,
        config: QuadrupedConfig,
        *,
        device: torch.device | str = "cuda",
        seed: int | None = None,
        nconmax: int = 48,
        njmax: int = 192,
    ):
        super().__init__(model, num_envs, scenario, config)
        wp, mjw = import_warp()
        self._wp, self._mjw = wp, mjw
        self.device = torch.device(device)
        self._wp_device = warp_device(self.device)
        self._stream = None if self.device.type != "cuda" else wp.Stream(self._wp_device)
        with self._scope():
            self.m = mjw.put_model(model.mj)
            self.d = mjw.make_data(model.mj, nworld=num_envs, nconmax=nconmax, njmax=njmax)
            self._key = wp.zeros(num_envs, dtype=int)
        # torch views of warp's arrays: writing them writes the simulation
        self.qpos = wp.to_torch(self.d.qpos)
        self.qvel = wp.to_torch(self.d.qvel)
        self.qacc = wp.to_torch(self.d.qacc)
        self.ctrl = wp.to_torch(self.d.ctrl)
        self.sensordata = wp.to_torch(self.d.sensordata)
        self._keys = wp.to_torch(self._key)
        as_t = lambda a, dtype=torch.long: torch.as_tensor(a, dtype=dtype, device=self.device)  # noqa: E731
        self._act_idx, self._qpos_idx, self._dof_idx = as_t(model.act_idx), as_t(model.qpos_idx), as_t(model.dof_idx)
        self._joint_low, self._joint_high = as_t(model.joint_low, torch.float32), as_t(model.joint_high, torch.float32)
        self._generator = torch.Generator(device=self.device)
        self.set_seed(seed)
        self._graph = None  # the captured substeps (CUDA only)
        self._setup_arrays()
        self.reset()

    def _array(self, values: np.ndarray) -> torch.Tensor:
        values = torch.as_tensor(values, device=self.device)
        return values.float() if values.is_floating_point() else values

    def _convert(self, x) -> torch.Tensor:
        x = torch.as_tensor(x, device=self.device)
        return x.detach().float() if x.is_floating_point() else x

    def _substeps(self) -> None:
        for _ in range(self.substeps):
            self._mjw.step(self.m, self.d)

    @contextmanager
    def _scope(self):
        """Run warp work on this sim's device; on CUDA, on its own stream, after torch's pending
        work and before torch's next (the stream waits on each other through events)."""
        wp = self._wp
        with wp.ScopedDevice(self._wp_device):
            if self._stream is None:
                yield
                return
            torch_stream = wp.stream_from_torch(torch.cuda.current_stream(self.device))
            self._stream.wait_stream(torch_stream)
            with wp.ScopedStream(self._stream, sync_enter=False):
                yield
            torch_stream.wait_stream(self._stream)

    def _advance(self, targets: torch.Tensor) -> torch.Tensor:
        self.ctrl[:, self._act_idx] = targets
        with self._scope():
            if self._stream is None:
                self._substeps()
            elif self._graph is None:  # one graph launch instead of substeps x dozens of kernel launches
                self._substeps()  # the first run compiles every kernel, which a capture cannot
                with self._wp.ScopedCapture(stream=self._stream) as capture:
                    self._substeps()
                self._graph = capture.graph
            else:
                self._wp.capture_launch(self._graph, stream=self._stream)
        # mujoco-warp runs none of MuJoCo's checks: NaN, inf or past 1e10 in the state is instability
        state = torch.cat((self.qpos, self.qvel, self.qacc), dim=1)
        return ~torch.isfinite(state).all(1) | (state.abs() > _MAX_VALUE).any(1)

    def _reset_states(self, mask: torch.Tensor | None, tiles=None) -> None:  # no terrain here: tiles is None
        n, noise = self.num_envs, self.config.reset_noise
        mask = torch.ones(n, dtype=torch.bool, device=self.device) if mask is None else mask.bool()
        self._keys.copy_(torch.where(mask, self.model.keyframe, -1))  # worlds with key -1 are left alone
        with self._scope():
            self._mjw.reset_data_keyframe(self.m, self.d, self._key)
        if noise > 0:
            u = lambda *shape: (torch.rand(*shape, generator=self._generator, device=self.device) * 2 - 1)  # noqa: E731
            joints = self.qpos[:, self._qpos_idx] + noise * u(n, 12)
            joints = torch.maximum(torch.minimum(joints, self._joint_high), self._joint_low)
            self.qpos[:, self._qpos_idx] = torch.where(mask[:, None], joints, self.qpos[:, self._qpos_idx])
            self.qvel.copy_(torch.where(mask[:, None], noise * u(*self.qvel.shape), self.qvel))
        self.forward()

    def forward(self) -> None:
        """Recompute derived quantities (sensors included) of the current qpos and qvel."""
        with self._scope():
            self._mjw.forward(self.m, self.d)

    def features_block(self) -> torch.Tensor:
        r = rotation_matrices(self.qpos[:, 3:7])
        lin_vel = torch.einsum("nji,nj->ni", r, self.qvel[:, 0:3])  # R^T v: world -> body
        parts = feature_parts(self.qpos, self.qvel, r, lin_vel, self._qpos_idx, self._dof_idx, self._stand,
                              self.last_action)
        return torch.cat(parts, dim=1).float()

    def base_contact(self) -> torch.Tensor:
        if self.model.base_touch_adr is None:
            return torch.zeros(self.num_envs, dtype=torch.bool, device=self.device)
        return self.sensordata[:, self.model.base_touch_adr] > 0

    def set_seed(self, seed: int | None) -> None:
        self._generator.manual_seed(seed if seed is not None else int(torch.seed()))

    def rng_state(self) -> dict:
        return {"torch_generator": self._generator.get_state().tolist()}

    def set_rng_state(self, state: dict) -> None:
        self._generator.set_state(torch.tensor(state["torch_generator"], dtype=torch.uint8))


def feature_parts(qpos, qvel, rotation, lin_vel, qpos_idx, dof_idx, stand, last_action) -> tuple:
    """The tensors of ``simulator.FEATURES`` in order, from qpos and qvel (mujoco-warp's sensors lag
    a substep behind the state after a step, so this backend derives the features itself; the
    parity test holds it to the CPU backend's sensors)."""
    joint_pos = qpos[:, qpos_idx]
    return (
        lin_vel,
        qvel[:, 3:6],
        -rotation[:, 2, :],
        joint_pos - stand,
        qvel[:, dof_idx],
        last_action,
        lin_vel[:, :2],
        qvel[:, 5:6],
        qpos[:, 2:3],
        rotation[:, :, 2],
        joint_pos,
    )


def rotation_matrices(quat: torch.Tensor) -> torch.Tensor:
    """[N, 3, 3] body-to-world rotations from [N, 4] unit quaternions (w, x, y, z)."""
    w, x, y, z = quat.unbind(-1)
    return torch.stack(
        (
            torch.stack((1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)), -1),
            torch.stack((2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)), -1),
            torch.stack((2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)), -1),
        ),
        -2,
    )

"""The robot for Rerun: MuJoCo geoms as Rerun primitives, and body poses from recorded states."""

from __future__ import annotations

import mujoco
import numpy as np

from mol_torchrl.viz.lazy import rr


def _xyzw(quat_wxyz: np.ndarray) -> np.ndarray:
    return np.concatenate((quat_wxyz[..., 1:], quat_wxyz[..., :1]), axis=-1)


def geom_archetypes(model: mujoco.MjModel) -> dict[int, list[tuple[str, object]]]:
    """Per body (not the world), its visible geoms as (name, Rerun archetype) in the body frame."""
    out: dict[int, list[tuple[str, object]]] = {}
    for g in range(model.ngeom):
        body = int(model.geom_bodyid[g])
        if body == 0:
            continue  # the floor: the viewer draws its own grid
        kind, size = model.geom_type[g], model.geom_size[g]
        pos, quat = model.geom_pos[g], _xyzw(model.geom_quat[g])
        color = (np.asarray(model.geom_rgba[g]) * 255).astype(np.uint8)
        if kind == mujoco.mjtGeom.mjGEOM_BOX:
            arch = rr.Boxes3D(half_sizes=[size], centers=[pos], quaternions=[quat], colors=[color], fill_mode="solid")
        elif kind == mujoco.mjtGeom.mjGEOM_SPHERE:
            arch = rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], centers=[pos], colors=[color], fill_mode="solid")
        elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
            rot = np.zeros(9)
            mujoco.mju_quat2Mat(rot, model.geom_quat[g])
            start = pos - rot.reshape(3, 3)[:, 2] * size[1]  # Rerun's capsule runs along +z from its origin
            arch = rr.Capsules3D(lengths=[2 * size[1]], radii=[size[0]], translations=[start], quaternions=[quat],
                                 colors=[color])
        elif kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
            arch = rr.Cylinders3D(lengths=[2 * size[1]], radii=[size[0]], centers=[pos], quaternions=[quat],
                                  colors=[color])
        else:
            continue
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom{g}"
        out.setdefault(body, []).append((name, arch))
    return out


def body_poses(model: mujoco.MjModel, qpos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World positions [T, nbody, 3] and quaternions (x, y, z, w) [T, nbody, 4] of every body for
    a sequence of states [T, nq], by MuJoCo's forward kinematics."""
    data = mujoco.MjData(model)
    pos = np.empty((qpos.shape[0], model.nbody, 3))
    quat = np.empty((qpos.shape[0], model.nbody, 4))
    for t, q in enumerate(qpos):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        pos[t], quat[t] = data.xpos, _xyzw(data.xquat)
    return pos, quat

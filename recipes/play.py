"""Play back a trained policy: stream its gait to Rerun and save an MP4.

    python recipes/play.py --checkpoint runs/ppo_mol --command 0.5 0 0
    python recipes/play.py --checkpoint runs/ppo_mol --sweep --rerun save:sweep.rrd
    python recipes/play.py --checkpoint runs/ppo_mol --command 0 0 1 --video turn.mp4
    python recipes/play.py --checkpoint docs/assets/walker --command 0.5 0 0 --rerun off --frames docs/assets/walker.png
    python recipes/play.py --checkpoint runs/rough --terrain steps 0.5 --frames steps.png   # a run on --scenario rough

``--checkpoint`` is a run directory (its latest checkpoint) or a checkpoint path. ``--sweep``
plays the 8 octant centres and standing still side by side. The MP4 of the first command comes
from MuJoCo's offscreen renderer (EGL) and PyAV; where either is missing, the script says why.
A run on a terrain plays every command on one tile, ``--terrain TYPE DIFFICULTY`` (a type's name
or index; by default the first type at difficulty 0.5); the renderer draws the heightfield, its
camera tracks the base, and the viewer shows the heightfield under the robots.
"""

from __future__ import annotations

import os

if "DISPLAY" not in os.environ:  # MuJoCo picks its GL backend when first imported (torchrl does): EGL
    os.environ.setdefault("MUJOCO_GL", "egl")

import argparse
import itertools
from pathlib import Path

import numpy as np
import torch
from tensordict import TensorDict
from torchrl.envs import ExplorationType, set_exploration_type

import mol_torchrl
from mol_torchrl.cli import Refusal, first_paragraph
from mol_torchrl.run import RunDir, make_env
from mol_torchrl.task import terrain_task_of
from mol_torchrl.viz import RerunStream

SWEEP = [[0.0, 0.0, 0.0]] + [[sx * 0.5, sy * 0.5, sz * 0.5] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]


def render_states(model, qpos: np.ndarray, height: int, width: int):
    """Frames [H, W, 3] of states [T, nq] seen by a camera tracking the base, one at a time;
    raises where MuJoCo's offscreen renderer is unavailable (no EGL, OSMesa or display)."""
    import mujoco

    from mol_torchrl.envs.render import offscreen_renderer  # headless: EGL whatever MuJoCo picked

    renderer = offscreen_renderer(model, height, width)
    data, camera = mujoco.MjData(model), mujoco.MjvCamera()
    camera.type, camera.trackbodyid, camera.distance, camera.elevation = mujoco.mjtCamera.mjCAMERA_TRACKING, 1, 1.6, -20
    try:
        for q in qpos:
            data.qpos[:] = q
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera)
            yield renderer.render()
    finally:
        renderer.close()


def write_video(model, qpos: np.ndarray, path: Path, fps: int) -> str:
    """Render states [T, nq] with a tracking camera into an MP4; return what happened."""
    try:
        import av
    except ImportError:
        return "no MP4: PyAV is not installed (pip install av)"
    frames = render_states(model, qpos, 480, 640)
    try:
        first = next(frames)
    except Exception as err:  # no OpenGL: no EGL, OSMesa or display
        return f"no MP4: MuJoCo's offscreen renderer is unavailable ({err})"
    with av.open(str(path), "w") as container:
        video = container.add_stream("libx264", rate=fps)
        video.width, video.height, video.pix_fmt = 640, 480, "yuv420p"
        for image in itertools.chain([first], frames):  # one frame in memory at a time
            container.mux(video.encode(av.VideoFrame.from_ndarray(image, format="rgb24")))
        container.mux(video.encode())
    return f"saved {path} ({len(qpos)} frames at {fps} fps)"


def write_frames(model, qpos: np.ndarray, path: Path, count: int) -> str:
    """``count`` frames of states [T, nq], evenly spaced, side by side in one PNG; what happened."""
    from mol_torchrl.plots import plt

    picked = qpos[np.linspace(0, len(qpos) - 1, count).round().astype(int)]
    try:
        frames = list(render_states(model, picked, 240, 320))
    except Exception as err:  # no OpenGL: no EGL, OSMesa or display
        return f"no frames: MuJoCo's offscreen renderer is unavailable ({err})"
    plt.imsave(path, np.concatenate(frames, axis=1))
    return f"saved {path} ({count} frames)"


def terrain_tile(given: tuple[str, str], types: tuple[str, ...]) -> list[float]:
    """(type index, difficulty) of ``--terrain TYPE DIFFICULTY``; refused, naming what was expected."""
    name, difficulty = given
    index = types.index(name) if name in types else int(name) if name.isdigit() else -1
    try:
        d = float(difficulty)
    except ValueError:
        d = float("nan")
    if not (0 <= index < len(types) and 0.0 <= d <= 1.0):
        raise ValueError(f"--terrain {name} {difficulty}: expected a type of {list(types)} (or its index) and a "
                         "difficulty in [0, 1].")
    return [float(index), d]


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=first_paragraph(__doc__))
    parser.add_argument("--version", action="version", version=f"%(prog)s (mol_torchrl {mol_torchrl.__version__})")
    parser.add_argument("--checkpoint", required=True, help="a run directory or a checkpoint path")
    parser.add_argument("--command", type=float, nargs=3, action="append", metavar=("VX", "VY", "WZ"))
    parser.add_argument("--sweep", action="store_true", help="the 8 octant centres and standing still")
    parser.add_argument("--steps", type=int, default=None, help="control steps (default: one episode)")
    parser.add_argument("--rerun", default="spawn", help="spawn | serve | save:PATH | off")
    parser.add_argument("--video", default=None, help="MP4 path for the first command")
    parser.add_argument("--frames", default=None, help="PNG path: a strip of frames of the first command")
    parser.add_argument("--frame-count", type=int, default=6, help="frames in the --frames strip")
    parser.add_argument("--terrain", nargs=2, metavar=("TYPE", "DIFFICULTY"), default=None,
                        help="a terrain run's tile: a type (name or index) and a difficulty in [0, 1]")
    args = parser.parse_args(argv)

    try:
        run_dir, checkpoint = RunDir.open(args.checkpoint)
    except Refusal as err:
        parser.error(str(err))
    cfg = run_dir.config(rerun=args.rerun, resume=False)
    commands = torch.tensor(SWEEP if args.sweep else (args.command or [[0.5, 0.0, 0.0]]), dtype=torch.float32)
    env = make_env(cfg, len(commands), seed=0, tracked=tuple(range(len(commands))))
    actor = RunDir.load_actor(cfg, env, checkpoint)

    steps = args.steps or cfg.env.episode_steps
    reset = TensorDict(command=commands, batch_size=[len(commands)])  # the commands, as reset state
    terrain = env.base_env.terrain
    if terrain is not None:  # every command on the tile asked for; a fall restarts on it
        try:
            tile = terrain_tile(args.terrain or ("0", "0.5"), terrain.config.types)
        except ValueError as err:
            parser.error(str(err))
        reset.set("terrain", torch.tensor([tile]).expand(len(commands), 2))
        terrain_task_of(env).set_source(reset["terrain"])
        print(f"on the tile nearest {terrain.config.types[int(tile[0])]} at difficulty {tile[1]:g}")
    elif args.terrain:
        parser.error(f"--terrain: the run at {args.checkpoint} is on flat ground (--scenario {cfg.env.scenario}).")
    start = env.reset(reset)
    with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
        rollout = env.rollout(steps, actor, break_when_any_done=False, auto_reset=False, tensordict=start)
    qpos = env.transform[-1].take()
    achieved = rollout["next", "velocity"].mean(1)
    for c, v in zip(commands.tolist(), achieved.tolist()):
        print(f"command {np.round(c, 2).tolist()} -> mean achieved {np.round(v, 2).tolist()}")

    stream = RerunStream(args.rerun, model=env.base_env.quadruped.mj, app_id="mol_torchrl_play", terrain=terrain)
    nxt = rollout["next"]
    stream.log_gait(0, qpos, commands.numpy(), nxt["velocity"].numpy(), nxt["joint_pos"].numpy(),
                    foot_geoms=env.base_env.quadruped.foot_geom_ids)
    stream.close()
    if args.frames:
        print(write_frames(env.base_env.quadruped.mj, qpos[0], Path(args.frames), args.frame_count))
    if args.video:
        print(write_video(env.base_env.quadruped.mj, qpos[0], Path(args.video), round(1 / cfg.env.control_period)))


if __name__ == "__main__":
    main()

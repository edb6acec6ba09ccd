"""Streaming training to the Rerun viewer: populations, Pareto ranks, objective space, curves, gaits.

    stream = RerunStream("serve")            # or "spawn", "save:run.rrd", "off"
    stream.log_generation(generation, population, fitness)
    stream.log_scalars(step, {"reward/total": 0.8})
    stream.log_gait(step, qpos, command, velocity)

On a terrain, ``RerunStream(mode, terrain=env.base_env.terrain)`` draws its heightfield under the
robots and a population's tiles in the (type, difficulty) plane.

Every call is cheap and never raises: if the viewer goes away (or logging fails), one warning is
printed and the stream turns itself off, so training goes on.
"""

from __future__ import annotations

import functools
import warnings

import mujoco
import numpy as np

from mol_torchrl.curriculum.objective_space import ObjectiveSpace
from mol_torchrl.curriculum.pareto import front_order
from mol_torchrl.task.command_space import CommandSpace
from mol_torchrl.viz.blueprint import default_blueprint
from mol_torchrl.viz.lazy import rr
from mol_torchrl.viz.robot import body_poses, geom_archetypes
from mol_torchrl.viz.terrain import terrain_mesh, tile_points

MODES = ("off", "spawn", "serve", "save:PATH")


def rank_colors(ranks: np.ndarray) -> np.ndarray:
    """Pareto rank (or :func:`front_order`) -> RGB: rank 0's most isolated bright yellow, more
    crowded and later fronts through green to dark purple."""
    import matplotlib

    ranks = np.asarray(ranks, dtype=float)
    t = ranks / max(float(ranks.max()), 1.0)
    return (matplotlib.colormaps["viridis_r"](t)[:, :3] * 255).astype(np.uint8)


def _never_raises(method):
    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        if not self.enabled:
            return None
        try:
            return method(self, *args, **kwargs)
        except Exception as err:  # the viewer went away, a disk filled up...: training goes on
            warnings.warn(f"Rerun streaming stopped ({type(err).__name__}: {err}); training goes on.", stacklevel=2)
            self.enabled = False
            return None

    return wrapper


def parse_mode(mode: str) -> tuple[str, str | None]:
    if mode in ("off", "spawn", "serve"):
        return mode, None
    if mode.startswith("save:") and len(mode) > 5:
        return "save", mode[5:]
    raise ValueError(f"--rerun {mode!r}: expected one of {', '.join(MODES)}.")


class RerunStream:
    """A Rerun recording for one training run (or a playback).

    Args:
        mode: ``"off"``, ``"spawn"`` (native viewer), ``"serve"`` (gRPC server + web viewer on
            localhost; the URL is printed) or ``"save:PATH"`` (an .rrd file).
        space: the command space (for the grid and the bounds).
        model: the MuJoCo model of the robot, for gait traces.
        web_port, grpc_port: ports for ``serve``.
        terrain: the env's :class:`~mol_torchrl.envs.terrain.Terrain` (None: flat ground): its
            heightfield is drawn under the robots (static, once; the robots then stand where they
            walk, not side by side), and populations with ``terrain`` are drawn in the
            (type, difficulty) plane too, over the grid of tiles.
    """

    def __init__(self, mode: str = "off", *, space: CommandSpace | None = None, model: mujoco.MjModel | None = None,
                 app_id: str = "mol_torchrl", web_port: int | None = None, grpc_port: int | None = None,
                 terrain=None):
        self.mode, self.path = parse_mode(mode)
        self.terrain = terrain
        self.enabled = self.mode != "off"
        self.space = space or CommandSpace()
        self.objective_space = ObjectiveSpace(self.space.dim, self.space)
        self.model = model
        self.url: str | None = None
        self._robots_logged: set[int] = set()
        if not self.enabled:
            return
        self.rec = rr.RecordingStream(app_id)
        blueprint = default_blueprint(terrain=terrain is not None)
        if self.mode == "save":
            self.rec.save(self.path, default_blueprint=blueprint)
        elif self.mode == "spawn":
            self.rec.spawn(default_blueprint=blueprint)
        else:
            uri = self.rec.serve_grpc(grpc_port=grpc_port, default_blueprint=blueprint)
            rr.serve_web_viewer(web_port=web_port, open_browser=False, connect_to=uri)
            self.url = f"http://localhost:{web_port or 9090}/?url={uri}"
            print(f"Rerun web viewer: {self.url}", flush=True)
        self._log_static()

    # ---------------------------------------------------------------- static scene
    @_never_raises
    def _log_static(self) -> None:
        grid = self.space.grid(5).numpy()
        self.rec.log("command_space/grid", rr.Points3D(grid, colors=[90, 90, 110], radii=0.008), static=True)
        low, high = self.space.low.numpy(), self.space.high.numpy()
        self.rec.log("command_space/bounds", rr.Boxes3D(mins=[low], sizes=[high - low], colors=[70, 70, 90],
                                                        fill_mode="majorwireframe"),
                     static=True)
        vertices = self.objective_space.vertices.numpy()
        labels = [f"o{i}" for i in range(len(vertices))]
        self.rec.log("objective_space/vertices", rr.Points3D(vertices[:, :3], colors=[230, 80, 60], radii=0.04,
                                                             labels=labels), static=True)
        theta = np.linspace(0, 2 * np.pi, 65)
        circles = []
        for axis in range(3):  # three great circles of the unit sphere
            c = np.zeros((65, 3))
            c[:, (axis + 1) % 3], c[:, (axis + 2) % 3] = np.cos(theta), np.sin(theta)
            circles.append(c)
        self.rec.log("objective_space/sphere", rr.LineStrips3D(circles, colors=[80, 80, 100], radii=0.003), static=True)
        if self.terrain is not None:
            self.rec.log("robot/terrain", terrain_mesh(self.terrain), static=True)
            points, labels = tile_points(self.terrain)
            self.rec.log("terrain_space/tiles", rr.Points2D(points, colors=[90, 90, 110], radii=0.01, labels=labels),
                         static=True)

    # ---------------------------------------------------------------- per generation
    @_never_raises
    def log_generation(self, generation: int, population, fitness=None, adr_range=None,
                       simulations: int | None = None) -> None:
        """The population in command space (coloured by Pareto rank, sized by fitness), each
        command's achieved velocity with a line to it, an immigrants variant's uniform draws
        (orange), and the projected points in objective space;
        on the ``generation`` timeline and, given ``simulations``, on the curves' timeline too (the
        one the default blueprint opens on)."""
        self.rec.set_time("generation", sequence=int(generation))
        if simulations is not None:
            self.rec.set_time("simulations", sequence=int(simulations))
        command = population["command"].detach().cpu().float().numpy()
        objectives = population.get("objectives", None) if "objectives" in population.keys() else None
        if objectives is not None:  # rank, and within a front crowding: members of one front differ
            ranks = front_order(objectives.float()).cpu().numpy()
        elif "rank" in population.keys():
            ranks = population["rank"].cpu().numpy()
        else:
            ranks = np.zeros(len(command))
        best = objectives.max(-1).values.cpu().numpy() if objectives is not None else np.ones(len(command))
        radii = 0.015 + 0.03 * np.clip(best, 0, None) / max(float(np.max(best)), 1e-6)
        self.rec.log("command_space/population", rr.Points3D(command, colors=rank_colors(ranks), radii=radii))
        if self.terrain is not None and "terrain" in population.keys():  # the tasks' tiles, coloured alike
            tiles = population["terrain"].detach().cpu().float().numpy()
            self.rec.log("terrain_space/population", rr.Points2D(tiles, colors=rank_colors(ranks), radii=radii * 0.6))
        if fitness is not None and "velocity" in fitness.keys():
            asked = fitness["command"].detach().cpu().float().numpy()
            achieved = fitness["velocity"].detach().cpu().float().numpy()
            self.rec.log("command_space/achieved", rr.Points3D(achieved, colors=[80, 200, 255], radii=0.012))
            self.rec.log("command_space/error", rr.LineStrips3D(np.stack((asked, achieved), 1), colors=[80, 160, 220],
                                                                radii=0.002))
            projected = self.objective_space.project(fitness["velocity"].cpu()).float().numpy()
            ranks_fit = front_order(fitness["objectives"].float()).cpu().numpy()
            self.rec.log("objective_space/achieved", rr.Points3D(projected[:, :3], colors=rank_colors(ranks_fit),
                                                                 radii=0.02))
        if fitness is not None and "immigrant" in fitness.keys():  # an immigrants variant's uniform draws
            immigrant = fitness["immigrant"].cpu().numpy().astype(bool)
            points = fitness["command"].detach().cpu().float().numpy()[immigrant]  # none: clears the last ones
            self.rec.log("command_space/immigrants", rr.Points3D(points, colors=[255, 140, 0], radii=0.03,
                                                                 labels=["immigrant"] * len(points)))
        if adr_range is not None:
            low, high = (np.asarray(x, dtype=float) for x in adr_range)
            self.rec.log("command_space/adr_range", rr.Boxes3D(mins=[low], sizes=[high - low], colors=[255, 170, 0]))

    @_never_raises
    def log_variant(self, name: str, fitness, values, simulations: int | None = None) -> None:
        """What a MOL variant's fitness saw per told command (``magnitude``: the achieved speed
        factor, ``progress``: learning progress, ``learnability``: ``4 q (1 - q)``), coloured low
        (purple) to high (yellow): in the objective space (``magnitude``: the projected points pulled
        in by their factor, so the sphere's inside shows the magnitudes Algorithm 1 drops) and in
        command space."""
        if simulations is not None:
            self.rec.set_time("simulations", sequence=int(simulations))
        import matplotlib

        v = np.asarray(values, dtype=float).reshape(-1)
        colours = (matplotlib.colormaps["viridis"](v / max(float(v.max()), 1e-9))[:, :3] * 255).astype(np.uint8)
        projected = self.objective_space.project(fitness["velocity"].cpu()).float().numpy()[:, :3]
        if name == "magnitude":
            projected = projected * v[:, None]
        labels = [f"{name} {x:.2f}" for x in v]
        self.rec.log(f"objective_space/{name}", rr.Points3D(projected, colors=colours, radii=0.02, labels=labels))
        command = fitness["command"].detach().cpu().float().numpy()
        self.rec.log(f"command_space/{name}", rr.Points3D(command, colors=colours, radii=0.01, labels=labels))

    @_never_raises
    def log_scalars(self, step: int, values: dict[str, float], timeline: str = "simulations") -> None:
        """Scalars under ``/training/...`` (``reward/total``, ``metrics/...``, ``loss/...``)."""
        self.rec.set_time(timeline, sequence=int(step))
        for name, value in values.items():
            self.rec.log(f"training/{name}", rr.Scalars(float(value)))

    # ---------------------------------------------------------------- gait traces
    @_never_raises
    def log_gait(self, start_step: int, qpos: np.ndarray, command: np.ndarray, velocity: np.ndarray,
                 joint_pos: np.ndarray | None = None, env_ids=None, foot_geoms=None,
                 simulations: int | None = None) -> None:
        """Gait traces of tracked envs from recorded states: qpos [k, T, nq], command [k, 3],
        velocity [k, T, 3], joint_pos [k, T, 12]. Logged column-wise on the ``step`` timeline (and,
        given ``simulations``, at that point of the curves' timeline, where the last pose shows)."""
        if self.model is None:
            raise ValueError("log_gait needs the robot's model: RerunStream(model=...).")
        k, steps = qpos.shape[:2]
        env_ids = list(range(k)) if env_ids is None else list(env_ids)
        times = [rr.TimeColumn("step", sequence=np.arange(start_step, start_step + steps))]
        if simulations is not None:
            times.append(rr.TimeColumn("simulations", sequence=np.full(steps, int(simulations))))
        geoms = geom_archetypes(self.model)
        for i, env in enumerate(env_ids):
            root = f"robot/env{env}"
            if env not in self._robots_logged:
                for body, shapes in geoms.items():
                    for name, arch in shapes:
                        self.rec.log(f"{root}/body{body}/{name}", arch, static=True)
                self._robots_logged.add(env)
            pos, quat = body_poses(self.model, qpos[i])
            offset = 0.0 if self.terrain is not None else 0.6 * i  # side by side on flat ground
            pos[:, :, 1] += offset
            for body in geoms:
                poses = rr.Transform3D.columns(translation=pos[:, body], quaternion=quat[:, body])
                self.rec.send_columns(f"{root}/body{body}", indexes=times, columns=poses)
            if foot_geoms is not None:
                feet = self._feet(qpos[i], foot_geoms)
                feet[:, :, 1] += offset
                self.rec.log(f"{root}/feet_trajectories", rr.LineStrips3D(np.transpose(feet, (1, 0, 2)), radii=0.004))
                radius = float(self.model.geom_size[foot_geoms[0], 0])
                # a foot's height above the ground under it (on a terrain, no offset: its world x, y)
                ground = 0.0 if self.terrain is None else self.terrain.height_at(feet[:, :, 0], feet[:, :, 1])
                clearance = feet[:, :, 2] - ground
                for f in range(feet.shape[1]):
                    contact = (clearance[:, f] < radius + 0.005).astype(float)
                    self.rec.send_columns(f"gait/contacts/env{env}/foot{f}", indexes=times,
                                          columns=rr.Scalars.columns(scalars=contact + 1.2 * f))
            for d, name in enumerate(("vx", "vy", "wz")):
                self.rec.send_columns(f"gait/velocity/env{env}/{name}/achieved", indexes=times,
                                      columns=rr.Scalars.columns(scalars=velocity[i, :, d]))
                self.rec.send_columns(f"gait/velocity/env{env}/{name}/commanded", indexes=times,
                                      columns=rr.Scalars.columns(scalars=np.full(steps, float(command[i, d]))))
            if joint_pos is not None:
                for j in range(joint_pos.shape[-1]):
                    self.rec.send_columns(f"gait/joints/env{env}/q{j}", indexes=times,
                                          columns=rr.Scalars.columns(scalars=joint_pos[i, :, j]))

    def _feet(self, qpos: np.ndarray, foot_geoms) -> np.ndarray:
        data = mujoco.MjData(self.model)
        out = np.empty((qpos.shape[0], len(foot_geoms), 3))
        for t, q in enumerate(qpos):
            data.qpos[:] = q
            mujoco.mj_kinematics(self.model, data)
            out[t] = data.geom_xpos[foot_geoms]
        return out

    def flush(self) -> None:
        if self.enabled:
            try:
                self.rec.flush()
            except Exception:  # the viewer is gone: nothing left to flush
                self.enabled = False

    def close(self) -> None:
        self.flush()
        if self.enabled and self.mode == "save":
            self.rec.disconnect()
        self.enabled = False

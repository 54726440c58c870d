"""The simulated world: a :class:`~base_placement.sim.scene.Scene` plus the HSR-like robot in one
MuJoCo model, with name -> id lookups and a few physics-backed queries.

Frames: ``map`` == MuJoCo world frame, metres, radians, z up. The robot's base pose is read from
its planar joints ``base_x``, ``base_y`` (world-axis slides) and ``base_yaw`` (hinge about z).

MuJoCo picks its GL backend when first imported, so this module sets ``MUJOCO_GL=egl`` unless the
user has set it (``MUJOCO_GL=disable`` makes :mod:`base_placement.sim.camera` ray-cast instead).
Same scene + same start pose -> the same model and the same trajectory (MuJoCo is deterministic).
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from dataclasses import dataclass, field

import mujoco
import numpy as np

from base_placement.core.errors import InvalidParameterError
from base_placement.core.pose import Pose2D, wrap_angle
from base_placement.sim.robot_models import sim_robot
from base_placement.sim.scene import Scene, scene_mjcf

BASE_JOINTS = ("base_x", "base_y", "base_yaw")
BASE_ACTUATORS = ("base_x_vel", "base_y_vel", "base_yaw_vel")


@dataclass(frozen=True)
class PhysicsOptions:
    """MuJoCo ``<option>`` values (stable grasps: 2 ms implicitfast, elliptic cone, impratio 10)."""

    timestep: float = 0.002
    integrator: str = "implicitfast"
    cone: str = "elliptic"
    impratio: float = 10.0

    def mjcf(self) -> str:
        return (f'<option timestep="{self.timestep:.6g}" integrator="{self.integrator}" '
                f'cone="{self.cone}" impratio="{self.impratio:.6g}"/>')


def world_xml(scene: Scene, robot=None, options: PhysicsOptions | None = None,
              extra_worldbody: str = "") -> str:
    """The complete MJCF document for ``scene`` plus an optional robot fragment.

    ``robot`` is any object with string attributes ``assets``, ``defaults``, ``worldbody``,
    ``actuators``, ``equality``, ``contact`` and ``sensors`` (children of the MJCF sections of
    those names), e.g. :func:`base_placement.sim.hsr.robot_mjcf`. ``extra_worldbody`` is
    appended to the world body (markers, probes). World geoms keep MuJoCo's
    default ``contype=1 conaffinity=1`` so the robot's geoms (``contype=2 conaffinity=1``) hit them.
    """
    options = options or PhysicsOptions()
    frag = scene_mjcf(scene)
    part = (lambda name: getattr(robot, name, "") or "") if robot is not None else (lambda name: "")
    return (
        '<mujoco model="base_placement">'
        '<compiler angle="radian" autolimits="true"/>'
        f'{options.mjcf()}'
        f'<visual>{frag.visual}</visual>'
        f'<asset>{frag.assets}{part("assets")}</asset>'
        f'<default>{part("defaults")}</default>'
        f'<worldbody>{frag.worldbody}{part("worldbody")}{extra_worldbody}</worldbody>'
        f'<actuator>{part("actuators")}</actuator>'
        f'<equality>{part("equality")}</equality>'
        f'<contact>{part("contact")}</contact>'
        f'<sensor>{part("sensors")}</sensor>'
        '</mujoco>'
    )


def compile_scene(scene: Scene) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The scene alone (no robot) as a forwarded MuJoCo model and data."""
    model = mujoco.MjModel.from_xml_string(world_xml(scene))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


def _robot_body_mask(model: mujoco.MjModel, prefix: str = "hsr_") -> np.ndarray:
    """Bool (nbody,): bodies named ``<prefix>*`` or descending from such a body (the robot)."""
    names = [model.body(i).name for i in range(model.nbody)]
    mask = np.zeros(model.nbody, dtype=bool)
    for i in range(1, model.nbody):  # parents precede children in MuJoCo's body order
        mask[i] = names[i].startswith(prefix) or bool(mask[model.body_parentid[i]])
    return mask


@dataclass(eq=False)
class World:
    """A compiled MuJoCo world (scene + robot) and its name -> id lookups.

    Attributes:
        model, data: the MuJoCo model and its (mutable) state.
        scene: the :class:`Scene` it was built from.
        seed: the seed the world (and anything seeded that drives it) was made with.
        spec: the robot's spec (:class:`~base_placement.sim.hsr.HSRSpec` for the HSR-like
            robot; None for a robot-less world).
        robot: the simulated robot's name (:mod:`base_placement.sim.robot_models`).
        robot_geom_ids: geoms of the robot's bodies (named with its prefix, or below them;
            sorted int array).
        table_geom_ids: ``table_top`` and ``table_leg_*``.
        object_body_ids / object_geom_ids: object name (e.g. ``"target"``) -> id of ``object_<name>``.
        clutter_body_ids: ``clutter_<i>`` body ids, in order.
        qpos_adr / dof_adr: joint name -> its first qpos / dof address.
        actuator_ids: actuator name -> id.
    """

    model: mujoco.MjModel
    data: mujoco.MjData
    scene: Scene
    seed: int = 0
    spec: object = None
    robot: str = "hsr"
    robot_geom_ids: np.ndarray = field(init=False)
    table_geom_ids: np.ndarray = field(init=False)
    object_body_ids: dict[str, int] = field(init=False)
    object_geom_ids: dict[str, int] = field(init=False)
    clutter_body_ids: tuple[int, ...] = field(init=False)
    qpos_adr: dict[str, int] = field(init=False)
    dof_adr: dict[str, int] = field(init=False)
    actuator_ids: dict[str, int] = field(init=False)

    def __post_init__(self) -> None:
        m = self.model
        robot_bodies = _robot_body_mask(m, sim_robot(self.robot).body_prefix)
        self.robot_geom_ids = np.nonzero(robot_bodies[m.geom_bodyid])[0]
        geom_names = [m.geom(i).name for i in range(m.ngeom)]
        self.table_geom_ids = np.array(
            [i for i, n in enumerate(geom_names) if n == "table_top" or n.startswith("table_leg_")])
        self.object_body_ids = {o.name: m.body(o.body_name).id for o in self.scene.all_objects}
        self.object_geom_ids = {o.name: m.geom(o.body_name).id for o in self.scene.all_objects}
        self.clutter_body_ids = tuple(m.body(f"clutter_{i}").id for i in range(len(self.scene.clutter)))
        joints = [m.joint(i) for i in range(m.njnt)]
        self.qpos_adr = {j.name: int(j.qposadr[0]) for j in joints}
        self.dof_adr = {j.name: int(j.dofadr[0]) for j in joints}
        self.actuator_ids = {m.actuator(i).name: i for i in range(m.nu)}
        missing = [n for n in (*BASE_JOINTS,) if n not in self.qpos_adr]
        missing += [n for n in BASE_ACTUATORS if n not in self.actuator_ids]
        if self.robot_geom_ids.size and missing:
            raise InvalidParameterError(f"robot model lacks {', '.join(missing)}")

    # -- queries -------------------------------------------------------------------------------
    @property
    def time(self) -> float:
        """Simulated time, seconds."""
        return float(self.data.time)

    @property
    def timestep(self) -> float:
        """Physics timestep, seconds."""
        return float(self.model.opt.timestep)

    def base_pose(self) -> Pose2D:
        """The robot base's pose in ``map``, read from the physics (joints base_x, base_y, base_yaw)."""
        q = self.data.qpos
        return Pose2D(q[self.qpos_adr["base_x"]], q[self.qpos_adr["base_y"]],
                      wrap_angle(q[self.qpos_adr["base_yaw"]]))

    def base_velocity(self) -> np.ndarray:
        """World-frame base velocity (vx, vy, yaw rate), m/s and rad/s."""
        return np.array([self.data.qvel[self.dof_adr[j]] for j in BASE_JOINTS])

    def object_position(self, name: str = "target") -> np.ndarray:
        """Centre (3,) of object ``name`` (its body origin) in ``map``, metres."""
        if name not in self.object_body_ids:
            raise InvalidParameterError(
                f"no object named {name!r}; objects are {', '.join(self.object_body_ids)}")
        return self.data.xpos[self.object_body_ids[name]].copy()

    def geom_name(self, geom_id: int) -> str:
        """The name of geom ``geom_id`` ('' if unnamed)."""
        return self.model.geom(int(geom_id)).name

    def robot_contacts(self, include_floor: bool = False) -> list[tuple[int, int, float]]:
        """Current contacts between a robot geom and a world geom: ``(robot_geom, other_geom, dist)``."""
        con = self.data.contact[: self.data.ncon]
        g1, g2, dist = np.asarray(con.geom1), np.asarray(con.geom2), np.asarray(con.dist)
        r1, r2 = np.isin(g1, self.robot_geom_ids), np.isin(g2, self.robot_geom_ids)
        robot, other = np.where(r1, g1, g2), np.where(r1, g2, g1)
        keep = r1 ^ r2
        if not include_floor:
            keep &= other != self.model.geom("floor").id
        return [(int(a), int(b), float(c)) for a, b, c in zip(robot[keep], other[keep], dist[keep])]

    # -- actions -------------------------------------------------------------------------------
    def set_base_pose(self, pose: Pose2D) -> None:
        """Teleport the base to ``pose`` (qpos), zero its velocity and forward the model."""
        for joint, value in zip(BASE_JOINTS, (pose.x, pose.y, pose.yaw)):
            self.data.qpos[self.qpos_adr[joint]] = value
            self.data.qvel[self.dof_adr[joint]] = 0.0
        for act in BASE_ACTUATORS:
            self.data.ctrl[self.actuator_ids[act]] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def set_base_velocity(self, vx: float, vy: float, wz: float) -> None:
        """Command the base's velocity actuators (world frame, m/s and rad/s)."""
        for act, value in zip(BASE_ACTUATORS, (vx, vy, wz)):
            self.data.ctrl[self.actuator_ids[act]] = value

    def step(self, n: int = 1) -> None:
        """Advance the physics by ``n`` timesteps with the current controls."""
        mujoco.mj_step(self.model, self.data, nstep=int(n))

    def settle(self, seconds: float = 0.3) -> None:
        """Step ``seconds`` of simulated time with the current controls (let things come to rest)."""
        self.step(max(1, int(round(seconds / self.timestep))))


def build_world(scene: Scene | None = None, spec=None, robot_start: Pose2D | None = None,
                seed: int = 0, settle_s: float = 0.3, extra_worldbody: str = "", robot: str = "hsr") -> World:
    """Compile ``scene`` (default :func:`~base_placement.sim.scene.default_scene`) with the
    simulated ``robot`` (:mod:`base_placement.sim.robot_models`; default the HSR-like robot) of
    ``spec`` (default: the robot's own) into a :class:`World`.

    The robot starts at ``robot_start`` (default :func:`~base_placement.sim.scene.start_pose` of
    ``seed``) with the arm stowed (the robot's ``reset_robot``); the physics then settles
    ``settle_s`` seconds so the objects rest on the table. Physics options are the robot
    owner's. ``extra_worldbody`` is raw MJCF appended to the world body (e.g. a marker geom).
    Same arguments -> same world.
    """
    from base_placement.sim.scene import default_scene, start_pose

    model_of = sim_robot(robot)
    scene = scene if scene is not None else default_scene(seed=seed)
    spec = spec if spec is not None else model_of.default_spec()
    robot_start = robot_start if robot_start is not None else start_pose(seed, scene)
    v = model_of.physics
    options = PhysicsOptions(float(v["timestep"]), str(v["integrator"]), str(v["cone"]), float(v["impratio"]))
    model = mujoco.MjModel.from_xml_string(world_xml(scene, model_of.robot_mjcf(spec), options, extra_worldbody))
    data = mujoco.MjData(model)
    world = World(model, data, scene, seed=seed, spec=spec, robot=robot)
    model_of.reset_robot(model, data, robot_start)
    if settle_s > 0:
        world.settle(settle_s)
    return world

"""SimWorld: the StarlETH-like robot walking the crawl gait on a terrain, in PyBullet DIRECT mode.

One SimWorld owns one PyBullet client. Physics and joint drives run at `timestep_s`; the gait
runs every `control_decimation` steps. The ground is a heightfield window of the terrain that
follows the robot (foothold_sim.ground). Choices and measurements: docs/simulator.md.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Self

import numpy as np
import pybullet

from foothold_sim.errors import SimulationError
from foothold_sim.gait import CrawlGait, GaitConfig, GaitObservation
from foothold_sim.geometry import rot_z
from foothold_sim.ground import HeightfieldWindow, PlaneGround
from foothold_sim.robot_description import (
    FOOT_IDS,
    JOINT_NAMES,
    RobotParams,
    write_robot_urdf,
)
from foothold_sim.state import FootState, HealthStatus, RobotState
from foothold_sim.terrain import Terrain

PLACEMENT_CLEARANCE_M = 0.003  # feet start this far above the highest terrain under them
PLACEMENT_EDGE_MARGIN_M = 0.5  # the robot must be placed this far inside the terrain


@dataclass(frozen=True)
class PhysicsConfig:
    """Physics, contact and joint-drive parameters; units in the names."""

    timestep_s: float = 0.0025  # 400 Hz: ~10x real time walking, as faithful as 1 ms (docs)
    solver_iterations: int = 50  # PyBullet default
    gravity_mps2: float = 9.81
    control_decimation: int = 2  # gait at 200 Hz: every 2 physics steps (docs/simulator.md)
    ground: str = 'heightfield'  # or 'plane' (flat terrains only): the speed baseline
    window_size_px: int = 257  # heightfield window side, 2.56 m at 1 cm
    window_recentre_margin_m: float = 0.65  # re-centre when the trunk is this near an edge
    window_check_interval_steps: int = 40  # how often the window position is checked
    lateral_friction: float = 0.6  # Coulomb friction foot-terrain (rubber on rock ~0.6-0.8):
    # the low end makes feet slip off step edges (1-2 % of footholds, docs/simulator.md)
    restitution: float = 0.0  # feet do not bounce
    contact_stiffness_n_per_m: float = 0.0  # 0: rigid contacts (PyBullet ERP); else soft
    contact_damping_n_s_per_m: float = 0.0
    # Series-elastic joints modelled as torque-limited PD (HAA, HFE, KFE): soft like SEAs.
    joint_stiffness_nm_per_rad: tuple[float, float, float] = (150.0, 150.0, 150.0)
    joint_damping_nm_s_per_rad: tuple[float, float, float] = (3.0, 3.0, 1.5)  # swing legs
    # Stance legs move the 23 kg trunk: more damping is stable there (explicit PD is limited by
    # the light shank of a swinging leg: kd * dt / inertia < 2) and damps trunk sway.
    stance_joint_damping_nm_s_per_rad: tuple[float, float, float] = (8.0, 8.0, 2.5)
    contact_force_threshold_n: float = 1.0  # a foot is in contact above this normal force
    max_linear_speed_mps: float = 10.0  # faster trunk motion means the physics exploded
    max_angular_speed_radps: float = 50.0
    max_joint_speed_radps: float = 100.0


class SimWorld:
    """A robot, its gait and a terrain in one PyBullet DIRECT client."""

    def __init__(self, terrain: Terrain, config: PhysicsConfig | None = None, seed: int = 0,
                 robot: RobotParams | None = None, gait_config: GaitConfig | None = None) -> None:
        """Connect PyBullet, build the ground window and load the robot standing at the origin."""
        self.terrain = terrain
        self.config = config or PhysicsConfig()
        self.robot = robot or RobotParams()
        self.rng = np.random.default_rng(seed)  # reserved: physics itself is deterministic
        self.client = pybullet.connect(pybullet.DIRECT)
        try:
            self._setup()
        except Exception:
            pybullet.disconnect(self.client)
            raise
        self.gait = CrawlGait(gait_config, self.robot, height_fn=terrain.height_at)
        self._steps = 0
        self.reset_robot(0.0, 0.0, 0.0)

    # -- construction -----------------------------------------------------------------------
    def _setup(self) -> None:
        """Engine parameters, ground and robot."""
        c, cid = self.config, self.client
        pybullet.setPhysicsEngineParameter(fixedTimeStep=c.timestep_s,
                                           numSolverIterations=c.solver_iterations,
                                           physicsClientId=cid)
        pybullet.setGravity(0.0, 0.0, -c.gravity_mps2, physicsClientId=cid)
        if c.ground == 'plane':
            self.ground = PlaneGround(cid, self.terrain)
        elif c.ground == 'heightfield':
            self.ground = HeightfieldWindow(cid, self.terrain, c.window_size_px,
                                            c.window_recentre_margin_m)
        else:
            raise SimulationError(f"PhysicsConfig.ground must be 'heightfield' or 'plane', "
                                  f'got {c.ground!r}')
        ground_kw = {}
        if c.contact_stiffness_n_per_m > 0.0:
            ground_kw = {'contactStiffness': c.contact_stiffness_n_per_m,
                         'contactDamping': c.contact_damping_n_s_per_m}
        # Bullet multiplies the friction (and restitution) of the two bodies: feet carry 1.
        pybullet.changeDynamics(self.ground.body_id, -1, lateralFriction=c.lateral_friction,
                                restitution=c.restitution, physicsClientId=cid, **ground_kw)
        urdf = write_robot_urdf(self.robot)
        self.robot_id = pybullet.loadURDF(str(urdf), [0.0, 0.0, 1.0],
                                          flags=pybullet.URDF_USE_INERTIA_FROM_FILE,
                                          physicsClientId=cid)
        names = {pybullet.getJointInfo(self.robot_id, j, physicsClientId=cid)[1].decode(): j
                 for j in range(pybullet.getNumJoints(self.robot_id, physicsClientId=cid))}
        self.joint_ids = [names[n] for n in JOINT_NAMES]
        self.foot_links = [names[f'{f}_FOOT_FIXED'] for f in FOOT_IDS]
        self._foot_index = {link: i for i, link in enumerate(self.foot_links)}
        for link in [-1, *names.values()]:
            pybullet.changeDynamics(self.robot_id, link, lateralFriction=1.0, restitution=1.0,
                                    linearDamping=0.0, angularDamping=0.0, physicsClientId=cid)
        # Free the joints from PyBullet's default velocity motors: torques come from our PD.
        pybullet.setJointMotorControlArray(self.robot_id, self.joint_ids,
                                           pybullet.VELOCITY_CONTROL, forces=[0.0] * 12,
                                           physicsClientId=cid)
        self._kp = np.tile(np.asarray(c.joint_stiffness_nm_per_rad, float), 4)
        self._kd_swing = np.asarray(c.joint_damping_nm_s_per_rad, float)
        self._kd_stance = np.asarray(c.stance_joint_damping_nm_s_per_rad, float)
        self._kd = np.tile(self._kd_stance, 4)
        self._tau_limit = self.robot.joint_torque_limit_nm
        self._q_des = np.zeros(12)
        self._tau_ff = np.zeros(12)
        self._tau = np.zeros(12)

    def close(self) -> None:
        """Disconnect the PyBullet client (idempotent)."""
        if self.client is not None and pybullet.isConnected(self.client):
            pybullet.disconnect(self.client)
        self.client = None

    def __enter__(self) -> Self:
        """Use as a context manager that closes the client."""
        return self

    def __exit__(self, *exc: object) -> None:
        """Close on leaving the with-block."""
        self.close()

    # -- public API -------------------------------------------------------------------------
    @property
    def time_s(self) -> float:
        """Simulation time since creation."""
        return self._steps * self.config.timestep_s

    def reset_robot(self, x_m: float, y_m: float, yaw_rad: float) -> None:
        """Place the robot standing at (x, y) facing yaw, feet just above the local terrain."""
        if not self.terrain.contains(x_m, y_m, PLACEMENT_EDGE_MARGIN_M):
            raise SimulationError(
                f'cannot place the robot at ({x_m:.2f}, {y_m:.2f}) m: it must be at least '
                f'{PLACEMENT_EDGE_MARGIN_M} m inside the terrain extent {self.terrain.extent_m}')
        self.ground.move_to(x_m, y_m)
        rot = rot_z(yaw_rad)
        nominal = self.gait.nominal_feet_m
        feet_xy = np.array([x_m, y_m]) + (nominal @ rot.T)[:, :2]
        radius = self.robot.foot_radius_m
        ground_z = np.array([self._max_height_near(fx, fy, radius) for fx, fy in feet_xy])
        base = np.array([x_m, y_m, float(np.mean(ground_z)) + radius
                         + self.gait.config.standing_height_m + PLACEMENT_CLEARANCE_M])
        feet_world = np.column_stack((feet_xy, ground_z + radius + PLACEMENT_CLEARANCE_M))
        q = self.gait.kin.inverse((feet_world - base) @ rot).reshape(12)
        quat = pybullet.getQuaternionFromEuler([0.0, 0.0, yaw_rad])
        cid = self.client
        pybullet.resetBasePositionAndOrientation(self.robot_id, base.tolist(), quat,
                                                 physicsClientId=cid)
        pybullet.resetBaseVelocity(self.robot_id, [0.0] * 3, [0.0] * 3, physicsClientId=cid)
        for joint, angle in zip(self.joint_ids, q):
            pybullet.resetJointState(self.robot_id, joint, float(angle), 0.0,
                                     physicsClientId=cid)
        self._q_des = q.copy()
        self._tau_ff[:] = 0.0
        self.gait.reset(self._observe())

    def set_command(self, speed_mps: float, yaw_rate_radps: float = 0.0) -> None:
        """Walk at `speed_mps` along the trunk x axis, turning at `yaw_rate_radps`."""
        self.gait.set_command(speed_mps, yaw_rate_radps)

    def step(self, n: int = 1) -> None:
        """Advance `n` physics steps: gait (every control_decimation), PD drives, physics."""
        c, cid, rid = self.config, self.client, self.robot_id
        for _ in range(n):
            joints = pybullet.getJointStates(rid, self.joint_ids, physicsClientId=cid)
            q = np.fromiter((j[0] for j in joints), float, 12)
            dq = np.fromiter((j[1] for j in joints), float, 12)
            if self._steps % c.control_decimation == 0:
                command = self.gait.update(self._observe(q))
                self._q_des = command.q_des_rad.reshape(12)
                self._tau_ff = command.tau_ff_nm.reshape(12)
                self._kd = np.where(command.stance[:, None], self._kd_stance,
                                    self._kd_swing).reshape(12)
            self._apply_joint_torques(q, dq)
            pybullet.stepSimulation(physicsClientId=cid)
            self._steps += 1
            if self._steps % c.window_check_interval_steps == 0:
                pos, _ = pybullet.getBasePositionAndOrientation(rid, physicsClientId=cid)
                self.ground.follow(pos[0], pos[1])

    def state(self) -> RobotState:
        """The robot's state now (world frame)."""
        cid, rid = self.client, self.robot_id
        pos, quat = pybullet.getBasePositionAndOrientation(rid, physicsClientId=cid)
        lin, ang = pybullet.getBaseVelocity(rid, physicsClientId=cid)
        joints = pybullet.getJointStates(rid, self.joint_ids, physicsClientId=cid)
        links = pybullet.getLinkStates(rid, self.foot_links, physicsClientId=cid)
        contacts = self._foot_contacts()
        feet = []
        for i, foot_id in enumerate(FOOT_IDS):
            force, point, torque, normal = contacts[i]
            in_contact = normal > self.config.contact_force_threshold_n
            feet.append(FootState(
                foot_id=foot_id, in_contact=bool(in_contact),
                contact_position_m=_vec(point if in_contact else links[i][0]),
                foot_orientation_xyzw=tuple(links[i][1]),
                contact_force_n=_vec(force), contact_torque_nm=_vec(torque)))
        return RobotState(
            time_s=self.time_s, base_position_m=tuple(pos), base_orientation_xyzw=tuple(quat),
            base_linear_velocity_mps=tuple(lin), base_angular_velocity_radps=tuple(ang),
            joint_names=JOINT_NAMES, joint_positions_rad=tuple(j[0] for j in joints),
            joint_velocities_radps=tuple(j[1] for j in joints),
            joint_torques_nm=tuple(float(t) for t in self._tau), feet=tuple(feet))

    def health(self) -> tuple[bool, str]:
        """(ok, reason): is the physics state usable? reason is '' when ok."""
        status, reason = self.health_status()
        return status is HealthStatus.OK, reason

    def health_status(self) -> tuple[HealthStatus, str]:
        """(HealthStatus, reason) detecting NaN, exploded velocities, falling through."""
        c, cid, rid = self.config, self.client, self.robot_id
        pos, quat = pybullet.getBasePositionAndOrientation(rid, physicsClientId=cid)
        lin, ang = pybullet.getBaseVelocity(rid, physicsClientId=cid)
        joints = pybullet.getJointStates(rid, self.joint_ids, physicsClientId=cid)
        joint_speed = max(abs(j[1]) for j in joints)
        values = (*pos, *quat, *lin, *ang, *(j[0] for j in joints), joint_speed)
        if not all(map(math.isfinite, values)):
            return HealthStatus.NAN, 'NaN or inf in the trunk or joint state'
        if math.hypot(*lin) > c.max_linear_speed_mps:
            return HealthStatus.EXPLODED, f'trunk speed {math.hypot(*lin):.1f} m/s'
        if math.hypot(*ang) > c.max_angular_speed_radps:
            return HealthStatus.EXPLODED, f'trunk rotation {math.hypot(*ang):.1f} rad/s'
        if joint_speed > c.max_joint_speed_radps:
            return HealthStatus.EXPLODED, f'joint speed {joint_speed:.1f} rad/s'
        links = pybullet.getLinkStates(rid, self.foot_links, physicsClientId=cid)
        points = np.array([pos, *(link[0] for link in links)])  # trunk centre, 4 foot centres
        surface = self.terrain.height_at(points[:, 0], points[:, 1])
        if points[0, 2] < surface[0]:
            return HealthStatus.BELOW_TERRAIN, (
                f'trunk centre {points[0, 2]:.3f} m is below the terrain surface '
                f'{surface[0]:.3f} m')
        # A whole foot ball below the (bilinear) surface fell through; one radius of slack keeps
        # feet at step edges, where bilinear and triangulated surfaces differ, from counting.
        depth = surface[1:] - points[1:, 2]
        if np.max(depth) > self.robot.foot_radius_m:
            foot = int(np.argmax(depth))
            return HealthStatus.BELOW_TERRAIN, (
                f'foot {FOOT_IDS[foot]} centre is {depth[foot] * 100:.1f} cm below the terrain '
                'surface')
        return HealthStatus.OK, ''

    # -- internals --------------------------------------------------------------------------
    def _max_height_near(self, x_m: float, y_m: float, radius_m: float) -> float:
        """Highest terrain pixel within `radius_m` of (x, y): a placement that never starts
        inside the ground."""
        t = self.terrain
        offsets = np.arange(-radius_m, radius_m + 1e-9, t.resolution_m)
        dx, dy = np.meshgrid(offsets, offsets)
        disc = dx ** 2 + dy ** 2 <= radius_m ** 2
        return float(np.max(t.height_at(x_m + dx[disc], y_m + dy[disc])))

    def _apply_joint_torques(self, q: np.ndarray, dq: np.ndarray) -> None:
        """Torque-limited PD of every joint towards the gait's targets plus feed-forward."""
        tau = self._kp * (self._q_des - q) - self._kd * dq + self._tau_ff
        np.clip(tau, -self._tau_limit, self._tau_limit, out=tau)
        self._tau = tau
        pybullet.setJointMotorControlArray(self.robot_id, self.joint_ids,
                                           pybullet.TORQUE_CONTROL, forces=tau.tolist(),
                                           physicsClientId=self.client)

    def _foot_normal_forces(self) -> np.ndarray:
        """Total contact normal force (N) of each foot with the ground (fast path for the gait)."""
        forces = [0.0, 0.0, 0.0, 0.0]
        index = self._foot_index
        for cp in pybullet.getContactPoints(self.robot_id, self.ground.body_id,
                                            physicsClientId=self.client):
            i = index.get(cp[3])
            if i is not None:
                forces[i] += cp[9]
        return np.array(forces)

    def _foot_contacts(self) -> list[tuple[list[float], list[float], list[float], float]]:
        """Per foot: (force on the foot, force-weighted contact point, torque about that point,
        total normal force). Plain Python: a handful of points is faster than numpy."""
        per_foot: list[list] = [[], [], [], []]
        index = self._foot_index
        for cp in pybullet.getContactPoints(self.robot_id, self.ground.body_id,
                                            physicsClientId=self.client):
            i = index.get(cp[3])
            if i is not None:
                per_foot[i].append(cp)
        out = []
        for cps in per_foot:
            force = [0.0, 0.0, 0.0]
            centre = [0.0, 0.0, 0.0]
            normal_total = 0.0
            items = []
            for cp in cps:
                fn, f1, f2 = cp[9], cp[10], cp[12]
                n, d1, d2 = cp[7], cp[11], cp[13]
                # contactNormalOnB points from the ground to the foot: force on the foot.
                f = [fn * n[k] + f1 * d1[k] + f2 * d2[k] for k in range(3)]
                items.append((cp[6], f))
                weight = max(0.0, fn)
                normal_total += weight
                for k in range(3):
                    force[k] += f[k]
                    centre[k] += weight * cp[6][k]
            if normal_total > 0.0:
                centre = [v / normal_total for v in centre]
            elif items:
                centre = [sum(p[k] for p, _ in items) / len(items) for k in range(3)]
            torque = [0.0, 0.0, 0.0]
            for p, f in items:
                r = [p[k] - centre[k] for k in range(3)]
                torque[0] += r[1] * f[2] - r[2] * f[1]
                torque[1] += r[2] * f[0] - r[0] * f[2]
                torque[2] += r[0] * f[1] - r[1] * f[0]
            out.append((force, centre, torque, normal_total))
        return out

    def _observe(self, q: np.ndarray | None = None) -> GaitObservation:
        """Collect what the gait needs from PyBullet (joint angles `q` if already read)."""
        cid, rid = self.client, self.robot_id
        pos, quat = pybullet.getBasePositionAndOrientation(rid, physicsClientId=cid)
        rot = np.array(pybullet.getMatrixFromQuaternion(quat)).reshape(3, 3)
        if q is None:
            joints = pybullet.getJointStates(rid, self.joint_ids, physicsClientId=cid)
            q = np.array([j[0] for j in joints])
        links = pybullet.getLinkStates(rid, self.foot_links, physicsClientId=cid)
        return GaitObservation(
            time_s=self.time_s, base_position_m=np.array(pos), base_rotation=rot,
            joint_positions_rad=q.reshape(4, 3),
            foot_positions_m=np.array([link[0] for link in links]),
            foot_normal_forces_n=self._foot_normal_forces())


def _vec(values: Sequence[float]) -> tuple[float, float, float]:
    """A 3-vector as a tuple of floats."""
    return (float(values[0]), float(values[1]), float(values[2]))


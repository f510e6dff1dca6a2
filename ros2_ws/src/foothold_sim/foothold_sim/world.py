"""SimWorld: the StarlETH-like robot walking the crawl gait on a terrain, in PyBullet DIRECT mode.

One SimWorld owns one PyBullet client. Physics and joint drives run at `timestep_s`; the gait
runs every `control_decimation` steps. The ground is a heightfield window of the terrain that
follows the robot (foothold_sim.ground). Choices and measurements: docs/simulator.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple, Self

import numpy as np

from foothold_sim.errors import SimulationError
from foothold_sim.gait import CrawlGait, GaitConfig, GaitObservation, JointCommand
from foothold_sim.geometry import rot_z
from foothold_sim.ground import HeightfieldWindow, PlaneGround
from foothold_sim.quiet_pybullet import pybullet
from foothold_sim.robot_description import (
    FOOT_IDS,
    JOINT_NAMES,
    RobotParams,
    write_robot_urdf,
)
from foothold_sim.state import FootState, HealthStatus, Quat, RobotState, Vec3
from foothold_sim.support import SUPPORT_TOLERANCE_M, supported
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


class _Reading(NamedTuple):
    """One read of the robot's PyBullet state (tuples as PyBullet returns them)."""

    position: Vec3
    orientation: Quat
    linear_velocity: Vec3
    angular_velocity: Vec3
    joints: list  # getJointStates of the 12 joints
    links: list  # getLinkStates of the 4 feet (world position first)


class SimWorld:
    """A robot, its gait and a terrain in one PyBullet DIRECT client."""

    def __init__(
        self,
        terrain: Terrain,
        config: PhysicsConfig | None = None,
        seed: int = 0,
        robot: RobotParams | None = None,
        gait_config: GaitConfig | None = None,
    ) -> None:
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
        # Steps since the last reset: the gait and the window checks count from the reset, so a
        # run does not depend on the sim time it started at (lockstep, docs/simulator.md).
        self._run_steps = 0
        self.reset_robot(0.0, 0.0, 0.0, require_support=False)  # a pose to start from

    # -- construction -----------------------------------------------------------------------
    def _setup(self) -> None:
        """Engine parameters, ground and robot."""
        c, cid = self.config, self.client
        pybullet.setPhysicsEngineParameter(
            fixedTimeStep=c.timestep_s,
            numSolverIterations=c.solver_iterations,
            physicsClientId=cid,
        )
        pybullet.setGravity(0.0, 0.0, -c.gravity_mps2, physicsClientId=cid)
        if c.ground == 'plane':
            self.ground = PlaneGround(cid, self.terrain)
        elif c.ground == 'heightfield':
            self.ground = HeightfieldWindow(
                cid, self.terrain, c.window_size_px, c.window_recentre_margin_m
            )
        else:
            raise SimulationError(
                f"PhysicsConfig.ground must be 'heightfield' or 'plane', got {c.ground!r}"
            )
        ground_kw = {}
        if c.contact_stiffness_n_per_m > 0.0:
            ground_kw = {
                'contactStiffness': c.contact_stiffness_n_per_m,
                'contactDamping': c.contact_damping_n_s_per_m,
            }
        # Bullet multiplies the friction (and restitution) of the two bodies: feet carry 1.
        pybullet.changeDynamics(
            self.ground.body_id,
            -1,
            lateralFriction=c.lateral_friction,
            restitution=c.restitution,
            physicsClientId=cid,
            **ground_kw,
        )
        self._load_robot()

    def _load_robot(self) -> None:
        """Load the robot body, free its joints from the default motors, set the drive gains."""
        c, cid = self.config, self.client
        self._body_stepped = False
        urdf = write_robot_urdf(self.robot)
        self.robot_id = pybullet.loadURDF(
            str(urdf),
            [0.0, 0.0, 1.0],
            flags=pybullet.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=cid,
        )
        names = {
            pybullet.getJointInfo(self.robot_id, j, physicsClientId=cid)[1].decode(): j
            for j in range(pybullet.getNumJoints(self.robot_id, physicsClientId=cid))
        }
        self.joint_ids = [names[n] for n in JOINT_NAMES]
        self.foot_links = [names[f'{f}_FOOT_FIXED'] for f in FOOT_IDS]
        self._foot_index = {link: i for i, link in enumerate(self.foot_links)}
        for link in [-1, *names.values()]:
            pybullet.changeDynamics(
                self.robot_id,
                link,
                lateralFriction=1.0,
                restitution=1.0,
                linearDamping=0.0,
                angularDamping=0.0,
                physicsClientId=cid,
            )
        # Free the joints from PyBullet's default velocity motors: torques come from our PD.
        pybullet.setJointMotorControlArray(
            self.robot_id,
            self.joint_ids,
            pybullet.VELOCITY_CONTROL,
            forces=[0.0] * 12,
            physicsClientId=cid,
        )
        # Joint drive gains and targets as lists of 12 floats: the drive runs every physics
        # step, and plain floats are faster than numpy calls on 12 numbers.
        self._kp = [float(k) for k in c.joint_stiffness_nm_per_rad] * 4
        self._kd_swing = [float(k) for k in c.joint_damping_nm_s_per_rad]
        self._kd_stance = [float(k) for k in c.stance_joint_damping_nm_s_per_rad]
        self._kd = self._kd_stance * 4
        self._tau_limit = float(self.robot.joint_torque_limit_nm)
        self._q_des = [0.0] * 12
        self._tau_ff = [0.0] * 12
        self._tau = [0.0] * 12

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

    def reset_robot(
        self, x_m: float, y_m: float, yaw_rad: float, require_support: bool = True
    ) -> None:
        """Place the robot standing at (x, y) facing yaw, feet just above the local terrain.

        With `require_support` a start whose nominal footholds are not all supported (the
        ball's support disc on one surface, foothold_sim.support) is refused with
        SimulationError: a run never starts with a foot over a gap or on an edge.

        A robot that has walked is replaced by a freshly loaded body first: Bullet keeps
        contact-pair bookkeeping across a teleport, and it changes the next run at the 1e-6 m
        level (measured). With a fresh body a run is the same whatever ran before it.
        """
        if not self.terrain.contains(x_m, y_m, PLACEMENT_EDGE_MARGIN_M):
            raise SimulationError(
                f'cannot place the robot at ({x_m:.2f}, {y_m:.2f}) m: it must be at least '
                f'{PLACEMENT_EDGE_MARGIN_M} m inside the terrain extent {self.terrain.extent_m}'
            )
        if self._body_stepped:
            pybullet.removeBody(self.robot_id, physicsClientId=self.client)
            self._load_robot()  # ~7 ms
        self.ground.move_to(x_m, y_m)
        rot = rot_z(yaw_rad)
        nominal = self.gait.nominal_feet_m
        feet_xy = np.array([x_m, y_m]) + (nominal @ rot.T)[:, :2]
        radius = self.robot.foot_radius_m
        if require_support:
            ok = supported(self.terrain, feet_xy, radius)
            if not ok.all():
                bad = ', '.join(f for f, good in zip(FOOT_IDS, ok.tolist()) if not good)
                raise SimulationError(
                    f'cannot place the robot at ({x_m:.2f}, {y_m:.2f}) m: foot {bad} would '
                    f'stand over a gap or an edge (its support disc spans more than '
                    f'{SUPPORT_TOLERANCE_M * 100:.1f} cm); choose another start'
                )
        ground_z = np.array([self._max_height_near(fx, fy, radius) for fx, fy in feet_xy])
        base = np.array(
            [
                x_m,
                y_m,
                float(np.mean(ground_z))
                + radius
                + self.gait.config.standing_height_m
                + PLACEMENT_CLEARANCE_M,
            ]
        )
        feet_world = np.column_stack((feet_xy, ground_z + radius + PLACEMENT_CLEARANCE_M))
        quat = pybullet.getQuaternionFromEuler([0.0, 0.0, yaw_rad])
        if self.gait.posture is not None:  # slope posture: stand tilted with the feet's plane
            base, rot, rpy = self.gait.posture.standing_pose(
                feet_world.tolist(), x_m, y_m, yaw_rad, self.gait.config.standing_height_m
            )
            base, rot = np.array(base), np.array(rot)
            quat = pybullet.getQuaternionFromEuler(rpy)
        q = self.gait.kin.inverse((feet_world - base) @ rot).reshape(12)
        cid = self.client
        pybullet.resetBasePositionAndOrientation(
            self.robot_id, base.tolist(), quat, physicsClientId=cid
        )
        pybullet.resetBaseVelocity(self.robot_id, [0.0] * 3, [0.0] * 3, physicsClientId=cid)
        for joint, angle in zip(self.joint_ids, q):
            pybullet.resetJointState(self.robot_id, joint, float(angle), 0.0, physicsClientId=cid)
        self._q_des = q.tolist()
        self._tau_ff = [0.0] * 12
        self._run_steps = 0
        self.gait.reset(self._observe())

    def set_command(self, speed_mps: float, yaw_rate_radps: float = 0.0) -> None:
        """Walk at `speed_mps` along the trunk x axis, turning at `yaw_rate_radps`."""
        self.gait.set_command(speed_mps, yaw_rate_radps)

    def step(self, n: int = 1) -> None:
        """Advance `n` physics steps: gait (every control_decimation), PD drives, physics."""
        c, cid, rid = self.config, self.client, self.robot_id
        for _ in range(n):
            joints = pybullet.getJointStates(rid, self.joint_ids, physicsClientId=cid)
            q = [j[0] for j in joints]
            dq = [j[1] for j in joints]
            if self._run_steps % c.control_decimation == 0:
                self._take_command(self.gait.update(self._observe(np.array(q))))
            self._apply_joint_torques(q, dq)
            pybullet.stepSimulation(physicsClientId=cid)
            self._body_stepped = True
            self._steps += 1
            self._run_steps += 1
            if self._run_steps % c.window_check_interval_steps == 0:
                pos, _ = pybullet.getBasePositionAndOrientation(rid, physicsClientId=cid)
                self.ground.follow(pos[0], pos[1])

    def state(self) -> RobotState:
        """The robot's state now (world frame)."""
        return self._state_of(self._read())

    def health(self) -> tuple[bool, str]:
        """(ok, reason): is the physics state usable? reason is '' when ok."""
        status, reason = self.health_status()
        return status is HealthStatus.OK, reason

    def health_status(self) -> tuple[HealthStatus, str]:
        """(HealthStatus, reason) detecting NaN, exploded velocities, falling through."""
        return self._health_of(self._read())

    def state_and_health(self) -> tuple[RobotState, HealthStatus, str]:
        """state() and health_status() from one read of PyBullet (what the node publishes)."""
        reading = self._read()
        return self._state_of(reading), *self._health_of(reading)

    def _read(self) -> _Reading:
        cid, rid = self.client, self.robot_id
        pos, quat = pybullet.getBasePositionAndOrientation(rid, physicsClientId=cid)
        lin, ang = pybullet.getBaseVelocity(rid, physicsClientId=cid)
        return _Reading(
            pos,
            quat,
            lin,
            ang,
            pybullet.getJointStates(rid, self.joint_ids, physicsClientId=cid),
            pybullet.getLinkStates(rid, self.foot_links, physicsClientId=cid),
        )

    def _state_of(self, reading: _Reading) -> RobotState:
        threshold = self.config.contact_force_threshold_n
        feet = []
        for foot_id, link, (force, point, torque, normal) in zip(
            FOOT_IDS, reading.links, self._foot_contacts()
        ):
            in_contact = normal > threshold
            feet.append(
                FootState(
                    foot_id=foot_id,
                    in_contact=in_contact,
                    contact_position_m=point if in_contact else tuple(link[0]),
                    foot_position_m=tuple(link[0]),
                    foot_orientation_xyzw=tuple(link[1]),
                    contact_force_n=force,
                    contact_torque_nm=torque,
                )
            )
        joints = reading.joints
        return RobotState(
            time_s=self.time_s,
            base_position_m=tuple(reading.position),
            base_orientation_xyzw=tuple(reading.orientation),
            base_linear_velocity_mps=tuple(reading.linear_velocity),
            base_angular_velocity_radps=tuple(reading.angular_velocity),
            joint_names=JOINT_NAMES,
            joint_positions_rad=tuple(j[0] for j in joints),
            joint_velocities_radps=tuple(j[1] for j in joints),
            joint_torques_nm=tuple(self._tau),
            feet=tuple(feet),
        )

    def _health_of(self, reading: _Reading) -> tuple[HealthStatus, str]:
        c = self.config
        pos, lin, ang, joints = (
            reading.position,
            reading.linear_velocity,
            reading.angular_velocity,
            reading.joints,
        )
        joint_speed = max(abs(j[1]) for j in joints)
        values = (*pos, *reading.orientation, *lin, *ang, *(j[0] for j in joints), joint_speed)
        if not all(map(math.isfinite, values)):
            return HealthStatus.NAN, 'NaN or inf in the trunk or joint state'
        if math.hypot(*lin) > c.max_linear_speed_mps:
            return HealthStatus.EXPLODED, f'trunk speed {math.hypot(*lin):.1f} m/s'
        if math.hypot(*ang) > c.max_angular_speed_radps:
            return HealthStatus.EXPLODED, f'trunk rotation {math.hypot(*ang):.1f} rad/s'
        if joint_speed > c.max_joint_speed_radps:
            return HealthStatus.EXPLODED, f'joint speed {joint_speed:.1f} rad/s'
        surface = self.terrain.height_at_point
        ground = surface(pos[0], pos[1])
        if pos[2] < ground:
            return HealthStatus.BELOW_TERRAIN, (
                f'trunk centre {pos[2]:.3f} m is below the terrain surface {ground:.3f} m'
            )
        # A whole foot ball below the (bilinear) surface fell through; one radius of slack keeps
        # feet at step edges, where bilinear and triangulated surfaces differ, from counting.
        # (All finite: the feet follow from the trunk pose and joint angles checked above.)
        depth = [surface(x, y) - z for (x, y, z), *_ in reading.links]
        deepest = max(depth)
        if deepest > self.robot.foot_radius_m:
            foot = depth.index(deepest)
            return HealthStatus.BELOW_TERRAIN, (
                f'foot {FOOT_IDS[foot]} centre is {deepest * 100:.1f} cm below the terrain surface'
            )
        return HealthStatus.OK, ''

    # -- internals --------------------------------------------------------------------------
    def _max_height_near(self, x_m: float, y_m: float, radius_m: float) -> float:
        """Highest terrain pixel within `radius_m` of (x, y): a placement that never starts
        inside the ground."""
        t = self.terrain
        offsets = np.arange(-radius_m, radius_m + 1e-9, t.resolution_m)
        dx, dy = np.meshgrid(offsets, offsets)
        disc = dx**2 + dy**2 <= radius_m**2
        return float(np.max(t.height_at(x_m + dx[disc], y_m + dy[disc])))

    def _take_command(self, command: JointCommand) -> None:
        """Hold the gait's joint targets, feed-forward torques and per-leg damping."""
        self._q_des = command.q_des_rad.reshape(12).tolist()
        self._tau_ff = command.tau_ff_nm.reshape(12).tolist()
        self._kd = [
            kd
            for down in command.stance.tolist()
            for kd in (self._kd_stance if down else self._kd_swing)
        ]

    def _apply_joint_torques(self, q: list[float], dq: list[float]) -> None:
        """Torque-limited PD of every joint towards the gait's targets plus feed-forward."""
        limit = self._tau_limit
        # min(max(t, -limit), limit) keeps NaN as np.clip does (t first).
        tau = [
            min(max(kp * (q_des - qi) - kd * dqi + ff, -limit), limit)
            for kp, q_des, qi, kd, dqi, ff in zip(
                self._kp, self._q_des, q, self._kd, dq, self._tau_ff
            )
        ]
        self._tau = tau
        pybullet.setJointMotorControlArray(
            self.robot_id,
            self.joint_ids,
            pybullet.TORQUE_CONTROL,
            forces=tau,
            physicsClientId=self.client,
        )

    def _foot_normal_forces(self) -> np.ndarray:
        """Total contact normal force (N) of each foot with the ground (fast path for the gait)."""
        forces = [0.0, 0.0, 0.0, 0.0]
        index = self._foot_index
        for cp in pybullet.getContactPoints(
            self.robot_id, self.ground.body_id, physicsClientId=self.client
        ):
            i = index.get(cp[3])
            if i is not None:
                forces[i] += cp[9]
        return np.array(forces)

    def _foot_contacts(self) -> list[tuple[Vec3, Vec3, Vec3, float]]:
        """Per foot: (force on the foot, force-weighted contact point, torque about that point,
        total normal force). Plain Python: a handful of points is faster than numpy."""
        per_foot: list[list] = [[], [], [], []]
        index = self._foot_index
        for cp in pybullet.getContactPoints(
            self.robot_id, self.ground.body_id, physicsClientId=self.client
        ):
            i = index.get(cp[3])
            if i is not None:
                per_foot[i].append(cp)
        return [_contact_resultant(cps) for cps in per_foot]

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
            time_s=self._run_steps * self.config.timestep_s,
            base_position_m=np.array(pos),
            base_rotation=rot,
            joint_positions_rad=q.reshape(4, 3),
            foot_positions_m=np.array([link[0] for link in links]),
            foot_normal_forces_n=self._foot_normal_forces(),
        )


def _contact_resultant(points: list[tuple]) -> tuple[Vec3, Vec3, Vec3, float]:
    """(force, force-weighted centre, torque about the centre, normal total) of one foot's
    PyBullet contact points; written out per axis, as this runs for every point of every
    state()."""
    fx = fy = fz = 0.0
    cx = cy = cz = 0.0
    normal_total = 0.0
    items = []
    for cp in points:
        fn, f1, f2 = cp[9], cp[10], cp[12]
        (nx, ny, nz), (ax, ay, az), (bx, by, bz) = cp[7], cp[11], cp[13]
        # contactNormalOnB points from the ground to the foot: force on the foot.
        f = (fn * nx + f1 * ax + f2 * bx, fn * ny + f1 * ay + f2 * by, fn * nz + f1 * az + f2 * bz)
        p = cp[6]
        items.append((p, f))
        weight = max(0.0, fn)
        normal_total += weight
        fx += f[0]
        fy += f[1]
        fz += f[2]
        cx += weight * p[0]
        cy += weight * p[1]
        cz += weight * p[2]
    if normal_total > 0.0:
        centre = (cx / normal_total, cy / normal_total, cz / normal_total)
    elif items:
        centre = tuple(sum(p[k] for p, _ in items) / len(items) for k in range(3))
    else:
        centre = (0.0, 0.0, 0.0)
    tx = ty = tz = 0.0
    for (px, py, pz), (gx, gy, gz) in items:
        rx, ry, rz = px - centre[0], py - centre[1], pz - centre[2]
        tx += ry * gz - rz * gy
        ty += rz * gx - rx * gz
        tz += rx * gy - ry * gx
    return (fx, fy, fz), centre, (tx, ty, tz), normal_total

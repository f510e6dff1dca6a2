"""Robot state records returned by SimWorld.state() (plain Python, no pybullet).

Fields mirror foothold_msgs/QuadrupedState and FootState, so the simulator node copies them
one to one. World frame, SI units, quaternions as (x, y, z, w).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]


class HealthStatus(enum.IntEnum):
    """Health of the physics state; values equal QuadrupedState.STATUS_* constants."""

    OK = 0
    NAN = 1  # a NaN appeared in the physics state
    EXPLODED = 2  # velocities beyond any physical motion of the robot
    BELOW_TERRAIN = 3  # the trunk or a foot went through the ground


@dataclass(frozen=True)
class FootState:
    """One ball foot and its contact with the terrain."""

    foot_id: str  # 'LF', 'RF', 'LH' or 'RH'
    in_contact: bool  # total contact normal force above PhysicsConfig.contact_force_threshold_n
    contact_position_m: Vec3  # force-weighted mean contact point; foot centre when in the air
    foot_position_m: Vec3  # centre of the ball foot, always (the point a planner places)
    foot_orientation_xyzw: Quat
    contact_force_n: Vec3  # sum of contact forces acting on the foot
    contact_torque_nm: Vec3  # moment of those forces about contact_position_m


@dataclass(frozen=True)
class RobotState:
    """Full simulated state at one instant."""

    time_s: float  # simulation time since the world was created
    base_position_m: Vec3
    base_orientation_xyzw: Quat
    base_linear_velocity_mps: Vec3  # world frame
    base_angular_velocity_radps: Vec3  # world frame
    joint_names: tuple[str, ...]  # 12 names '<foot>_<HAA|HFE|KFE>', feet LF, RF, LH, RH
    joint_positions_rad: tuple[float, ...]
    joint_velocities_radps: tuple[float, ...]
    joint_torques_nm: tuple[float, ...]  # torques applied by the joint drives
    feet: tuple[FootState, FootState, FootState, FootState]  # LF, RF, LH, RH

    def foot(self, foot_id: str) -> FootState:
        """The FootState of `foot_id`."""
        for foot in self.feet:
            if foot.foot_id == foot_id:
                return foot
        raise KeyError(f'no foot {foot_id!r}; feet are LF, RF, LH, RH')

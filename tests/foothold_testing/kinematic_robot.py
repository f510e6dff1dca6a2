"""A kinematic stand-in robot for gait tests (no physics): the trunk sits exactly at the gait's
target pose and the feet go where the joint targets put them."""

from __future__ import annotations

import numpy as np

from foothold_sim.gait import CrawlGait, GaitObservation
from foothold_sim.geometry import rot_z
from foothold_sim.kinematics import LegKinematics

DT_S = 0.005
GROUND_Z_M = 0.0


class KinematicRobot:
    """Trunk exactly at the gait's target pose, feet where the joint targets put them."""

    def __init__(self, gait: CrawlGait, ground: bool = True) -> None:
        self.gait, self.ground = gait, ground
        self.kin = LegKinematics(gait.robot)
        self.radius = gait.robot.foot_radius_m
        self.base = np.array([0.0, 0.0, GROUND_Z_M + self.radius + gait.config.standing_height_m])
        self.rot = np.eye(3)
        self.feet = self.base + gait.nominal_feet_m
        self.q = self.kin.inverse(gait.nominal_feet_m)
        self.time_s = 0.0

    def observe(self) -> GaitObservation:
        touching = self.feet[:, 2] <= GROUND_Z_M + self.radius + 1e-4
        forces = np.where(touching & self.ground, 100.0, 0.0)
        return GaitObservation(
            self.time_s, self.base.copy(), self.rot.copy(), self.q.copy(), self.feet.copy(), forces
        )

    def tick(self) -> None:
        command = self.gait.update(self.observe())
        self.base = self.gait.body_target_m
        self.rot = rot_z(self.gait.yaw_target_rad)
        self.q = command.q_des_rad
        feet = self.base + self.kin.forward(self.q) @ self.rot.T
        moving = ~command.stance
        if self.ground:
            feet[:, 2] = np.maximum(feet[:, 2], GROUND_Z_M + self.radius)
        self.feet[moving] = feet[moving]
        self.time_s += DT_S

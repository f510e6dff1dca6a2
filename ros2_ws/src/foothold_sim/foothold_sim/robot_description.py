"""A StarlETH-like quadruped as URDF, generated from named parameters.

Sources: StarlETH (Hutter et al., "StarlETH: a compliant quadrupedal robot for fast, efficient,
and versatile locomotion", CLAWAR 2012; thesis chapter 3): about 23 kg, about 0.5 m long,
3 series-elastic joints per leg (HAA hip abduction/adduction, HFE hip flexion/extension, KFE
knee flexion/extension), thigh and shank about 0.2 m, point-like rubber feet. The numbers below
are rounded values of that size, not a calibrated model of the real robot.

Only the feet and the trunk have collision shapes: every extra shape near a heightfield adds
contact work to each physics step (docs/simulator.md), and on 6 cm terrain the thigh and shank
do not reach the ground before the trunk does.
"""

from __future__ import annotations

import hashlib
import math
import os
import tempfile
from dataclasses import asdict, dataclass
from pathlib import Path

from foothold_msgs_py.atomic_file import write_text

FOOT_IDS = ('LF', 'RF', 'LH', 'RH')  # order of feet everywhere (foothold_msgs/QuadrupedState)
JOINT_KINDS = ('HAA', 'HFE', 'KFE')  # per leg, from the trunk outwards
JOINT_NAMES = tuple(f'{foot}_{kind}' for foot in FOOT_IDS for kind in JOINT_KINDS)


@dataclass(frozen=True)
class RobotParams:
    """Geometry, masses and limits of the StarlETH-like robot; SI units in the names."""

    base_length_m: float = 0.50  # trunk box, StarlETH is ~0.5 m long
    base_width_m: float = 0.30
    base_height_m: float = 0.14
    base_mass_kg: float = 15.0  # trunk with electronics and batteries; total ~23 kg
    hip_offset_x_m: float = 0.25  # HAA axis from trunk centre, fore (+) / hind (-)
    hip_offset_y_m: float = 0.17  # HAA axis from trunk centre, left (+) / right (-)
    hip_mass_kg: float = 0.6  # HAA drive and bracket
    thigh_length_m: float = 0.20  # HFE to KFE, StarlETH ~0.2 m
    thigh_mass_kg: float = 1.1  # carries the knee drive
    shank_length_m: float = 0.22  # KFE to foot centre, StarlETH ~0.2-0.25 m
    shank_mass_kg: float = 0.25  # shank tube and foot sensor
    foot_radius_m: float = 0.025  # ball foot, ~5 cm diameter
    foot_mass_kg: float = 0.05
    link_radius_m: float = 0.03  # visual/inertia cylinder radius of thigh and shank
    haa_limit_rad: float = 0.6  # |HAA| range
    hfe_limit_rad: float = 1.6  # |HFE| range
    kfe_limit_rad: float = 2.4  # knee range on its bending side (0 = straight leg)
    joint_torque_limit_nm: float = 40.0  # StarlETH SEA drives, ~40 N m peak
    joint_velocity_limit_radps: float = 10.0
    # X configuration as StarlETH: front knees point backward, hind knees forward.
    front_knees_backward: bool = True

    @property
    def total_mass_kg(self) -> float:
        """Mass of the whole robot."""
        leg = self.hip_mass_kg + self.thigh_mass_kg + self.shank_mass_kg + self.foot_mass_kg
        return self.base_mass_kg + 4.0 * leg

    def hip_position_m(self, foot_id: str) -> tuple[float, float, float]:
        """HAA/HFE origin of leg `foot_id` in the trunk frame."""
        sign_x = 1.0 if foot_id[1] == 'F' else -1.0
        sign_y = 1.0 if foot_id[0] == 'L' else -1.0
        return (sign_x * self.hip_offset_x_m, sign_y * self.hip_offset_y_m, 0.0)

    def knee_sign(self, foot_id: str) -> float:
        """Sign of the KFE angle when the knee bends: -1 knee points backward, +1 forward."""
        front = foot_id[1] == 'F'
        backward = front == self.front_knees_backward
        return -1.0 if backward else 1.0

    def kfe_limits_rad(self, foot_id: str) -> tuple[float, float]:
        """(lower, upper) KFE limit: the knee bends to one side only."""
        if self.knee_sign(foot_id) < 0.0:
            return (-self.kfe_limit_rad, 0.05)
        return (-0.05, self.kfe_limit_rad)


def _box_inertia(mass: float, lx: float, ly: float, lz: float) -> tuple[float, float, float]:
    """Principal inertias of a solid box."""
    return (
        mass * (ly**2 + lz**2) / 12.0,
        mass * (lx**2 + lz**2) / 12.0,
        mass * (lx**2 + ly**2) / 12.0,
    )


def _cylinder_inertia(mass: float, radius: float, length: float) -> tuple[float, float, float]:
    """Principal inertias of a solid cylinder along z."""
    side = mass * (3.0 * radius**2 + length**2) / 12.0
    return (side, side, mass * radius**2 / 2.0)


def _inertial(mass: float, inertia: tuple[float, float, float], z: float = 0.0) -> str:
    """URDF <inertial> element with a centre of mass at (0, 0, z)."""
    ixx, iyy, izz = inertia
    return (
        f'<inertial><origin xyz="0 0 {z:.6f}"/><mass value="{mass:.6f}"/>'
        f'<inertia ixx="{ixx:.8f}" ixy="0" ixz="0" iyy="{iyy:.8f}" iyz="0" '
        f'izz="{izz:.8f}"/></inertial>'
    )


def _leg_urdf(params: RobotParams, foot: str) -> str:
    """Links and joints of one leg: hip (HAA, axis x), thigh (HFE, y), shank (KFE, y), foot."""
    p = params
    hx, hy, hz = p.hip_position_m(foot)
    tau, vel = p.joint_torque_limit_nm, p.joint_velocity_limit_radps
    k_lo, k_hi = p.kfe_limits_rad(foot)
    hip_inertia = _cylinder_inertia(p.hip_mass_kg, 0.04, 0.06)
    thigh_inertia = _cylinder_inertia(p.thigh_mass_kg, p.link_radius_m, p.thigh_length_m)
    shank_inertia = _cylinder_inertia(p.shank_mass_kg, 0.6 * p.link_radius_m, p.shank_length_m)
    ball = (2.0 / 5.0) * p.foot_mass_kg * p.foot_radius_m**2
    half_thigh, half_shank = p.thigh_length_m / 2.0, p.shank_length_m / 2.0

    def joint(
        name: str, parent: str, child: str, xyz: str, axis: str, lo: float, hi: float
    ) -> str:
        return (
            f'<joint name="{name}" type="revolute"><parent link="{parent}"/>'
            f'<child link="{child}"/><origin xyz="{xyz}"/><axis xyz="{axis}"/>'
            f'<limit lower="{lo:.4f}" upper="{hi:.4f}" effort="{tau}" velocity="{vel}"/>'
            '<dynamics damping="0.0" friction="0.0"/></joint>'
        )

    def cylinder_visual(length: float, radius: float) -> str:
        return (
            f'<visual><origin xyz="0 0 {-length / 2.0:.4f}"/><geometry><cylinder '
            f'radius="{radius:.4f}" length="{length:.4f}"/></geometry>'
            '<material name="leg"/></visual>'
        )

    return ''.join(
        (
            f'<link name="{foot}_HIP">{_inertial(p.hip_mass_kg, hip_inertia)}</link>',
            joint(
                f'{foot}_HAA',
                'base',
                f'{foot}_HIP',
                f'{hx} {hy} {hz}',
                '1 0 0',
                -p.haa_limit_rad,
                p.haa_limit_rad,
            ),
            f'<link name="{foot}_THIGH">',
            _inertial(p.thigh_mass_kg, thigh_inertia, -half_thigh),
            cylinder_visual(p.thigh_length_m, p.link_radius_m),
            '</link>',
            joint(
                f'{foot}_HFE',
                f'{foot}_HIP',
                f'{foot}_THIGH',
                '0 0 0',
                '0 1 0',
                -p.hfe_limit_rad,
                p.hfe_limit_rad,
            ),
            f'<link name="{foot}_SHANK">',
            _inertial(p.shank_mass_kg, shank_inertia, -half_shank),
            cylinder_visual(p.shank_length_m, 0.6 * p.link_radius_m),
            '</link>',
            joint(
                f'{foot}_KFE',
                f'{foot}_THIGH',
                f'{foot}_SHANK',
                f'0 0 {-p.thigh_length_m}',
                '0 1 0',
                k_lo,
                k_hi,
            ),
            f'<link name="{foot}_FOOT">',
            _inertial(p.foot_mass_kg, (ball, ball, ball)),
            (
                f'<visual><geometry><sphere radius="{p.foot_radius_m}"/></geometry>'
                '<material name="foot"/></visual>'
            ),
            f'<collision><geometry><sphere radius="{p.foot_radius_m}"/></geometry></collision>',
            '</link>',
            (
                f'<joint name="{foot}_FOOT_FIXED" type="fixed"><parent link="{foot}_SHANK"/>'
                f'<child link="{foot}_FOOT"/><origin xyz="0 0 {-p.shank_length_m}"/></joint>'
            ),
        )
    )


def robot_urdf(params: RobotParams | None = None) -> str:
    """URDF text of the robot described by `params` (defaults: StarlETH-like)."""
    p = params or RobotParams()
    size = f'{p.base_length_m} {p.base_width_m} {p.base_height_m}'
    base_inertia = _box_inertia(p.base_mass_kg, p.base_length_m, p.base_width_m, p.base_height_m)
    parts = [
        '<?xml version="1.0"?>',
        '<!-- Generated by foothold_sim.robot_description from RobotParams: '
        + ', '.join(f'{k}={v}' for k, v in asdict(p).items())
        + ' -->',
        '<robot name="starleth_like">',
        '<material name="body"><color rgba="0.85 0.45 0.1 1"/></material>',
        '<material name="leg"><color rgba="0.25 0.25 0.25 1"/></material>',
        '<material name="foot"><color rgba="0.1 0.1 0.1 1"/></material>',
        f'<link name="base">{_inertial(p.base_mass_kg, base_inertia)}',
        f'<visual><geometry><box size="{size}"/></geometry><material name="body"/></visual>',
        f'<collision><geometry><box size="{size}"/></geometry></collision></link>',
    ]
    parts.extend(_leg_urdf(p, foot) for foot in FOOT_IDS)
    parts.append('</robot>')
    return '\n'.join(parts) + '\n'


def write_robot_urdf(
    params: RobotParams | None = None, cache_dir: str | os.PathLike | None = None
) -> Path:
    """Write the URDF to a content-addressed cache file (for pybullet.loadURDF); return it."""
    text = robot_urdf(params)
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    base = Path(cache_dir) if cache_dir else Path(tempfile.gettempdir()) / 'foothold_sim'
    base.mkdir(parents=True, exist_ok=True)
    path = base / f'starleth_like_{digest}.urdf'
    if not path.exists():
        write_text(path, text, replace=True)  # same content, same name: replacing is harmless
    return path


def nominal_standing_height_m(params: RobotParams, knee_angle_rad: float = 1.0) -> float:
    """Hip-to-foot-centre height for a leg with the knee bent by `knee_angle_rad`."""
    l1, l2 = params.thigh_length_m, params.shank_length_m
    return math.sqrt(l1**2 + l2**2 + 2.0 * l1 * l2 * math.cos(knee_angle_rad))

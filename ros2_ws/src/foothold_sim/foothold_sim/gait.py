"""Static crawl gait (thesis 3.1.1): one leg at a time, CoM kept inside the support triangle.

Plain Python/numpy: the gait sees the robot only through `GaitObservation` and answers with
joint targets, so it runs against PyBullet (foothold_sim.world) or anything else.

Cycle, per leg in the thesis order RF, LH, LF, RH:
1. shift: with all four feet down, move the trunk to the point of the next support triangle
   (the three other feet, shrunk by `support_margin_m`) closest to where the command wants it;
2. swing: lift, move over the terrain with an apex `swing_apex_m` above the higher end (raised
   where the map under the path rises above that, `swing_clearance_m`), lower until the foot
   reports contact (or a timeout), then start the next leg's shift.
Stance legs are commanded by inverse kinematics from the desired trunk pose (so they move the
trunk there); the swing leg from the measured pose (so the foot goes where it should).

`update` runs every tick: it works on plain floats (a handful of numbers per leg), which costs a
fraction of numpy's per-call overhead; the once-per-phase planning keeps numpy.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from foothold_sim.errors import GaitError
from foothold_sim.foothold_selection import SwingContext
from foothold_sim.geometry import (
    clamp,
    closest_point_in_triangle,
    quaternion_xyzw,
    rot_z,
    shrink_triangle,
    smoothstep,
    support_forces,
    wrap_angle,
    yaw_of,
)
from foothold_sim.kinematics import LegKinematics
from foothold_sim.posture import SlopePosture
from foothold_sim.robot_description import FOOT_IDS, RobotParams

GRAVITY_MPS2 = 9.81
THESIS_FOOT_ORDER = ('RF', 'LH', 'LF', 'RH')  # thesis 3.1.1: front right, hind left, ...
STAND_CENTRING_TAU_S = 0.3  # standing trunk drifts to the centre of its feet with this lag
POSTURE_LEVEL = 'level'  # trunk level, standing height above the mean of the feet (thesis)
POSTURE_SLOPE = 'slope'  # trunk parallel to the feet's plane, each hip above its foot
POSTURES = (POSTURE_LEVEL, POSTURE_SLOPE)
CLEARANCE_SAMPLES = 26  # swing path points for the clearance; the 24 inner ones are checked
CLEARANCE_SPACING_M = 0.01  # disc sample spacing of the clearance check (the map's 1 cm)


@dataclass(frozen=True)
class GaitConfig:
    """Timing and geometry of the crawl; units in the names."""

    foot_order: tuple[str, ...] = THESIS_FOOT_ORDER
    standing_height_m: float = 0.34  # hip axis to foot-ball centre (knee bent ~72 deg)
    foot_offset_y_m: float = 0.03  # footholds this far outside the hips: wider support
    settle_duration_s: float = 0.5  # stand still after a reset before the first shift
    # Timing: the fastest crawl that stays static on the rough benchmark terrain
    # (bench/gait_speed): shorter shifts rock the trunk until feet lose contact.
    shift_duration_s: float = 0.4  # trunk shift before each swing
    swing_duration_s: float = 0.3  # nominal swing, lift-off to expected touchdown
    swing_apex_m: float = 0.10  # apex above the higher swing end: clears 6 cm terrain
    # Terrain-aware clearance (with a map): the ball's bottom stays this far above the highest
    # terrain within its radius plus `swing_clearance_xy_margin_m` of its path, over the whole
    # swing; the apex is raised only where the map rises above the apex above (0 = off).
    swing_clearance_m: float = 0.03
    swing_clearance_xy_margin_m: float = 0.01
    lift_fraction: float = 0.25  # share of the swing at each end without horizontal motion
    rise_fraction: float = 0.4  # share of the swing spent rising to (and lowering from) apex
    touchdown_force_n: float = 15.0  # normal force that counts as touchdown
    touchdown_min_phase: float = 0.6  # contacts earlier in the swing are the lift-off's
    touchdown_search_depth_m: float = 0.06  # keep lowering this far below the expected height
    touchdown_search_speed_mps: float = 0.2  # lowering speed after the nominal swing
    support_margin_m: float = 0.04  # CoM this far inside the support triangle (static margin)
    max_stride_m: float = 0.16  # foot advance per cycle; limits the speed (0.057 m/s)
    max_speed_mps: float = 0.08
    max_yaw_rate_radps: float = 0.25
    max_lead_m: float = 0.10  # reference point never further than this ahead of the trunk
    max_foot_behind_m: float = 0.14  # stance feet at most this far behind their nominal place
    yaw_error_clip_rad: float = 0.15  # heading feedback: trunk yaw command within this of now
    height_filter_tau_s: float = 0.3  # low-pass of the trunk height target
    # Trunk posture (foothold_sim.posture): 'level' is the thesis crawl, bit for bit; 'slope'
    # tilts the trunk with the plane of the stance feet so no leg runs out of reach on slopes.
    posture: str = POSTURE_LEVEL
    tilt_filter_tau_s: float = 0.3  # slope posture: low-pass of the trunk tilt target
    # Slope posture only: during each shift and swing the plane of the feet takes the coming
    # foothold of the next swing leg instead of its old one, so the trunk is already lowered
    # and tilted when that foot has to reach down a stair (a 12 cm step below a 0.34 m stance
    # is beyond the 0.42 m leg). Off = the slope posture of the stance feet alone.
    posture_anticipates_foothold: bool = False
    # Slope posture only: no fitted hip higher than this above its own foot (0 = no cap). The
    # least-squares plane of feet on different stairs can put one hip a step higher than the
    # standing height; the leg (thigh 0.20 + shank 0.22 m) is then straight and cannot push.
    max_hip_height_m: float = 0.0

    @property
    def cycle_duration_s(self) -> float:
        """Nominal duration of one crawl cycle (four shifts and four swings)."""
        return len(self.foot_order) * (self.shift_duration_s + self.swing_duration_s)


# The crawl for terrains of stairs, stones and trenches (docs/crawl_on_families.md): the slope
# posture fitted to the coming support, every hip within reach of its foot (0.37 m: the 0.42 m
# leg less a margin for a foot up to 0.2 m off its hip in xy). The thesis crawl is untouched.
FAMILY_GAIT_CHANGES = {
    'posture': POSTURE_SLOPE,
    'posture_anticipates_foothold': True,
    'max_hip_height_m': 0.37,
}


def family_gait(config: GaitConfig | None = None) -> GaitConfig:
    """`config` (default GaitConfig()) with the family crawl's posture (FAMILY_GAIT_CHANGES)."""
    return dataclasses.replace(config or GaitConfig(), **FAMILY_GAIT_CHANGES)


class Phase(enum.Enum):
    """What the gait is doing now."""

    STAND = 'stand'
    SHIFT = 'shift'
    SWING = 'swing'


@dataclass(frozen=True)
class GaitObservation:
    """What the gait needs to know each tick (world frame, SI units)."""

    time_s: float
    base_position_m: np.ndarray  # (3,)
    base_rotation: np.ndarray  # (3, 3) trunk-to-world rotation matrix
    joint_positions_rad: np.ndarray  # (4, 3) legs in FOOT_IDS order, joints HAA, HFE, KFE
    foot_positions_m: np.ndarray  # (4, 3) foot-ball centres
    foot_normal_forces_n: np.ndarray  # (4,) total contact normal force per foot


@dataclass(frozen=True)
class JointCommand:
    """Joint targets for the torque-limited PD joints, legs in FOOT_IDS order."""

    q_des_rad: np.ndarray  # (4, 3)
    tau_ff_nm: np.ndarray  # (4, 3) gravity compensation of the stance legs
    stance: np.ndarray  # (4,) bool, legs the gait counts as supporting


class CrawlGait:
    """Static crawl controller: call `reset`, `set_command`, then `update` every tick."""

    def __init__(
        self,
        config: GaitConfig | None = None,
        robot: RobotParams | None = None,
        height_fn: Callable[[float, float], float] | None = None,
    ) -> None:
        """Store the configuration; `height_fn(x, y)` is the terrain map, if the robot has one."""
        self.config = config or GaitConfig()
        self.robot = robot or RobotParams()
        if sorted(self.config.foot_order) != sorted(FOOT_IDS):
            raise GaitError(f'foot_order {self.config.foot_order} must list each of {FOOT_IDS}')
        if self.config.posture not in POSTURES:
            raise GaitError(
                f'posture {self.config.posture!r} is not known; use one of {", ".join(POSTURES)}'
            )
        self.kin = LegKinematics(self.robot)
        self.height_fn = height_fn
        self.weight_n = self.robot.total_mass_kg * GRAVITY_MPS2
        self._order = [FOOT_IDS.index(f) for f in self.config.foot_order]
        self._nominal = self.kin.hips.copy()
        self._nominal[:, 1] += np.sign(self._nominal[:, 1]) * self.config.foot_offset_y_m
        self._nominal[:, 2] = -self.config.standing_height_m
        self._nominal_centre = self._nominal.mean(axis=0).tolist()
        # None = the level posture (the code paths of the thesis crawl, untouched).
        self.posture: SlopePosture | None = None
        if self.config.posture == POSTURE_SLOPE:
            c = self.config
            excess = c.max_hip_height_m - c.standing_height_m if c.max_hip_height_m > 0 else None
            self.posture = SlopePosture(
                self.kin.hips, c.tilt_filter_tau_s, c.height_filter_tau_s, max_hip_excess_m=excess
            )
        self.speed_mps = 0.0
        self.yaw_rate_radps = 0.0
        self.phase = Phase.STAND
        self.touchdown_timeouts = 0
        # Foothold selection hook (foothold_sim.foothold_selection): None = nominal footholds.
        self.foothold_selector: Callable[[SwingContext], np.ndarray] | None = None
        self._anticipate = self.posture is not None and self.config.posture_anticipates_foothold
        self._coming: tuple[int, list[float]] | None = None  # (leg, foothold) of the next swing
        self._initialised = False

    # -- commands ---------------------------------------------------------------------------
    def set_command(self, speed_mps: float, yaw_rate_radps: float = 0.0) -> None:
        """Walk at `speed_mps` along the trunk x axis while turning at `yaw_rate_radps`."""
        if not (math.isfinite(speed_mps) and math.isfinite(yaw_rate_radps)):
            raise GaitError(f'command must be finite, got {speed_mps}, {yaw_rate_radps}')
        c = self.config
        max_speed = min(c.max_speed_mps, c.max_stride_m / c.cycle_duration_s)
        self.speed_mps = float(np.clip(speed_mps, -max_speed, max_speed))
        self.yaw_rate_radps = float(
            np.clip(yaw_rate_radps, -c.max_yaw_rate_radps, c.max_yaw_rate_radps)
        )

    @property
    def nominal_feet_m(self) -> np.ndarray:
        """Nominal stance foot-ball centres (4, 3) in the trunk frame."""
        return self._nominal.copy()

    def nominal_joint_positions(self) -> np.ndarray:
        """Joint angles (4, 3) of the nominal standing pose."""
        return self.kin.inverse(self._nominal)

    def reset(self, obs: GaitObservation) -> None:
        """Start standing where the robot is now (after placement)."""
        self._ref_xy = tuple(obs.base_position_m[:2].tolist())  # plain floats, see module doc
        self._ref_yaw = yaw_of(obs.base_rotation)
        self._body_xy = self._ref_xy
        self._body_xy_start = self._ref_xy
        self._body_xy_goal = self._ref_xy
        self._height_ref = float(np.mean(obs.foot_positions_m[:, 2]))
        self._rotation_des = None  # level posture: rot_z(yaw target)
        if self.posture is not None:
            self._rotation_des = self.posture.reset(obs.foot_positions_m.tolist(), self._ref_yaw)
        self._last_time = obs.time_s
        self._phase_start = obs.time_s
        self._slot = 0
        self._stance = np.ones(4, bool)
        self.phase = Phase.STAND
        self._swing = None
        self._coming = None
        self._body_des = tuple(obs.base_position_m.tolist())
        self._yaw_des = self._ref_yaw
        self._initialised = True

    # -- main update ------------------------------------------------------------------------
    def update(self, obs: GaitObservation) -> JointCommand:
        """Advance the gait to `obs.time_s` and return the joint command."""
        if not self._initialised:
            self.reset(obs)
        c = self.config
        dt = max(obs.time_s - self._last_time, 0.0)
        self._last_time = obs.time_s
        yaw_meas = yaw_of(obs.base_rotation)
        base = obs.base_position_m.tolist()
        feet = obs.foot_positions_m.tolist()
        self._advance_reference(dt, base)
        self._advance_phase(obs, feet, dt)
        yaw_err = wrap_angle(self._ref_yaw - yaw_meas)
        yaw_des = yaw_meas + clamp(yaw_err, -c.yaw_error_clip_rad, c.yaw_error_clip_rad)
        self._yaw_des = yaw_des
        if self.posture is None:
            self._filter_height(feet, dt)
            self._body_des = (*self._body_xy, self._height_ref + c.standing_height_m)
            feet_body = _in_yawed_frame(feet, self._body_des, yaw_des)
        else:
            coming = self._coming_foothold()
            rotation = self.posture.update(feet, self._stance.tolist(), dt, yaw_des, coming)
            self._rotation_des = rotation
            self._body_des = (*self._body_xy, self.posture.height_ref_m + c.standing_height_m)
            feet_body = [_in_trunk_frame(foot, self._body_des, rotation) for foot in feet]
        if self._swing is not None:
            feet_body[self._swing['leg']] = _in_trunk_frame(
                self._swing_target(obs.time_s), base, obs.base_rotation.tolist()
            )
        q_des = self.kin.inverse(feet_body)
        return JointCommand(
            q_des_rad=q_des,
            tau_ff_nm=self._gravity_torques(obs, base, feet),
            stance=self._stance.copy(),
        )

    def _coming_foothold(self) -> tuple[int, list[float]] | None:
        """(leg, foothold) the slope posture fits in place of that leg's foot when it
        anticipates: the swing's target, or in a shift the next swing leg's nominal foothold."""
        if not self._anticipate:
            return None
        if self._swing is not None:
            return self._swing['leg'], self._swing['target']
        return self._coming if self.phase is Phase.SHIFT else None

    # -- reference and phases ---------------------------------------------------------------
    def _advance_reference(self, dt: float, base: list[float]) -> None:
        """Move the reference point along the commanded path, never too far ahead of `base`."""
        self._ref_yaw = wrap_angle(self._ref_yaw + self.yaw_rate_radps * dt)
        hx, hy = math.cos(self._ref_yaw), math.sin(self._ref_yaw)
        rx, ry = self._ref_xy
        lead = ((rx - base[0]) * hx + (ry - base[1]) * hy) * math.copysign(1.0, self.speed_mps)
        if lead < self.config.max_lead_m:
            self._ref_xy = (rx + hx * self.speed_mps * dt, ry + hy * self.speed_mps * dt)

    def _filter_height(self, feet: list[list[float]], dt: float) -> None:
        """Low-pass the trunk height target towards the mean height of the stance feet."""
        stance_z = [foot[2] for foot, down in zip(feet, self._stance.tolist()) if down]
        alpha = 1.0 - math.exp(-dt / self.config.height_filter_tau_s) if dt > 0.0 else 0.0
        self._height_ref += alpha * (sum(stance_z) / len(stance_z) - self._height_ref)

    def _walking(self) -> bool:
        """True when the command asks for motion."""
        return abs(self.speed_mps) > 1e-6 or abs(self.yaw_rate_radps) > 1e-6

    def _advance_phase(self, obs: GaitObservation, feet: list[list[float]], dt: float) -> None:
        """Run the stand -> shift -> swing -> shift ... state machine (`feet`: obs's as lists)."""
        c = self.config
        elapsed = obs.time_s - self._phase_start
        if self.phase is Phase.STAND:
            alpha = 1.0 - math.exp(-dt / STAND_CENTRING_TAU_S)
            self._body_xy = _lerp(self._body_xy, self._stand_point(feet), alpha)
            if self._walking() and elapsed >= c.settle_duration_s:
                self._start_shift(obs)  # STAND -> SHIFT
        elif self.phase is Phase.SHIFT:
            s = smoothstep(elapsed / c.shift_duration_s)
            self._body_xy = _lerp(self._body_xy_start, self._body_xy_goal, s)
            if elapsed >= c.shift_duration_s:
                self._start_swing(obs)  # SHIFT -> SWING
        elif self.phase is Phase.SWING:
            leg = self._swing['leg']
            progress = elapsed / c.swing_duration_s
            touched = (
                progress >= c.touchdown_min_phase
                and obs.foot_normal_forces_n[leg] >= c.touchdown_force_n
            )
            timeout = elapsed >= c.swing_duration_s + self._search_duration_s()
            if touched or timeout:
                self.touchdown_timeouts += int(timeout and not touched)
                self._stance[leg] = True
                self._swing = None
                self._slot = (self._slot + 1) % len(self._order)
                if self._walking():
                    self._start_shift(obs)  # SWING -> SHIFT
                else:
                    self._coming = None
                    self.phase, self._phase_start = Phase.STAND, obs.time_s  # SWING -> STAND

    def _search_duration_s(self) -> float:
        """Extra time allowed after the nominal swing to find the ground."""
        c = self.config
        return c.touchdown_search_depth_m / c.touchdown_search_speed_mps

    def _stand_point(self, feet: list[list[float]]) -> tuple[float, float]:
        """Trunk xy that centres the trunk over its four feet."""
        centre_x = sum(foot[0] for foot in feet) / len(feet)
        centre_y = sum(foot[1] for foot in feet) / len(feet)
        c, s = math.cos(self._ref_yaw), math.sin(self._ref_yaw)
        nx, ny, _ = self._nominal_centre
        return centre_x - (c * nx - s * ny), centre_y - (s * nx + c * ny)

    def _start_shift(self, obs: GaitObservation) -> None:
        """Choose the trunk goal inside the next support triangle (margin included)."""
        c = self.config
        leg = self._order[self._slot]
        others = [i for i in range(4) if i != leg]
        tri = shrink_triangle(obs.foot_positions_m[others, :2], c.support_margin_m)
        heading = np.array([math.cos(self._ref_yaw), math.sin(self._ref_yaw)])
        wanted = np.array(self._ref_xy) + heading * self.speed_mps * (
            c.shift_duration_s + c.swing_duration_s
        )
        wanted = self._within_reach(wanted, obs.foot_positions_m[:, :2], heading)
        self._body_xy_start = self._body_xy
        self._body_xy_goal = tuple(closest_point_in_triangle(wanted, tri).tolist())
        if self._anticipate:
            # While the leg still stands, its coming foothold may only lower the fit: a trunk
            # raised for a step up would pull the standing leg out of reach.
            coming, _ = self._nominal_foothold(leg, self._body_xy_goal)
            here_z = float(obs.foot_positions_m[leg, 2])
            coming[2] = min(self._foothold_height(coming, here_z), here_z)
            self._coming = (leg, coming.tolist())
        self.phase, self._phase_start = Phase.SHIFT, obs.time_s

    def _foothold_height(self, point: np.ndarray, fallback_z: float) -> float:
        """Ball-centre height of a foothold at `point` (xy) from the map, else `fallback_z`."""
        if self.height_fn is None:
            return float(fallback_z)
        return float(self.height_fn(point[0], point[1])) + self.robot.foot_radius_m

    def _within_reach(
        self, wanted: np.ndarray, feet_xy: np.ndarray, heading: np.ndarray
    ) -> np.ndarray:
        """Pull `wanted` back along (or forward against) the heading until no stance foot is
        more than max_foot_behind_m behind (or ahead of) its nominal place: legs stay in reach."""
        nominal_xy = (rot_z(self._ref_yaw) @ self._nominal.T).T[:, :2]
        rel = ((feet_xy - nominal_xy) - wanted) @ heading  # foot ahead of its nominal place
        limit = self.config.max_foot_behind_m
        along = float(wanted @ heading)
        high = along + float(np.min(rel)) + limit  # largest along-heading trunk position
        low = along + float(np.max(rel)) - limit
        if low > high:
            return wanted
        return wanted + heading * (float(np.clip(along, low, high)) - along)

    def _nominal_foothold(self, leg: int, body_xy: Sequence[float]) -> tuple[np.ndarray, float]:
        """Nominal foothold of `leg` (3,) for a trunk at `body_xy`, half a stride ahead of
        its nominal place, and the heading it is planned for (z: 0, set by the caller)."""
        c = self.config
        half_cycle = c.cycle_duration_s / 2.0
        yaw_f = self._ref_yaw + self.yaw_rate_radps * half_cycle
        lead = float(
            np.clip(self.speed_mps * half_cycle, -c.max_stride_m / 2.0, c.max_stride_m / 2.0)
        )
        heading = np.array([math.cos(yaw_f), math.sin(yaw_f), 0.0])
        centre = np.array([*body_xy, 0.0])
        return centre + rot_z(yaw_f) @ self._nominal[leg] + heading * lead, yaw_f

    def _start_swing(self, obs: GaitObservation) -> None:
        """Lift the next leg towards a foothold half a stride ahead of its nominal place."""
        c = self.config
        leg = self._order[self._slot]
        target, yaw_f = self._nominal_foothold(leg, self._body_xy)
        if self.foothold_selector is not None:
            target[:2] = self.foothold_selector(self._swing_context(leg, target, yaw_f, obs))
        start = obs.foot_positions_m[leg].copy()
        radius = self.robot.foot_radius_m
        target[2] = self.height_fn(target[0], target[1]) + radius if self.height_fn else start[2]
        apex = float(max(start[2], target[2]) + c.swing_apex_m)
        if self.height_fn is not None and c.swing_clearance_m > 0.0:
            apex = max(apex, self._clearance_apex(start.tolist(), target.tolist()))
        self._swing = {
            'leg': leg,
            'start': start.tolist(),
            'target': target.tolist(),
            'apex': apex,
        }
        self._stance[leg] = False
        self.phase, self._phase_start = Phase.SWING, obs.time_s

    def _clearance_apex(self, start: list[float], target: list[float]) -> float:
        """Lowest apex with which the swing path (`_swing_target`) keeps the ball's bottom
        `swing_clearance_m` above the terrain near it: z(s) is affine in the apex in the rise,
        hold and descent parts, so each sample of the path gives a lower bound."""
        c = self.config
        radius = self.robot.foot_radius_m
        s, xy = _swing_samples(c, start, target)
        offsets = _DISC_CACHE.get(radius + c.swing_clearance_xy_margin_m)
        px = xy[:, None, 0] + offsets[None, :, 0]
        py = xy[:, None, 1] + offsets[None, :, 1]
        top = np.asarray(self.height_fn(px, py), dtype=np.float64).reshape(px.shape).max(axis=1)
        need = top + radius + c.swing_clearance_m  # ball centre height each sample needs
        rise = c.rise_fraction
        up = s < rise
        down = s >= 1.0 - rise
        hold = ~(up | down)
        bounds = [need[hold]]
        g_up = _smoothstep_array(s[up] / rise)
        z0 = start[2]
        bounds.append(z0 + np.maximum(need[up] - z0, 0.0) / np.maximum(g_up, 1e-6))
        g_down = _smoothstep_array((s[down] - 1.0 + rise) / rise)
        zt = target[2]
        bounds.append(zt + np.maximum(need[down] - zt, 0.0) / np.maximum(1.0 - g_down, 1e-6))
        return float(max(np.max(b) if b.size else -math.inf for b in bounds))

    def _swing_context(
        self, leg: int, target: np.ndarray, yaw_f: float, obs: GaitObservation
    ) -> SwingContext:
        """What a foothold selector needs to know about the swing that starts now."""
        stance_point = np.array(self._body_xy) + (rot_z(self._ref_yaw) @ self._nominal[leg])[:2]
        n = len(self._order)
        next_legs = tuple(self._order[(self._slot + k) % n] for k in range(1, n))
        return SwingContext(
            leg=leg,
            nominal_xy=target[:2].copy(),
            heading_rad=yaw_f,
            feet_xy=obs.foot_positions_m[:, :2].copy(),
            stance_point_xy=stance_point,
            next_legs=next_legs,
            feet_xyz=obs.foot_positions_m.copy(),
            body_quaternion_xyzw=quaternion_xyzw(obs.base_rotation),
        )

    def _swing_target(self, time_s: float) -> list[float]:
        """Swing foot position: vertical lift, horizontal move near the apex, vertical descent
        (zero speed at both ends, no scuffing of steps next to the feet), then search."""
        c = self.config
        sw = self._swing
        elapsed = time_s - self._phase_start
        s = elapsed / c.swing_duration_s
        lift = c.lift_fraction
        x, y, _ = _lerp(sw['start'], sw['target'], smoothstep((s - lift) / (1.0 - 2.0 * lift)))
        rise = c.rise_fraction
        if s < rise:
            z = sw['start'][2] + smoothstep(s / rise) * (sw['apex'] - sw['start'][2])
        elif s < 1.0 - rise:
            z = sw['apex']
        elif s < 1.0:
            z = sw['apex'] + smoothstep((s - 1.0 + rise) / rise) * (sw['target'][2] - sw['apex'])
        else:
            depth = (elapsed - c.swing_duration_s) * c.touchdown_search_speed_mps
            z = sw['target'][2] - min(depth, c.touchdown_search_depth_m)
        return [x, y, z]

    def _gravity_torques(
        self, obs: GaitObservation, base: list[float], feet: list[list[float]]
    ) -> np.ndarray:
        """Joint torques of the stance legs carrying the weight (statics, tau = J^T f)."""
        legs = [leg for leg, down in enumerate(self._stance.tolist()) if down]
        shares = support_forces([feet[leg][:2] for leg in legs], base[:2], self.weight_n)
        down_body = [-v for v in obs.base_rotation[2].tolist()]  # world -z in the trunk frame
        foot_forces = [[0.0, 0.0, 0.0] for _ in range(4)]  # the swing foot carries nothing
        for leg, share in zip(legs, shares.tolist()):
            foot_forces[leg] = [share * v for v in down_body]  # the foot pushes down
        return self.kin.joint_torques(obs.joint_positions_rad, foot_forces)

    @property
    def body_target_m(self) -> np.ndarray:
        """Trunk position (3,) the stance legs drive towards (world frame)."""
        return np.array(self._body_des)

    @property
    def yaw_target_rad(self) -> float:
        """Trunk heading the stance legs drive towards."""
        return self._yaw_des

    @property
    def rotation_target(self) -> np.ndarray:
        """Trunk-to-world rotation (3, 3) the stance legs drive towards."""
        if self._rotation_des is None:
            return rot_z(self._yaw_des)
        return np.array(self._rotation_des)

    @property
    def swing_leg(self) -> str | None:
        """Foot id of the leg in swing, or None."""
        return None if self._swing is None else FOOT_IDS[self._swing['leg']]


class _DiscOffsets:
    """Disc sample offsets (K, 2) at 1 cm per radius, built once."""

    def __init__(self) -> None:
        self._cache: dict[float, np.ndarray] = {}

    def get(self, radius_m: float) -> np.ndarray:
        if radius_m not in self._cache:
            from foothold_sim.support import disc_offsets

            self._cache[radius_m] = disc_offsets(radius_m, CLEARANCE_SPACING_M)
        return self._cache[radius_m]


_DISC_CACHE = _DiscOffsets()


def _smoothstep_array(u: np.ndarray) -> np.ndarray:
    """smoothstep of an array (geometry.smoothstep: 3u^2 - 2u^3 on [0, 1])."""
    u = np.clip(u, 0.0, 1.0)
    return u * u * (3.0 - 2.0 * u)


def _swing_samples(
    config: GaitConfig, start: list[float], target: list[float]
) -> tuple[np.ndarray, np.ndarray]:
    """Swing phases s and foot xy (n, 2) where the foot moves horizontally (as
    `CrawlGait._swing_target`); the vertical lift and set-down stay over their own footholds."""
    lift = config.lift_fraction
    s = np.linspace(lift, 1.0 - lift, CLEARANCE_SAMPLES)[1:-1]
    u = _smoothstep_array((s - lift) / (1.0 - 2.0 * lift))
    a = np.asarray(start[:2], dtype=np.float64)
    b = np.asarray(target[:2], dtype=np.float64)
    return s, a[None, :] + u[:, None] * (b - a)[None, :]


def _lerp(a: Sequence[float], b: Sequence[float], s: float) -> tuple[float, ...]:
    """a + s (b - a), component-wise."""
    return tuple([ai + s * (bi - ai) for ai, bi in zip(a, b)])


def _in_yawed_frame(
    points: list[list[float]], origin: Sequence[float], yaw: float
) -> list[list[float]]:
    """World points (x, y, z) in the frame at `origin` turned by `yaw` about z:
    rot_z(yaw)^T (p - origin)."""
    c, s = math.cos(yaw), math.sin(yaw)
    ox, oy, oz = origin
    return [
        [(x - ox) * c + (y - oy) * s, (y - oy) * c - (x - ox) * s, z - oz] for x, y, z in points
    ]


def _in_trunk_frame(
    point: Sequence[float], origin: Sequence[float], rotation: list[list[float]]
) -> list[float]:
    """World `point` in the frame at `origin` with trunk-to-world `rotation`: R^T (p - origin)."""
    rx, ry, rz = (p - o for p, o in zip(point, origin))
    return [rotation[0][j] * rx + rotation[1][j] * ry + rotation[2][j] * rz for j in range(3)]

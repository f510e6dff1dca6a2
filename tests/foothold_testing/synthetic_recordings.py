"""Synthetic crawl-gait recordings with known slips, for tests and the builder benchmark.

The numbers only need to look like a run (a body walking straight, feet in the thesis's
crawl order, stances that slip by a chosen amount); no physics is simulated.
"""

from __future__ import annotations

import numpy as np

from foothold_recorder.recording import Foothold, GlobalTrack, Recording, RunMeta

# Crawl order (thesis 3.1.1): front right, hind left, front left, hind right.
CRAWL_ORDER = ('RF', 'LH', 'LF', 'RH')
# Nominal foot positions in the body frame (m), a StarlETH-sized stance.
FOOT_OFFSETS_M = {
    'LF': (0.30, 0.20),
    'RF': (0.30, -0.20),
    'LH': (-0.30, 0.20),
    'RH': (-0.30, -0.20),
}
SPEED_MPS = 0.1
SAMPLE_DT_S = 0.02  # 50 Hz state samples
STANCE_SAMPLES = 24  # 0.48 s stance; a new touchdown every STANCE_SAMPLES // 3 samples
ROLL_NOISE_M = 0.0005  # contact point wobble of a rolling ball foot
FOOT_RADIUS_M = 0.025  # the ball centre sits this far above a flat contact


def _yaw_quaternion(yaw_rad: float) -> tuple[float, float, float, float]:
    return (0.0, 0.0, float(np.sin(yaw_rad / 2.0)), float(np.cos(yaw_rad / 2.0)))


def synthetic_recording(
    terrain_id: str,
    run_id: str,
    date: str,
    n_footholds: int,
    rng: np.random.Generator,
    start_xy: tuple[float, float] = (0.0, 0.0),
    yaw_rad: float = 0.0,
    slip_m: np.ndarray | None = None,
    slip_direction_body_rad: np.ndarray | None = None,
    stance_samples: np.ndarray | None = None,
    terrain: object = None,
    dt_s: float = SAMPLE_DT_S,
    roll_noise_m: float = ROLL_NOISE_M,
    with_foot_centre: bool = True,
) -> Recording:
    """A run of `n_footholds` crawl footholds walking straight at `yaw_rad` from `start_xy`.

    Each foothold slips by `slip_m[i]` (default: mostly millimetres, a few centimetres) in
    body direction `slip_direction_body_rad[i]`, linearly over its `stance_samples[i]` samples.
    With `terrain`, contact heights follow it (terrain.height_at), otherwise z = 0. The ball
    centre sits FOOT_RADIUS_M above the contact point (None with with_foot_centre=False, as
    in recordings of format 1).
    """
    if slip_m is None:
        heavy = rng.random(n_footholds) < 0.03
        slip_m = np.where(
            heavy, rng.uniform(0.02, 0.08, n_footholds), rng.exponential(0.004, n_footholds)
        )
    if slip_direction_body_rad is None:
        slip_direction_body_rad = rng.uniform(-np.pi, np.pi, n_footholds)
    if stance_samples is None:
        stance_samples = np.full(n_footholds, STANCE_SAMPLES)
    step = STANCE_SAMPLES // 3
    heading = np.array([np.cos(yaw_rad), np.sin(yaw_rad)])
    left = np.array([-heading[1], heading[0]])
    start = np.asarray(start_xy, dtype=np.float64)
    quaternion = _yaw_quaternion(yaw_rad)
    footholds = []
    for i in range(n_footholds):
        foot = CRAWL_ORDER[i % 4]
        k0 = i * step
        k = np.arange(k0, k0 + int(stance_samples[i]))
        t = k * dt_s
        forward, side = FOOT_OFFSETS_M[foot]
        xy0 = start + heading * (SPEED_MPS * t[0] + forward) + left * side
        angle = yaw_rad + slip_direction_body_rad[i]
        ramp = np.linspace(0.0, 1.0, k.shape[0])[:, None]
        xy = (
            xy0
            + ramp * slip_m[i] * np.array([np.cos(angle), np.sin(angle)])
            + rng.normal(0.0, roll_noise_m, (k.shape[0], 2)) * (ramp > 0)
        )
        z = terrain.height_at(xy[:, 0], xy[:, 1]) if terrain is not None else np.zeros(len(k))
        force = np.column_stack([np.zeros(len(k)), np.zeros(len(k)), np.full(len(k), 75.0)])
        contact = np.column_stack([xy, z])
        centre = contact + (0.0, 0.0, FOOT_RADIUS_M) if with_foot_centre else None
        footholds.append(
            Foothold(
                index=i,
                foot_id=foot,
                timestamps=t,
                foot_position=contact,
                foot_orientation=np.tile(quaternion, (len(k), 1)),
                force_profile=force,
                torque_profile=np.zeros((len(k), 3)),
                foot_centre=centre,
            )
        )
    n_samples = (n_footholds - 1) * step + STANCE_SAMPLES + 1 if n_footholds else 1
    t = np.arange(n_samples) * dt_s
    body_xy = start + np.outer(SPEED_MPS * t, heading)
    track = GlobalTrack(
        timestamps=t,
        body_position=np.column_stack([body_xy, np.full(n_samples, 0.45)]),
        body_quaternion=np.tile(quaternion, (n_samples, 1)),
        twist_linear=np.tile([*(SPEED_MPS * heading), 0.0], (n_samples, 1)),
        twist_angular=np.zeros((n_samples, 3)),
        desired_speed=np.full(n_samples, SPEED_MPS),
        desired_direction=np.zeros(n_samples),
    )
    meta = RunMeta(
        terrain_id=terrain_id,
        date=date,
        run_id=run_id,
        stop_reason='synthetic',
        message_counts={'quadruped_state': n_samples},
        message_drops={},
        extra={'generator': 'foothold_testing.synthetic_recordings'},
    )
    return Recording(meta, tuple(footholds), track)


def without_swing_targets(footholds) -> tuple:
    """Footholds with their swing targets cleared: the bag does not carry /swing_target
    (docs/recording_format.md), so a run replayed from its bag has none."""
    import dataclasses

    return tuple(
        dataclasses.replace(f, nominal_target=None, commanded_target=None) for f in footholds
    )

"""Robot-state inputs of a foothold (thesis Outlook 5.1): what the patch alone cannot say.

The thesis asks for "the body pitch and roll and the identifier of the foot" and notes that
"the relation between the four feet is not captured". One vector per foothold, the same for
the dataset (at touchdown) and for the scorer (at a candidate, before the swing):
- the foot id, one-hot (LF, RF, LH, RH);
- trunk roll and pitch (rad, ZYX Euler angles of the body orientation);
- the other three feet relative to the candidate foothold, in the yaw-aligned body frame
  (x forward, y left, z up; m), in foot-id order without the foot itself;
- the inradius (m) of each support triangle the candidate makes with two of the other feet,
  in the order (o1, o2), (o1, o3), (o2, o3): the static crawl stands on such a triangle while
  one of those feet swings, and a small inradius is a support close to tipping.
Plain numpy; no learning here.
"""

from __future__ import annotations

import numpy as np

from foothold_sim.foothold_selection import inradius

FOOT_IDS = ('LF', 'RF', 'LH', 'RH')
OTHER_FEET = 3
TRIANGLES = ((0, 1), (0, 2), (1, 2))  # pairs of the other feet, with the candidate
STATE_FEATURE_NAMES = (
    *(f'foot_is_{f}' for f in FOOT_IDS),
    'roll_rad',
    'pitch_rad',
    *(f'other_{k}_{axis}_body_m' for k in range(1, OTHER_FEET + 1) for axis in 'xyz'),
    *(f'support_inradius_{a + 1}{b + 1}_m' for a, b in TRIANGLES),
)
STATE_FEATURES = len(STATE_FEATURE_NAMES)


def roll_pitch_yaw(quaternion_xyzw: np.ndarray) -> np.ndarray:
    """(N, 3) ZYX Euler angles (roll, pitch, yaw; rad) of (N, 4) x y z w quaternions."""
    q = np.asarray(quaternion_xyzw, dtype=np.float64).reshape(-1, 4)
    x, y, z, w = q.T
    roll = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return np.column_stack((roll, pitch, yaw))


def other_feet(foot_index: np.ndarray, feet_xyz: np.ndarray) -> np.ndarray:
    """(N, 3, 3) the three feet of (N, 4, 3) that are not foot_index, in foot-id order."""
    feet = np.asarray(feet_xyz, dtype=np.float64)
    index = np.asarray(foot_index, dtype=np.int64).reshape(-1)
    order = np.array([[k for k in range(4) if k != i] for i in range(4)])
    return np.take_along_axis(feet, order[index][:, :, None], axis=1)


def state_features(
    foot_index: np.ndarray,
    body_quaternion_xyzw: np.ndarray,
    candidate_xyz: np.ndarray,
    others_xyz: np.ndarray,
) -> np.ndarray:
    """(N, STATE_FEATURES) float32 state vectors of N candidates (see the module docstring).

    foot_index (N,) 0..3; body_quaternion_xyzw (N, 4) or (4,); candidate_xyz (N, 3) the ball
    centre at (or planned for) touchdown; others_xyz (N, 3, 3) the other feet, world frame.
    """
    index = np.asarray(foot_index, dtype=np.int64).reshape(-1)
    if np.any((index < 0) | (index >= len(FOOT_IDS))):
        raise ValueError(f'foot index must be 0..3 ({", ".join(FOOT_IDS)}), got {set(index)}')
    n = index.size
    quat = np.broadcast_to(np.asarray(body_quaternion_xyzw, dtype=np.float64), (n, 4))
    candidate = np.asarray(candidate_xyz, dtype=np.float64).reshape(n, 3)
    others = np.asarray(others_xyz, dtype=np.float64).reshape(n, OTHER_FEET, 3)
    angles = roll_pitch_yaw(quat)
    cos, sin = np.cos(angles[:, 2])[:, None], np.sin(angles[:, 2])[:, None]
    offset = others - candidate[:, None, :]
    body = np.stack(
        (
            cos * offset[..., 0] + sin * offset[..., 1],
            -sin * offset[..., 0] + cos * offset[..., 1],
            offset[..., 2],
        ),
        axis=-1,
    )
    inradii = np.column_stack(
        [
            inradius(np.stack((candidate[:, :2], others[:, a, :2], others[:, b, :2]), axis=1))
            for a, b in TRIANGLES
        ]
    )
    one_hot = np.eye(len(FOOT_IDS))[index]
    out = np.column_stack((one_hot, angles[:, :2], body.reshape(n, -1), inradii))
    return out.astype(np.float32)

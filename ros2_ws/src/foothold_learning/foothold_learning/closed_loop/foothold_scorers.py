"""Foothold scorers for closed-loop selection: heuristic, svr and cnn.

A scorer answers `score(foot_id, heading_rad, xy, state=None) -> (predicted_slip_m, valid)` for
world-frame foot-ball centres, the signature `foothold_sim.foothold_selection.FootholdSelector`
takes. `state` (a `foothold_sim.foothold_selection.SwingState`: trunk orientation and the four
ball centres) feeds the robot-state inputs of a model trained with `--inputs patch+state`
(foothold_learning.state_inputs, the candidate's ball centre FOOT_RADIUS_M above the terrain at
its centre pixel); a patch-only scorer ignores it, a state model without it raises.
Heights come from a `HeightSource` (one small interface: the contract's patches around points),
so an elevation-map topic can replace the terrain file.

Patches come from the one patch contract (`foothold_learning.contract.patches_for_points`:
the foot-centre patch turned into the heading, normalised relative to its centre pixel), the
function the dataset builder calls: a learned scorer sees exactly what it was trained on, and
a candidate whose patch leaves the map (the contract's `inside` false) is not valid. On a
sloped terrain the patch keeps the slope relative to its centre pixel (20 deg: +-3.6 cm across
the 20 cm patch), which the normaliser maps into the input range like any other height.

The `heuristic` scorer has no learning. It is the larger of two heights (m):
- the edge term: the height range (max - min) within `HEURISTIC_RADIUS_PX` of the foot centre
  after removing the least-squares plane of the whole patch (so a uniform slope scores 0 and
  a step edge under the ball scores its height);
- the pit term: how far the ball's support lies below the terrain around it on two opposite
  sides. The support is where the ball would rest if lowered onto the patch at its centre
  (highest point of the ball's footprint, each pixel raised by the sphere's profile), so a
  gap narrower than the ball is bridged. For each of `PIT_AXES` axes through the centre the
  rim is the lower of the two highest heights along the opposite rays out to the patch's
  border (10 px along the axes, 14 px along the diagonals); the pit depth is the highest rim
  minus the support, at least 0. The floor of a gap or trench wider than the ball scores its
  depth (the edge term reads 0 there); a foot next to a single step up, or on a slope, has
  one side low and scores 0.
Both are heights, not slips, but on the same scale: the thesis's heavy slips happen at edges
of a few centimetres.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from foothold_learning import contract
from foothold_learning.dataset.build_config import DatasetConfig
from foothold_learning.errors import ModelFileError
from foothold_learning.models.model_inputs import INPUTS_PATCH, INPUTS_STATE, model_inputs
from foothold_learning.state_inputs import FOOT_IDS, other_feet, state_features
from foothold_sim.foothold_selection import SwingState
from foothold_sim.robot_description import RobotParams

MODEL_NAMES = ('heuristic', 'svr', 'cnn')
# The oracle knows the true support from the terrain geometry: a candidate is safe when the
# ball's support disc, widened by this edge margin, lies on one surface
# (foothold_sim.support.supported); unsafe candidates score ORACLE_UNSAFE_M.
ORACLE_ARM = 'oracle'
ORACLE_EDGE_MARGIN_M = 0.02
ORACLE_UNSAFE_M = 1.0
HEURISTIC_RADIUS_PX = 3  # ball foot radius 2.5 cm (RobotParams.foot_radius_m) plus 0.5 cm
FOOT_RADIUS_M = RobotParams().foot_radius_m  # a candidate's ball centre above the ground
BALL_RADIUS_M = FOOT_RADIUS_M  # the pit term's ball
PIT_AXES = 16  # axes (32 rays) the pit term looks along, 11.25 deg apart


class HeightSource(Protocol):
    """Where heights come from: the terrain file today, an elevation map later."""

    def patches(self, xy: np.ndarray, heading_rad: float) -> contract.FootholdPatches:
        """The contract's patches (raw, normalised, inside) around world points."""


class TerrainHeightSource:
    """Heights from a loaded `foothold_sim.terrain.Terrain` (the gait's known map)."""

    def __init__(self, terrain: object, config: DatasetConfig | None = None) -> None:
        """Keep the terrain and the dataset's patch geometry."""
        self.terrain = terrain
        self.config = config or DatasetConfig()

    def patches(self, xy: np.ndarray, heading_rad: float) -> contract.FootholdPatches:
        """contract.patches_for_points on the terrain (one interpolation for all points)."""
        c = self.config
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        return contract.patches_for_points(
            self.terrain.heights_m,
            xy,
            heading_rad,
            float(self.terrain.resolution_m),
            c.heightmap_scale_m,
            c.patch_size_px,
            c.patch_pitch_m,
        )


def _plane_design(size_px: int) -> np.ndarray:
    """(S*S, 3) design matrix [1, row, col] of a least-squares plane over a patch."""
    rows, cols = np.mgrid[0:size_px, 0:size_px]
    return np.column_stack((np.ones(size_px * size_px), rows.ravel(), cols.ravel()))


def candidate_state(
    foot_id: str, state: SwingState, xy: np.ndarray, ground_z_m: np.ndarray
) -> np.ndarray:
    """(N, STATE_FEATURES) state vectors of candidates xy of one foot, ball centres on the
    ground (ground_z_m + FOOT_RADIUS_M), the other feet where they stand now."""
    index = FOOT_IDS.index(foot_id)
    n = len(xy)
    candidate = np.column_stack((xy, np.asarray(ground_z_m, dtype=np.float64) + FOOT_RADIUS_M))
    others = other_feet(np.full(1, index), np.asarray(state.feet_xyz, np.float64)[None])
    return state_features(
        np.full(n, index),
        np.asarray(state.body_quaternion_xyzw, dtype=np.float64),
        candidate,
        np.repeat(others, n, axis=0),
    )


@dataclass
class PatchScorer:
    """Score points with a patch model: `predict(contract patches) -> slip_m`, or with
    inputs 'patch+state' `predict(contract patches, state vectors) -> slip_m`."""

    name: str
    source: HeightSource
    predict: object  # Callable[[contract.FootholdPatches], np.ndarray] (see the class doc)
    inputs: str = INPUTS_PATCH

    @property
    def needs_state(self) -> bool:
        """True when the model reads the robot state (a request must carry it)."""
        return self.inputs == INPUTS_STATE

    def __call__(
        self,
        foot_id: str,
        heading_rad: float,
        xy: np.ndarray,
        state: SwingState | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Predicted slip (m, NaN where invalid) and validity for each point."""
        if self.needs_state and state is None:
            raise ModelFileError(
                f'the {self.name} model reads the robot state (--inputs {INPUTS_STATE}); '
                'give the trunk orientation and the four feet with the candidates'
            )
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        valid = np.isfinite(xy).all(axis=1) & np.isfinite(heading_rad)
        slip = np.full(len(xy), np.nan)
        if valid.any():
            patches = self.source.patches(xy[valid], float(heading_rad))
            scored = np.flatnonzero(valid)[patches.inside]
            valid[:] = False
            valid[scored] = True
            if scored.size:
                inside = contract.FootholdPatches(
                    patches.heightmap[patches.inside],
                    patches.heightmap_raw_m[patches.inside],
                    patches.inside[patches.inside],
                )
                if self.needs_state:
                    c = inside.heightmap_raw_m.shape[-1] // 2  # the contract's centre pixel
                    vectors = candidate_state(
                        foot_id, state, xy[scored], inside.heightmap_raw_m[:, c, c]
                    )
                    predicted = self.predict(inside, vectors)
                else:
                    predicted = self.predict(inside)
                slip[scored] = np.asarray(predicted, dtype=np.float64)
        valid &= np.isfinite(slip)
        return slip, valid


def _ball_footprint(size_px: int, pitch_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Flat indices of the patch pixels under the ball and the sphere's profile there (m):
    a pixel at distance d from the centre touches the lowered ball r - sqrt(r^2 - d^2) above
    its bottom."""
    c = size_px // 2
    rows, cols = np.mgrid[0:size_px, 0:size_px]
    dist_m = np.hypot(rows - c, cols - c).ravel() * pitch_m
    under = np.flatnonzero(dist_m <= BALL_RADIUS_M)
    lift = np.sqrt(BALL_RADIUS_M**2 - dist_m[under] ** 2) - BALL_RADIUS_M  # <= 0
    return under, lift


def _pit_rays(size_px: int) -> np.ndarray:
    """(2 * PIT_AXES, K) flat pixel indices along rays from the centre to the patch's border;
    ray k + PIT_AXES points opposite ray k. Short rays repeat their last pixel."""
    c = size_px // 2
    steps = np.arange(1.0, float(size_px), 0.5)
    rays = []
    for k in range(2 * PIT_AXES):
        angle = np.pi * k / PIT_AXES
        rows = np.rint(c + steps * np.sin(angle)).astype(int)
        cols = np.rint(c + steps * np.cos(angle)).astype(int)
        inside = (rows >= 0) & (rows < size_px) & (cols >= 0) & (cols < size_px)
        last = int(np.flatnonzero(inside)[-1])  # rays leave the square patch once, for good
        index = np.minimum(np.arange(len(steps)), last)
        rays.append(rows[index] * size_px + cols[index])
    return np.array(rays)


def pit_depth_m(raw_m: np.ndarray, pitch_m: float) -> np.ndarray:
    """(N,) pit term of the heuristic for raw patches (N, S, S) in metres (module docstring)."""
    flat = np.asarray(raw_m, dtype=np.float64).reshape(len(raw_m), -1)
    size = np.shape(raw_m)[-1]
    under, lift = _ball_footprint(size, pitch_m)
    support = (flat[:, under] + lift).max(axis=1)
    side = flat[:, _pit_rays(size)].max(axis=2)  # (N, 2 * PIT_AXES) highest point per ray
    rim = np.minimum(side[:, :PIT_AXES], side[:, PIT_AXES:]).max(axis=1)
    return np.maximum(rim - support, 0.0)


def heuristic_predictor(config: DatasetConfig) -> object:
    """Larger of the detrended height range within HEURISTIC_RADIUS_PX of the patch centre
    and the pit depth around the ball's support (m; module docstring)."""
    size, c = config.patch_size_px, config.centre_px
    pitch_m = config.patch_pitch_m
    design = _plane_design(size)
    fit = np.linalg.pinv(design)  # (3, S*S): plane coefficients of a flattened patch
    rows, cols = np.mgrid[0:size, 0:size]
    disc = ((rows - c) ** 2 + (cols - c) ** 2 <= HEURISTIC_RADIUS_PX**2).ravel()
    design_disc = design[disc]

    def predict(patches: contract.FootholdPatches) -> np.ndarray:
        raw = patches.heightmap_raw_m
        flat = raw.reshape(len(raw), -1).astype(np.float64)
        # einsum, not BLAS: a few hundred thousand products, and BLAS threads only contend
        coef = np.einsum('nk,jk->nj', flat, fit)
        residual = flat[:, disc] - np.einsum('nj,dj->nd', coef, design_disc)
        edge = residual.max(axis=1) - residual.min(axis=1)
        return np.maximum(edge, pit_depth_m(raw, pitch_m))

    return predict


def learned_predictor(
    models_dir: str | Path, model: str, config: DatasetConfig
) -> tuple[object, str]:
    """The offline scorer of a `foothold train` folder (svr on metres, cnn on normalised) and
    what it reads ('patch': predict(patches); 'patch+state': predict(patches, state))."""
    from foothold_learning.models.model_directory import load_models

    models = load_models(models_dir)
    if model == 'svr':
        if models.svr is None:
            raise ModelFileError(
                f'{models_dir} holds no svr model; train one with '
                '`foothold train --model svr` or choose model cnn'
            )
        from foothold_learning.models.svr import svr_rows

        if model_inputs(models.svr_meta) == INPUTS_STATE:
            return (
                lambda patches, state: models.svr.predict(svr_rows(patches.heightmap_raw_m, state))
            ), INPUTS_STATE
        return (lambda patches: models.svr.predict(patches.heightmap_raw_m)), INPUTS_PATCH
    from foothold_learning.models.cnn import predict_patches

    if models.cnn is None:
        raise ModelFileError(
            f'{models_dir} holds no cnn model; train one with '
            '`foothold train --model cnn` or choose model svr'
        )
    scale = float(models.cnn_meta['dataset'].get('heightmap_scale_m', config.heightmap_scale_m))
    if abs(scale - config.heightmap_scale_m) > 1e-12:
        raise ModelFileError(
            f'the cnn in {models_dir} learnt a {scale} m normaliser, the '
            f'scorer uses {config.heightmap_scale_m} m; pass a matching '
            'DatasetConfig'
        )
    if model_inputs(models.cnn_meta) == INPUTS_STATE:
        return (
            lambda patches, state: predict_patches(models.cnn, patches.heightmap, state=state)
        ), INPUTS_STATE
    return (lambda patches: predict_patches(models.cnn, patches.heightmap)), INPUTS_PATCH


@dataclass
class OracleScorer:
    """The upper bound of foothold choice: 0 on true support, ORACLE_UNSAFE_M elsewhere, so
    the selector's distance cost picks the nearest supported candidate (the nominal one
    when it is supported)."""

    terrain: object  # foothold_sim.terrain.Terrain
    radius_m: float = 0.025  # RobotParams.foot_radius_m
    edge_margin_m: float = ORACLE_EDGE_MARGIN_M
    name: str = 'oracle'

    def __call__(
        self, foot_id: str, heading_rad: float, xy: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """(0 or ORACLE_UNSAFE_M per point, valid: finite and inside the map)."""
        from foothold_sim.support import supported

        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        valid = np.isfinite(xy).all(axis=1)
        valid &= np.array(
            [bool(ok) and self.terrain.contains(x, y) for (x, y), ok in zip(xy, valid)]
        )
        slip = np.full(len(xy), np.nan)
        if valid.any():
            safe = supported(self.terrain, xy[valid], self.radius_m + self.edge_margin_m)
            slip[valid] = np.where(safe, 0.0, ORACLE_UNSAFE_M)
        return slip, valid


def make_scorer(
    model: str,
    source: HeightSource,
    models_dir: str | Path | None = None,
    config: DatasetConfig | None = None,
) -> PatchScorer:
    """A scorer by name: 'heuristic' (no models needed), 'svr' or 'cnn' (from models_dir)."""
    config = config or DatasetConfig()
    if model == 'heuristic':
        return PatchScorer('heuristic', source, heuristic_predictor(config))
    if model not in MODEL_NAMES:
        raise ModelFileError(f'unknown scorer model {model!r}; choose one of {MODEL_NAMES}')
    if not models_dir:
        raise ModelFileError(f'model {model} needs a models folder from `foothold train`')
    predict, inputs = learned_predictor(models_dir, model, config)
    return PatchScorer(model, source, predict, inputs)

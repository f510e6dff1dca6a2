"""The configs of `foothold evaluate` and its cross-validation, without torch, sklearn or
matplotlib: the one home of their defaults (the CLI reads them for its help; the commands
use them)."""

from __future__ import annotations

from dataclasses import dataclass, field

from foothold_learning.models.model_configs import CnnTrainConfig, SvrConfig
from foothold_learning.models.splits import SplitConfig

CURVE_FRACTIONS = (0.1, 0.2, 0.4, 0.7, 1.0)
CURVE_SEEDS = 3  # subsets and CNN seeds per point: the error bars
N_BOOTSTRAP = 10_000  # paired bootstrap resamples of the folds
CNN_VARIANTS_DEFAULT = ('thesis', 'modern')
# Variants of each pooled patch model, compared with it fold by fold: the robot-state inputs
# (--inputs patch+state), one model per foot, and (CNNs only) the auxiliary slip-direction
# output (thesis Outlook 5.1).
ARM_STATE, ARM_PER_FOOT, ARM_DIRECTION = 'state', 'per_foot', 'direction'
ARMS = (ARM_STATE, ARM_PER_FOOT, ARM_DIRECTION)
DIRECTION_ARM_WEIGHT = 0.5  # direction loss weight of the 'direction' arm (ours)


@dataclass(frozen=True)
class EvaluationConfig:
    """What `foothold evaluate` computes."""

    learning_curve: bool = True
    curve_fractions: tuple[float, ...] = CURVE_FRACTIONS
    curve_seeds: int = CURVE_SEEDS
    seed: int = 0


@dataclass(frozen=True)
class CrossValConfig:
    """What a leave-one-terrain-out run trains; split.holdout_terrain is set per fold."""

    split: SplitConfig = SplitConfig()
    svr: SvrConfig = SvrConfig()
    cnn_variants: tuple[str, ...] = CNN_VARIANTS_DEFAULT
    cnn_train: CnnTrainConfig = field(default_factory=CnnTrainConfig)
    n_bootstrap: int = N_BOOTSTRAP
    seed: int = 0  # of the bootstrap
    arms: tuple[str, ...] = ()  # of ARMS: variants trained beside every pooled patch model

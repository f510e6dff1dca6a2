"""The configs of the models and their training, without torch or sklearn: the one home of
their defaults (the CLI reads them for its help; cnn.py, cnn_training.py and svr.py use them)."""

from __future__ import annotations

from dataclasses import dataclass, field, fields

from foothold_learning.contract import PATCH_SIZE_PX

SVR_EPSILON = 1e-5  # thesis 4.2.2
SVR_C = 1.0  # thesis 4.2.2
SVR_KERNEL = 'rbf'  # thesis 4.2.2: RBF beat linear
# sklearn 0.17 (2016) default gamma 'auto' = 1/n_features = 0.2; on standardised features
# 'scale' = 1/(n_features * var) gives the same value.
SVR_GAMMA = 'scale'
GRID_FOLDS = 3
DEFAULT_GRID = {
    'svr__C': (0.1, 1.0, 10.0),
    'svr__epsilon': (1e-5, 1e-3, 1e-2),
    'svr__gamma': ('scale', 0.05, 1.0),
}


@dataclass(frozen=True)
class SvrConfig:
    """SVR hyper-parameters and the optional grid search."""

    epsilon: float = SVR_EPSILON  # metres of slip inside the loss-free tube
    C: float = SVR_C
    gamma: str | float = SVR_GAMMA  # RBF width on standardised features
    kernel: str = SVR_KERNEL
    cache_size_mb: float = 500.0
    grid_search: bool = False
    grid: dict = field(default_factory=lambda: dict(DEFAULT_GRID))
    grid_folds: int = GRID_FOLDS  # GroupKFold by run_id


@dataclass(frozen=True)
class CnnConfig:
    """Architecture parameters (defaults: thesis 4.3.1); saved in cnn.json."""

    input_px: int = PATCH_SIZE_PX
    conv1_filters: int = 12
    conv1_kernel_px: int = 10
    pool_kernel_px: int = 3
    pool_stride_px: int = 2
    dropout1: float = 0.3
    conv2_filters: int = 24
    conv2_kernel_px: int = 5
    dropout2: float = 0.2
    fc_sizes: tuple[int, ...] = (500, 250)
    padding: str = 'valid'  # 'valid', 'same' or 'replicate', see module docstring
    batch_norm: bool = False  # ours, optional: BatchNorm2d after each convolution

    @classmethod
    def from_dict(cls, values: dict) -> CnnConfig:
        """Rebuild from cnn.json (tuples come back as lists)."""
        known = {f.name for f in fields(cls)}
        kwargs = {
            k: (tuple(v) if isinstance(v, list) else v) for k, v in values.items() if k in known
        }
        return cls(**kwargs)


PADDINGS = ('valid', 'same', 'replicate')
CNN_VARIANTS = {
    'thesis': CnnConfig(),  # thesis 4.3.1 layers, no invented border
    'modern': CnnConfig(padding='replicate', batch_norm=True),  # ours: size-keeping + BN
}


def cnn_variant(name: str) -> CnnConfig:
    """The architecture of a named variant (see CNN_VARIANTS)."""
    if name not in CNN_VARIANTS:
        raise ValueError(f'CNN variant must be one of {sorted(CNN_VARIANTS)}, not {name!r}')
    return CNN_VARIANTS[name]


TORCH_THREADS = 2  # the machine budget: 2 cores
EPOCHS = 60  # the thesis does not say; Fig 4.8 shows the RMSE flat well before
BATCH_SIZE = 64
LEARNING_RATE = 1e-3  # Adam's default
PATIENCE_EPOCHS = 15  # stop when validation RMSE has not improved for this many epochs
# Weight of the auxiliary slip-direction loss against the standardised slip MSE (ours; the
# thesis Outlook 5.1 asks for the direction). 0: no direction output, the thesis net.
DIRECTION_WEIGHT = 0.0


@dataclass(frozen=True)
class CnnTrainConfig:
    """Optimisation settings; the RMSE history is in metres of slip."""

    epochs: int = EPOCHS
    batch_size: int = BATCH_SIZE
    learning_rate: float = LEARNING_RATE
    weight_decay: float = 0.0
    patience_epochs: int = PATIENCE_EPOCHS  # 0 disables early stopping
    seed: int = 0
    threads: int = TORCH_THREADS
    # > 0: the net also predicts the slip direction in the body frame (cos, sin), learnt on
    # heavy slips only (a millimetre slip has no direction worth the name)
    direction_weight: float = DIRECTION_WEIGHT

"""The thesis CNN (4.3.1) in PyTorch, its model files, and whole-map scoring with it.

Layers (thesis 4.3.1): 20x20 input; conv 12@10x10; max-pool 3x3/2; dropout 0.3; conv 24@5x5;
max-pool 3x3/2; dropout 0.2; FC 500; FC 250; output 1. The thesis gives no padding, and its
sizes do not fit without some. Two choices, set by CnnConfig.padding:

- 'valid' (default): no padding in the convolutions: 20 -> conv 11 -> pool 5 -> conv 1; the
  second pool then needs padding=1 on its 1x1 map, where it is the identity. No zeros are ever
  invented: zero-padding a normalised heightmap means "6 cm below the foot" and puts a fake
  cliff round every patch. It also makes the network exactly translation-equivariant, so a
  whole terrain is scored fully-convolutionally (maps.cnn_fully_conv.score_map) at ~150 kMAC
  per cell.
- 'same': zero 'same' padding as most image nets (even 10x10 kernel: explicit asymmetric
  ZeroPad2d((4, 5, 4, 5)), no padded-copy warning); 20 -> 20 -> 9 -> 9 -> 4, FC in 384.
  Score maps then go through batched patches (exact, ~10x slower).
- 'replicate': the 'same' sizes, but the border is padded with its edge heights instead of
  zeros, so no fake cliff is invented round the patch.

Variants (model_configs.CNN_VARIANTS, `--cnn-variant`): 'thesis' is the thesis layers with
'valid' padding; 'modern' is 'replicate' padding plus BatchNorm2d after each convolution
(ours, not thesis).

Robot state (`--inputs patch+state`, ours after thesis Outlook 5.1): a vector branch, a small
MLP (STATE_BRANCH_SIZES, ReLU) on the standardised state (model_inputs.StateScaler; its mean
and std are buffers, so forward() takes the raw state), concatenated with the flattened conv
features before the FC layers. A patch-only net has no branch and no state buffers.
Slip direction (CnnTrainConfig.direction_weight > 0, ours after Outlook 5.1): an auxiliary
linear output (cos, sin of the direction in the body frame) on the last hidden layer, trained
on heavy slips; the slip output is unchanged.

Activations: ReLU after both convolutions and both hidden FC layers (thesis 2.5: ReLU, the
common choice); linear output. The net predicts standardised slip; the training set's mean and
std are buffers, so forward() returns metres.
"""

from __future__ import annotations

import itertools
from dataclasses import asdict
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from foothold_learning.artifacts import (
    MAX_DETAIL_CHARS,
    atomic_path,
    model_files,
    read_json,
    unreadable_file,
    write_json,
)
from foothold_learning.errors import ModelFileError
from foothold_learning.models.model_configs import CNN_VARIANTS, PADDINGS, CnnConfig
from foothold_learning.models.model_inputs import (
    INPUTS_PATCH,
    INPUTS_STATE,
    StateScaler,
    state_sidecar,
)

CNN_FILE, CNN_META = 'cnn.pt', 'cnn.json'
STATE_BRANCH_SIZES = (32, 32)  # ours: 18 state values need no more than a small MLP
PATCH_BATCH = 4096  # patches per forward() in the batched (exact reference) path


def variant_name(config: CnnConfig) -> str | None:
    """The variant a config is, or None for a custom architecture."""
    return next((name for name, c in CNN_VARIANTS.items() if c == config), None)


def _same_pad(kernel: int, mode: str) -> nn.Module:
    """Asymmetric padding that keeps the size for an even or odd kernel (zeros or edges)."""
    before, after = (kernel - 1) // 2, kernel // 2
    pads = (before, after, before, after)
    return nn.ReplicationPad2d(pads) if mode == 'replicate' else nn.ZeroPad2d(pads)


class FootholdCnn(nn.Module):
    """Patch (B, 20, 20) normalised heightmap -> predicted slip (B,) in metres."""

    def __init__(
        self,
        config: CnnConfig = CnnConfig(),
        slip_mean_m: float = 0.0,
        slip_std_m: float = 1.0,
        state_features: int = 0,
        state_sizes: tuple[int, ...] = STATE_BRANCH_SIZES,
        direction_output: bool = False,
    ) -> None:
        super().__init__()
        if config.padding not in PADDINGS:
            raise ValueError(f'padding must be one of {PADDINGS}, not {config.padding!r}')
        same = config.padding != 'valid'
        self.config = config
        self.pad1 = _same_pad(config.conv1_kernel_px, config.padding) if same else nn.Identity()
        self.conv1 = nn.Conv2d(1, config.conv1_filters, config.conv1_kernel_px)
        self.bn1 = nn.BatchNorm2d(config.conv1_filters) if config.batch_norm else nn.Identity()
        self.pool1 = nn.MaxPool2d(config.pool_kernel_px, config.pool_stride_px)
        self.drop1 = nn.Dropout(config.dropout1)
        self.pad2 = _same_pad(config.conv2_kernel_px, config.padding) if same else nn.Identity()
        self.conv2 = nn.Conv2d(config.conv1_filters, config.conv2_filters, config.conv2_kernel_px)
        self.bn2 = nn.BatchNorm2d(config.conv2_filters) if config.batch_norm else nn.Identity()
        self.pool2 = nn.MaxPool2d(
            config.pool_kernel_px, config.pool_stride_px, padding=0 if same else 1
        )
        self.drop2 = nn.Dropout(config.dropout2)
        self.eval()  # probe the flattened size without touching BatchNorm statistics
        with torch.no_grad():
            n_flat = self._features(torch.zeros(1, 1, config.input_px, config.input_px))
        self.train()
        self.state_features = int(state_features)
        self.state_sizes = tuple(state_sizes) if self.state_features else ()
        n_state = 0
        if self.state_features:
            branch: list[nn.Module] = []
            for n_in, n_out in itertools.pairwise((self.state_features, *self.state_sizes)):
                branch += [nn.Linear(n_in, n_out), nn.ReLU()]
            self.state_branch = nn.Sequential(*branch)
            n_state = self.state_sizes[-1] if self.state_sizes else self.state_features
            self.register_buffer('state_mean', torch.zeros(self.state_features))
            self.register_buffer('state_std', torch.ones(self.state_features))
        sizes = (n_flat.shape[1] + n_state, *config.fc_sizes)
        layers: list[nn.Module] = []
        for n_in, n_out in itertools.pairwise(sizes):
            layers += [nn.Linear(n_in, n_out), nn.ReLU()]
        layers.append(nn.Linear(sizes[-1], 1))
        self.head = nn.Sequential(*layers)
        self.direction_output = bool(direction_output)
        if self.direction_output:  # (cos, sin) of the slip direction, from the last hidden layer
            self.direction_head = nn.Linear(sizes[-1], 2)
        self.register_buffer('slip_mean_m', torch.tensor(float(slip_mean_m)))
        self.register_buffer('slip_std_m', torch.tensor(float(slip_std_m)))

    def _features(self, x: torch.Tensor) -> torch.Tensor:
        """Convolutional part, flattened."""
        x = self.pool1(F.relu(self.bn1(self.conv1(self.pad1(x)))))
        x = self.pool2(F.relu(self.bn2(self.conv2(self.pad2(self.drop1(x))))))
        return torch.flatten(self.drop2(x), 1)

    def set_state_scaler(self, scaler: StateScaler) -> None:
        """Store the training state's mean and std (buffers, saved with the weights)."""
        self.state_mean.copy_(torch.as_tensor(scaler.mean, dtype=torch.float32))
        self.state_std.copy_(torch.as_tensor(scaler.std, dtype=torch.float32))

    def forward_standardised(
        self, x: torch.Tensor, state: torch.Tensor | None = None
    ) -> torch.Tensor:
        """Prediction in units of the training slip std around its mean (what MSE sees)."""
        return self.head(self._joint_features(x, state)).squeeze(1)

    def forward_with_direction(
        self, x: torch.Tensor, state: torch.Tensor | None = None
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Standardised slip (B,) and the direction output (B, 2) ~ (cos, sin)."""
        hidden = self.head[:-1](self._joint_features(x, state))
        return self.head[-1](hidden).squeeze(1), self.direction_head(hidden)

    def _joint_features(self, x: torch.Tensor, state: torch.Tensor | None) -> torch.Tensor:
        """Conv features, with the state branch's appended for a state net."""
        if x.dim() == 3:
            x = x.unsqueeze(1)
        features = self._features(x)
        if self.state_features:
            if state is None:
                raise ValueError('this cnn reads the robot state; pass state (B, 18)')
            scaled = torch.nan_to_num((state - self.state_mean) / self.state_std, nan=0.0)
            features = torch.cat((features, self.state_branch(scaled)), dim=1)
        return features

    def forward(self, x: torch.Tensor, state: torch.Tensor | None = None) -> torch.Tensor:
        """Predicted slip in metres."""
        return self.forward_standardised(x, state) * self.slip_std_m + self.slip_mean_m


def predict_patches(
    model: FootholdCnn,
    heightmaps: np.ndarray,
    batch: int = PATCH_BATCH,
    state: np.ndarray | None = None,
) -> np.ndarray:
    """Predict (N, 20, 20) normalised heightmaps in eval mode, in batches; returns metres.

    A net with a state branch needs `state` (N, 18), raw (it standardises it); a patch-only
    net ignores it.
    """
    model.eval()
    data = torch.from_numpy(np.ascontiguousarray(heightmaps, dtype=np.float32))
    if model.state_features and state is None:
        raise ModelFileError(
            'this cnn was trained with --inputs patch+state and needs the robot state of '
            'every foothold; give it the state, or use a model trained with --inputs patch'
        )
    vectors = None
    if model.state_features:
        vectors = torch.from_numpy(np.ascontiguousarray(state, dtype=np.float32))
    out = []
    with torch.no_grad():
        for start in range(0, data.shape[0], batch):
            if vectors is None:
                out.append(model(data[start : start + batch]).numpy())
            else:
                stop = start + batch
                out.append(model(data[start:stop], vectors[start:stop]).numpy())
    return np.concatenate(out) if out else np.zeros(0, dtype=np.float32)


def predict_direction(
    model: FootholdCnn,
    heightmaps: np.ndarray,
    batch: int = PATCH_BATCH,
    state: np.ndarray | None = None,
) -> np.ndarray:
    """Predicted slip direction (rad, body frame, 0 forward, +pi/2 left) of a net with the
    direction output."""
    if not model.direction_output:
        raise ModelFileError('this cnn has no slip-direction output; train it with one')
    model.eval()
    data = torch.from_numpy(np.ascontiguousarray(heightmaps, dtype=np.float32))
    vectors = None if state is None else torch.from_numpy(np.asarray(state, dtype=np.float32))
    out = []
    with torch.no_grad():
        for start in range(0, data.shape[0], batch):
            part = None if vectors is None else vectors[start : start + batch]
            direction = model.forward_with_direction(data[start : start + batch], part)[1]
            out.append(torch.atan2(direction[:, 1], direction[:, 0]).numpy())
    return np.concatenate(out) if out else np.zeros(0, dtype=np.float32)


def save_cnn(
    directory: str | Path, model: FootholdCnn, metadata: dict, overwrite: bool = False
) -> Path:
    """Write cnn.pt (state_dict only: weights + slip scaling buffers) and cnn.json."""
    directory = Path(directory)
    with atomic_path(directory / CNN_FILE, overwrite) as tmp:
        torch.save(model.state_dict(), tmp)
    sidecar = {
        **metadata,
        'model': 'cnn',
        'file': CNN_FILE,
        'architecture': asdict(model.config),
        'n_parameters': int(sum(p.numel() for p in model.parameters())),
        'input': 'heightmap (N, 20, 20) normalised 0.5*(h - h[10,10])/scale + 0.5',
    }
    if model.state_features:
        scaler = StateScaler(model.state_mean.double().numpy(), model.state_std.double().numpy())
        sidecar.update(state_sidecar(INPUTS_STATE, scaler))
        sidecar['state_branch'] = {
            'features': model.state_features,
            'hidden_sizes': list(model.state_sizes),
        }
        sidecar['input'] += '; state (N, 18) raw (state_inputs), standardised by the net'
    else:
        sidecar.update(state_sidecar(INPUTS_PATCH, None))
    if model.direction_output:
        sidecar['slip_direction_output'] = 'cos, sin of slip_direction_body_rad (heavy slips)'

    write_json(directory / CNN_META, sidecar, overwrite)
    return directory / CNN_FILE


def load_cnn(directory: str | Path) -> tuple[FootholdCnn, dict]:
    """Rebuild the net from cnn.json, load cnn.pt, return it in eval mode with the sidecar."""
    path, meta_path = model_files(directory, 'cnn', CNN_FILE, CNN_META)
    meta = read_json(meta_path)
    branch = meta.get('state_branch') or {}
    model = FootholdCnn(
        CnnConfig.from_dict(meta['architecture']),
        state_features=int(branch.get('features', 0)),
        state_sizes=tuple(branch.get('hidden_sizes', STATE_BRANCH_SIZES)),
        direction_output='slip_direction_output' in meta,
    )
    try:
        state = torch.load(path, map_location='cpu', weights_only=True)
    except Exception as err:  # noqa: BLE001 - unpickling a damaged file raises anything
        raise ModelFileError(unreadable_file(path, err)) from err
    try:
        model.load_state_dict(state)
    except (RuntimeError, KeyError, TypeError, AttributeError) as err:
        detail = ' '.join(str(err).split()) or type(err).__name__
        raise ModelFileError(
            f'{path} does not match the architecture in {meta_path} ({detail[:MAX_DETAIL_CHARS]}'
            '); train it again with `foothold train --model cnn`'
        ) from err
    return model.eval(), meta


def export_onnx(model: FootholdCnn, path: str | Path) -> str:
    """Export to ONNX if the optional onnx package is installed; returns what happened."""
    if model.state_features:
        return 'skipped: the ONNX export covers patch-only nets'
    try:
        import onnx  # noqa: F401 (only probing that the optional exporter dependency exists)
    except ImportError:
        return 'skipped: the onnx package is not installed'
    dummy = torch.zeros(1, 1, model.config.input_px, model.config.input_px)
    try:
        torch.onnx.export(
            model.eval(),
            (dummy,),
            str(path),
            input_names=['heightmap'],
            output_names=['slip_m'],
            dynamic_axes={'heightmap': {0: 'batch'}},
        )
    except Exception as err:  # noqa: BLE001 (optional extra: report, never fail training)
        return f'failed: {err}'
    return f'written: {Path(path).name}'

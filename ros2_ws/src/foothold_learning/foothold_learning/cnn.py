"""The thesis CNN (4.3.1) in PyTorch, its model files, and whole-map scoring with it.

Layers (thesis 4.3.1): 20x20 input; conv 12@10x10; max-pool 3x3/2; dropout 0.3; conv 24@5x5;
max-pool 3x3/2; dropout 0.2; FC 500; FC 250; output 1. The thesis gives no padding, and its
sizes do not fit without some. Two choices, set by CnnConfig.padding:

- 'valid' (default): no padding in the convolutions: 20 -> conv 11 -> pool 5 -> conv 1; the
  second pool then needs padding=1 on its 1x1 map, where it is the identity. No zeros are ever
  invented: zero-padding a normalised heightmap means "6 cm below the foot" and puts a fake
  cliff round every patch. It also makes the network exactly translation-equivariant, so a
  whole terrain is scored fully-convolutionally (score_map) at ~150 kMAC per cell.
- 'same': zero 'same' padding as most image nets (even 10x10 kernel: explicit asymmetric
  ZeroPad2d((4, 5, 4, 5)), no padded-copy warning); 20 -> 20 -> 9 -> 9 -> 4, FC in 384.
  Score maps then go through batched patches (exact, ~10x slower).

Activations: ReLU after both convolutions and both hidden FC layers (thesis 2.5: ReLU, the
common choice); linear output. The net predicts standardised slip; the training set's mean and
std are buffers, so forward() returns metres.
"""

from __future__ import annotations

import itertools
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from foothold_learning.artifacts import atomic_path, read_json, write_json
from foothold_learning.data import CENTER_PX, DEFAULT_HEIGHTMAP_SCALE_M, PATCH_SIZE_PX
from foothold_learning.errors import ModelFileError

CNN_FILE, CNN_META = 'cnn.pt', 'cnn.json'
MAP_ROWS_PER_CHUNK = 16  # output rows scored at once: ~16 x 2049 cells, ~60 MB of activations
PATCH_BATCH = 4096  # patches per forward() in the batched (exact reference) path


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
    padding: str = 'valid'  # 'valid' or 'same', see module docstring
    batch_norm: bool = False  # ours, optional: BatchNorm2d after each convolution

    @classmethod
    def from_dict(cls, values: dict) -> CnnConfig:
        """Rebuild from cnn.json (tuples come back as lists)."""
        known = {f.name for f in fields(cls)}
        kwargs = {k: (tuple(v) if isinstance(v, list) else v)
                  for k, v in values.items() if k in known}
        return cls(**kwargs)


def _same_pad(kernel: int) -> nn.ZeroPad2d:
    """Asymmetric zero padding that keeps the size for an even or odd kernel."""
    before, after = (kernel - 1) // 2, kernel // 2
    return nn.ZeroPad2d((before, after, before, after))


class FootholdCnn(nn.Module):
    """Patch (B, 20, 20) normalised heightmap -> predicted slip (B,) in metres."""

    def __init__(self, config: CnnConfig = CnnConfig(), slip_mean_m: float = 0.0,
                 slip_std_m: float = 1.0) -> None:
        super().__init__()
        if config.padding not in ('valid', 'same'):
            raise ValueError(f"padding must be 'valid' or 'same', not {config.padding!r}")
        same = config.padding == 'same'
        self.config = config
        self.pad1 = _same_pad(config.conv1_kernel_px) if same else nn.Identity()
        self.conv1 = nn.Conv2d(1, config.conv1_filters, config.conv1_kernel_px)
        self.bn1 = nn.BatchNorm2d(config.conv1_filters) if config.batch_norm else nn.Identity()
        self.pool1 = nn.MaxPool2d(config.pool_kernel_px, config.pool_stride_px)
        self.drop1 = nn.Dropout(config.dropout1)
        self.pad2 = _same_pad(config.conv2_kernel_px) if same else nn.Identity()
        self.conv2 = nn.Conv2d(config.conv1_filters, config.conv2_filters,
                               config.conv2_kernel_px)
        self.bn2 = nn.BatchNorm2d(config.conv2_filters) if config.batch_norm else nn.Identity()
        self.pool2 = nn.MaxPool2d(config.pool_kernel_px, config.pool_stride_px,
                                  padding=0 if same else 1)
        self.drop2 = nn.Dropout(config.dropout2)
        self.eval()  # probe the flattened size without touching BatchNorm statistics
        with torch.no_grad():
            n_flat = self._features(torch.zeros(1, 1, config.input_px, config.input_px))
        self.train()
        sizes = (n_flat.shape[1], *config.fc_sizes)
        layers: list[nn.Module] = []
        for n_in, n_out in itertools.pairwise(sizes):
            layers += [nn.Linear(n_in, n_out), nn.ReLU()]
        layers.append(nn.Linear(sizes[-1], 1))
        self.head = nn.Sequential(*layers)
        self.register_buffer('slip_mean_m', torch.tensor(float(slip_mean_m)))
        self.register_buffer('slip_std_m', torch.tensor(float(slip_std_m)))

    def _features(self, x: torch.Tensor) -> torch.Tensor:
        """Convolutional part, flattened."""
        x = self.pool1(F.relu(self.bn1(self.conv1(self.pad1(x)))))
        x = self.pool2(F.relu(self.bn2(self.conv2(self.pad2(self.drop1(x))))))
        return torch.flatten(self.drop2(x), 1)

    def forward_standardised(self, x: torch.Tensor) -> torch.Tensor:
        """Prediction in units of the training slip std around its mean (what MSE sees)."""
        if x.dim() == 3:
            x = x.unsqueeze(1)
        return self.head(self._features(x)).squeeze(1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Predicted slip in metres."""
        return self.forward_standardised(x) * self.slip_std_m + self.slip_mean_m


def predict_patches(model: FootholdCnn, heightmaps: np.ndarray,
                    batch: int = PATCH_BATCH) -> np.ndarray:
    """Predict (N, 20, 20) normalised heightmaps in eval mode, in batches; returns metres."""
    model.eval()
    data = torch.from_numpy(np.ascontiguousarray(heightmaps, dtype=np.float32))
    out = []
    with torch.no_grad():
        for start in range(0, data.shape[0], batch):
            out.append(model(data[start:start + batch]).numpy())
    return np.concatenate(out) if out else np.zeros(0, dtype=np.float32)


def _folded_conv(conv: nn.Conv2d, norm: nn.Module) -> tuple[torch.Tensor, torch.Tensor]:
    """Conv weights with an eval-mode BatchNorm folded in (identity norm: unchanged)."""
    weight, bias = conv.weight.detach(), conv.bias.detach()
    if isinstance(norm, nn.BatchNorm2d):
        factor = norm.weight.detach() / torch.sqrt(norm.running_var + norm.eps)
        weight = weight * factor[:, None, None, None]
        bias = (bias - norm.running_mean) * factor + norm.bias.detach()
    return weight, bias


def _valid_centres(heights: np.ndarray) -> np.ndarray:
    """Cells whose 20x20 patch (rows i-10..i+9) lies inside the map and is NaN-free."""
    from scipy import ndimage
    return ndimage.minimum_filter(np.isfinite(heights).astype(np.uint8), size=PATCH_SIZE_PX,
                                  mode='constant', cval=0).astype(bool)


def score_map(model: FootholdCnn, heights_m: np.ndarray,
              scale_m: float = DEFAULT_HEIGHTMAP_SCALE_M,
              rows_per_chunk: int = MAP_ROWS_PER_CHUNK, progress=None,
              force_batched: bool = False) -> np.ndarray:
    """Score the 20x20 patch centred at every cell of a map (metres, NaN where invalid).

    Each cell's patch is heights[i-10:i+10, j-10:j+10] normalised around heights[i, j] as
    the dataset is. 'valid' nets run fully-convolutionally; others (or force_batched) run
    patch batches through forward(). Both equal predict_patches() on the extracted patches.
    """
    model.eval()
    heights = np.asarray(heights_m, dtype=np.float64)
    valid = _valid_centres(heights)
    filled = np.where(np.isfinite(heights), heights, 0.0)
    before, after = CENTER_PX, PATCH_SIZE_PX - CENTER_PX - 1
    padded = torch.from_numpy(np.pad(filled, ((before, after), (before, after))))
    out = np.full(heights.shape, np.nan, dtype=np.float32)
    fully_conv = model.config.padding == 'valid' and not force_batched
    with torch.no_grad():
        for r0 in range(0, heights.shape[0], rows_per_chunk):
            r1 = min(r0 + rows_per_chunk, heights.shape[0])
            cells = np.flatnonzero(valid[r0:r1].ravel())
            if cells.size == 0:
                continue
            strip = padded[r0:r1 + PATCH_SIZE_PX - 1]
            if fully_conv:
                values = _strip_fully_conv(model, strip, cells, scale_m)
            else:
                values = _strip_batched(model, strip, cells, scale_m)
            out[r0:r1].reshape(-1)[cells] = values
            if progress is not None:
                progress.update(r1 - r0)
    return out


def _strip_patches(strip: torch.Tensor, cells: np.ndarray) -> torch.Tensor:
    """(n, 20, 20) raw patches of the chosen cells of one padded strip."""
    columns = F.unfold(strip[None, None], PATCH_SIZE_PX)[0]  # (400, cells in strip)
    return columns[:, torch.from_numpy(cells)].T.reshape(-1, PATCH_SIZE_PX, PATCH_SIZE_PX)


def _strip_batched(model: FootholdCnn, strip: torch.Tensor, cells: np.ndarray,
                   scale_m: float) -> np.ndarray:
    """Reference path: extract and normalise every patch, run forward() in batches."""
    patches = _strip_patches(strip, cells)
    centre = patches[:, CENTER_PX:CENTER_PX + 1, CENTER_PX:CENTER_PX + 1]
    normalised = (0.5 * (patches - centre) / scale_m + 0.5).float()
    return predict_patches(model, normalised.numpy())


def _strip_fully_conv(model: FootholdCnn, strip: torch.Tensor, cells: np.ndarray,
                      scale_m: float) -> np.ndarray:
    """Fully-convolutional path for 'valid' nets, exact up to float rounding.

    conv1 on a patch normalised around its centre h_c equals conv1 on the raw map (scaled by
    a = 0.5 / scale) minus a * h_c * sum(w) plus 0.5 * sum(w): a per-cell constant per filter.
    ReLU and max are monotone, so pool1(relu(.)) = relu(maxpool_stride1(conv(map)) - const):
    the map convolution and pooling are shared by all cells; the dilated gather (unfold,
    dilation = pool stride) then feeds conv2 and the FC layers as matrix products.
    """
    cfg = model.config
    gain = 0.5 / scale_m
    w1, b1 = _folded_conv(model.conv1, model.bn1)
    w2, b2 = _folded_conv(model.conv2, model.bn2)
    raw = (strip * gain).float()[None, None]
    conv = F.conv2d(raw, w1)  # (1, F1, h + 10, W + 10), top-left indexed
    pooled = F.max_pool2d(conv, cfg.pool_kernel_px, stride=1)
    gathered = F.unfold(pooled, cfg.conv2_kernel_px, dilation=cfg.pool_stride_px)[0]
    index = torch.from_numpy(cells)
    gathered = gathered[:, index].view(cfg.conv1_filters, cfg.conv2_kernel_px ** 2, -1)
    width = strip.shape[1] - PATCH_SIZE_PX + 1
    centre = strip[CENTER_PX:CENTER_PX + strip.shape[0] - PATCH_SIZE_PX + 1,
                   CENTER_PX:CENTER_PX + width].reshape(-1)[index].float() * gain
    weight_sum = w1.sum(dim=(1, 2, 3))
    offset = (0.5 - centre)[None, :] * weight_sum[:, None] + b1[:, None]
    hidden = F.relu(gathered + offset[:, None, :]).reshape(-1, cells.size)
    hidden = F.relu(w2.reshape(cfg.conv2_filters, -1) @ hidden + b2[:, None])
    values = model.head(hidden.T).squeeze(1)  # pool2 is the identity on 1x1, dropout off
    return (values * model.slip_std_m + model.slip_mean_m).numpy()


def save_cnn(directory: str | Path, model: FootholdCnn, metadata: dict,
             overwrite: bool = False) -> Path:
    """Write cnn.pt (state_dict only: weights + slip scaling buffers) and cnn.json."""
    directory = Path(directory)
    with atomic_path(directory / CNN_FILE, overwrite) as tmp:
        torch.save(model.state_dict(), tmp)
    sidecar = {**metadata, 'model': 'cnn', 'file': CNN_FILE,
               'architecture': asdict(model.config),
               'n_parameters': int(sum(p.numel() for p in model.parameters())),
               'input': 'heightmap (N, 20, 20) normalised 0.5*(h - h[10,10])/scale + 0.5'}
    write_json(directory / CNN_META, sidecar, overwrite)
    return directory / CNN_FILE


def load_cnn(directory: str | Path) -> tuple[FootholdCnn, dict]:
    """Rebuild the net from cnn.json, load cnn.pt, return it in eval mode with the sidecar."""
    directory = Path(directory)
    path, meta_path = directory / CNN_FILE, directory / CNN_META
    if not path.is_file() or not meta_path.is_file():
        raise ModelFileError(f'{directory} has no {CNN_FILE} + {CNN_META}; run '
                             '`foothold train DATASET --model cnn --out DIR` first')
    meta = read_json(meta_path)
    model = FootholdCnn(CnnConfig.from_dict(meta['architecture']))
    try:
        model.load_state_dict(torch.load(path, map_location='cpu', weights_only=True))
    except (RuntimeError, KeyError) as err:
        raise ModelFileError(f'{path} does not match the architecture in {meta_path}: '
                             f'{err}') from err
    return model.eval(), meta


def export_onnx(model: FootholdCnn, path: str | Path) -> str:
    """Export to ONNX if the optional onnx package is installed; returns what happened."""
    try:
        import onnx  # noqa: F401 (only probing that the optional exporter dependency exists)
    except ImportError:
        return 'skipped: the onnx package is not installed'
    dummy = torch.zeros(1, 1, model.config.input_px, model.config.input_px)
    try:
        torch.onnx.export(model.eval(), (dummy,), str(path), input_names=['heightmap'],
                          output_names=['slip_m'], dynamic_axes={'heightmap': {0: 'batch'}})
    except Exception as err:  # noqa: BLE001 (optional extra: report, never fail training)
        return f'failed: {err}'
    return f'written: {Path(path).name}'

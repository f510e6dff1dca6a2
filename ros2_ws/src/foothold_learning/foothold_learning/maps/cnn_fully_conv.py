"""Score the patch centred at every cell of a height map with the CNN, without a patch loop.

'valid' nets run fully-convolutionally (exact, see _strip_fully_conv); other variants run
batches of extracted patches through forward() (exact too, ~10x slower). Both give what
cnn.predict_patches gives on the patches one by one, up to float rounding.
"""

from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F
from scipy import ndimage
from torch import nn

from foothold_learning.contract import CENTRE_PX as CENTER_PX
from foothold_learning.contract import HEIGHTMAP_SCALE_M as DEFAULT_HEIGHTMAP_SCALE_M
from foothold_learning.contract import PATCH_SIZE_PX, normalise_patches
from foothold_learning.models.cnn import FootholdCnn, predict_patches

ROWS_PER_CHUNK = 8  # output rows per strip: 8 x 2049 cells, ~70 MB of activations
HALO_BEFORE, HALO_AFTER = CENTER_PX, PATCH_SIZE_PX - CENTER_PX - 1  # patch rows i-10..i+9


def valid_centres(heights: np.ndarray) -> np.ndarray:
    """Cells whose whole 20x20 patch lies inside the map and is NaN-free."""
    return ndimage.minimum_filter(
        np.isfinite(heights).astype(np.uint8), size=PATCH_SIZE_PX, mode='constant', cval=0
    ).astype(bool)


def folded_conv(conv: nn.Conv2d, norm: nn.Module) -> tuple[torch.Tensor, torch.Tensor]:
    """Conv weights with an eval-mode BatchNorm folded in (identity norm: unchanged)."""
    weight, bias = conv.weight.detach(), conv.bias.detach()
    if isinstance(norm, nn.BatchNorm2d):
        factor = norm.weight.detach() / torch.sqrt(norm.running_var + norm.eps)
        weight = weight * factor[:, None, None, None]
        bias = (bias - norm.running_mean) * factor + norm.bias.detach()
    return weight, bias


def score_map(
    model: FootholdCnn,
    heights_m: np.ndarray,
    scale_m: float = DEFAULT_HEIGHTMAP_SCALE_M,
    rows_per_chunk: int = ROWS_PER_CHUNK,
    progress=None,
    force_batched: bool = False,
) -> np.ndarray:
    """Predicted slip (metres, float32) of the patch heights[i-10:i+10, j-10:j+10] of every cell.

    Each patch is normalised around its own centre heights[i, j] as the dataset is. Cells
    whose patch leaves the map or touches a NaN get NaN. Strips of rows are cropped to the
    columns that hold valid cells, so the NaN corners of a rotated map cost nothing.
    """
    model.eval()
    heights = np.asarray(heights_m, dtype=np.float64)
    valid = valid_centres(heights)
    filled = np.where(np.isfinite(heights), heights, 0.0)
    padded = torch.from_numpy(np.pad(filled, ((HALO_BEFORE, HALO_AFTER),) * 2))
    out = np.full(heights.shape, np.nan, dtype=np.float32)
    fully_conv = model.config.padding == 'valid' and not force_batched
    with torch.no_grad():
        for r0 in range(0, heights.shape[0], rows_per_chunk):
            r1 = min(r0 + rows_per_chunk, heights.shape[0])
            columns = np.flatnonzero(valid[r0:r1].any(axis=0))
            if columns.size:
                c0, c1 = int(columns[0]), int(columns[-1]) + 1
                strip = padded[r0 : r1 + PATCH_SIZE_PX - 1, c0 : c1 + PATCH_SIZE_PX - 1]
                if fully_conv:
                    score = _strip_fully_conv(model, strip, scale_m)
                else:
                    score = _strip_batched(model, strip, scale_m)
                block = out[r0:r1, c0:c1]
                mask = valid[r0:r1, c0:c1]
                block[mask] = score.reshape(block.shape)[mask]
            if progress is not None:
                progress.update(r1 - r0)
    return out


def _strip_batched(model: FootholdCnn, strip: torch.Tensor, scale_m: float) -> np.ndarray:
    """Reference path: extract and normalise every patch of a strip, run forward()."""
    columns = F.unfold(strip[None, None], PATCH_SIZE_PX)[0]  # (400, cells)
    patches = columns.T.reshape(-1, PATCH_SIZE_PX, PATCH_SIZE_PX)
    return predict_patches(model, normalise_patches(patches.numpy(), scale_m))


def _strip_fully_conv(model: FootholdCnn, strip: torch.Tensor, scale_m: float) -> np.ndarray:
    """Fully-convolutional scores of all cells of a strip, for 'valid' nets.

    conv1 on a patch normalised around its centre h_c equals conv1 on the raw map (scaled by
    a = 0.5 / scale) plus (0.5 - a * h_c) * sum(w): a constant per cell and filter. ReLU and
    max are monotone, so pool1(relu(.)) = relu(maxpool_stride1(conv(map)) + const): the map
    convolution and pooling are shared by all cells; a dilated gather (unfold, dilation =
    pool stride) then feeds conv2 and the FC layers as matrix products over all cells.
    """
    cfg = model.config
    gain = 0.5 / scale_m
    w1, b1 = folded_conv(model.conv1, model.bn1)
    w2, b2 = folded_conv(model.conv2, model.bn2)
    rows, cols = strip.shape[0] - PATCH_SIZE_PX + 1, strip.shape[1] - PATCH_SIZE_PX + 1
    raw = (strip * gain).float()[None, None]
    pooled = F.max_pool2d(F.conv2d(raw, w1), cfg.pool_kernel_px, stride=1)
    hidden = F.unfold(pooled, cfg.conv2_kernel_px, dilation=cfg.pool_stride_px)[0]
    centre = raw[0, 0, CENTER_PX : CENTER_PX + rows, CENTER_PX : CENTER_PX + cols].reshape(-1)
    offset = (0.5 - centre)[None, :] * w1.sum(dim=(1, 2, 3))[:, None] + b1[:, None]
    hidden.view(cfg.conv1_filters, -1, rows * cols).add_(offset[:, None, :]).clamp_(min=0.0)
    hidden = torch.addmm(b2[:, None], w2.reshape(cfg.conv2_filters, -1), hidden).clamp_(min=0)
    for layer in model.head:  # pool2 is the identity on the 1x1 map; dropout is off
        if isinstance(layer, nn.Linear):
            hidden = torch.addmm(layer.bias[:, None], layer.weight, hidden)
        elif isinstance(layer, nn.ReLU):
            hidden.clamp_(min=0.0)
        else:
            hidden = layer(hidden)
    return (hidden[0] * model.slip_std_m + model.slip_mean_m).numpy()

"""Whole-map SVR prediction: the RBF expansion in cache-sized float32 blocks, one row range
per worker thread (target: a full-terrain SVR map in under 30 s).

Same decision function as sklearn, sum_i a_i exp(-g |x - s_i|^2) + b, evaluated as in
`svr.predict_from_features` (one matmul of augmented rows per block, exp in place, one
mat-vec). What differs:
- Parallelism: each of `threads` Python workers takes a contiguous share of the rows and runs
  single-threaded torch ops on it (torch releases the GIL). With torch's own intra-op threads
  every small block forks and joins its OpenMP team; on a shared 2-core machine that cost 15x
  the work itself (60k rows x 5876 support vectors: 9.1 s wall on 2 intra-op threads,
  0.6 s on one).
- float32 by default: exp on 8 lanes instead of 4. The map differs from sklearn's `predict` by
  a few 1e-5 m (summing thousands of terms in float32); `check_against_sklearn` measures it on
  a sample of cells, and `foothold scoremap` stores that figure. A heavy slip is 2 cm.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager

import numpy as np
import torch

MAP_DTYPE = torch.float32
# Kernel entries per block and worker, 512 KB in float32: fits in L2 next to the other worker.
BLOCK_ELEMENTS = 1 << 17
PROGRESS_ROWS = 1 << 16  # rows between progress-bar updates (a locked tqdm update costs ~us)
CHECK_SAMPLE_CELLS = 2000  # cells compared with sklearn's predict after every map
CHECK_SEED = 0
FLOAT32_ATOL_M = 1e-4  # what a float32 map may differ from sklearn (0.1 mm of slip)
FLOAT64_ATOL_M = 1e-9


def tolerance_m(dtype: torch.dtype) -> float:
    """How far from sklearn's predict a map of this dtype may be."""
    return FLOAT64_ATOL_M if dtype == torch.float64 else FLOAT32_ATOL_M


@contextmanager
def _intra_op_threads(n: int):
    """torch.set_num_threads(n) for the block, restored after."""
    before = torch.get_num_threads()
    torch.set_num_threads(n)
    try:
        yield
    finally:
        torch.set_num_threads(before)


def _augmented(pipeline, features: np.ndarray, dtype: torch.dtype):
    """Rows [x, |x|^2, 1], columns [2g s, -g, -g|s|^2], dual coefficients, intercept, and the
    indices of the finite rows; the exponent of x and s is their dot product."""
    scaled = pipeline.named_steps['scaler'].transform(np.asarray(features, dtype=np.float64))
    svr = pipeline.named_steps['svr']
    finite = np.flatnonzero(np.isfinite(scaled).all(axis=1))
    gamma = float(svr._gamma)
    support = np.asarray(svr.support_vectors_, dtype=np.float64)
    columns = np.concatenate(
        (
            2.0 * gamma * support,
            np.full((support.shape[0], 1), -gamma),
            -gamma * (support * support).sum(axis=1, keepdims=True),
        ),
        axis=1,
    ).T
    x = scaled[finite]
    rows = np.concatenate((x, (x * x).sum(axis=1, keepdims=True), np.ones((len(x), 1))), axis=1)
    return (
        torch.from_numpy(np.ascontiguousarray(rows)).to(dtype),
        torch.from_numpy(np.ascontiguousarray(columns)).to(dtype),
        torch.from_numpy(np.ascontiguousarray(svr.dual_coef_[0])).to(dtype),
        float(svr.intercept_[0]),
        finite,
    )


def _expand(rows: torch.Tensor, columns: torch.Tensor, dual: torch.Tensor, progress) -> np.ndarray:
    """sum_i dual_i exp(rows . columns_i) of a row range, block by block (one thread)."""
    per_block = max(1, BLOCK_ELEMENTS // columns.shape[1])
    kernel_buffer = torch.empty(per_block, columns.shape[1], dtype=rows.dtype)
    result = torch.empty(rows.shape[0], dtype=rows.dtype)
    reported = 0
    for start in range(0, rows.shape[0], per_block):
        stop = min(start + per_block, rows.shape[0])
        kernel = kernel_buffer[: stop - start]
        torch.mm(rows[start:stop], columns, out=kernel)
        kernel.exp_()  # exponent <= 0 up to rounding: no clamp pass needed
        torch.mv(kernel, dual, out=result[start:stop])
        if progress is not None and (stop - reported >= PROGRESS_ROWS or stop == rows.shape[0]):
            progress.update(stop - reported)
            reported = stop
    return result.double().numpy()


def predict_map(
    pipeline, features: np.ndarray, threads: int = 2, dtype: torch.dtype = MAP_DTYPE, progress=None
) -> np.ndarray:
    """Predicted slip (m) of (M, 5) features; NaN rows give NaN. RBF pipelines only (others
    go through sklearn's predict)."""
    svr = pipeline.named_steps['svr']
    if svr.kernel != 'rbf':
        scaled = pipeline.named_steps['scaler'].transform(np.asarray(features, dtype=np.float64))
        out = np.full(scaled.shape[0], np.nan)
        finite = np.isfinite(scaled).all(axis=1)
        out[finite] = svr.predict(scaled[finite])
        return out
    rows, columns, dual, intercept, finite = _augmented(pipeline, features, dtype)
    out = np.full(np.asarray(features).shape[0], np.nan)
    shares = [s for s in torch.chunk(rows, max(1, threads)) if s.shape[0]]
    bar = _LockedProgress(progress) if progress is not None and len(shares) > 1 else progress
    with _intra_op_threads(1), ThreadPoolExecutor(max_workers=max(1, len(shares))) as pool:
        parts = list(pool.map(lambda share: _expand(share, columns, dual, bar), shares))
    out[finite] = (np.concatenate(parts) if parts else np.empty(0)) + intercept
    return out


class _LockedProgress:
    """A progress bar several workers update."""

    def __init__(self, bar) -> None:
        import threading

        self._bar, self._lock = bar, threading.Lock()

    def update(self, n: int) -> None:
        with self._lock:
            self._bar.update(n)


def check_against_sklearn(
    pipeline,
    features: np.ndarray,
    predicted: np.ndarray,
    sample: int = CHECK_SAMPLE_CELLS,
    seed: int = CHECK_SEED,
) -> dict:
    """Max abs difference (m) between `predicted` and sklearn's own predict on a random
    sample of the finite rows, and the wall and CPU time sklearn takes per row."""
    import time

    finite = np.flatnonzero(np.isfinite(predicted))
    pick = np.random.default_rng(seed).choice(finite, min(sample, finite.size), replace=False)
    if pick.size == 0:
        return {
            'n_compared': 0,
            'max_abs_diff_m': None,
            'sklearn_s_per_row': None,
            'sklearn_cpu_s_per_row': None,
        }
    scaled = pipeline.named_steps['scaler'].transform(np.asarray(features)[pick])
    started, cpu_started = time.perf_counter(), time.process_time()
    expected = pipeline.named_steps['svr'].predict(scaled)
    seconds, cpu_seconds = time.perf_counter() - started, time.process_time() - cpu_started
    return {
        'n_compared': int(pick.size),
        'max_abs_diff_m': float(np.max(np.abs(predicted[pick] - expected))),
        'sklearn_s_per_row': seconds / pick.size,
        'sklearn_cpu_s_per_row': cpu_seconds / pick.size,
    }

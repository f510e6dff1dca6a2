"""Compare the content of two dataset files: groups, columns, values, layout and attributes.

Two builds of the same recordings must agree in everything but their build time; a change
to the builder's speed must not change what it writes (bench/dataset_build --compare).
"""

from __future__ import annotations

import json
import os

import h5py
import numpy as np

from foothold_learning.dataset.h5store import REPORTS

REPORT_ATTRIBUTE = 'last_report_json'
# Build report keys that differ between two builds of the same data by nature.
TIMING_KEYS = ('elapsed_s',)
MAX_LISTED = 20  # differences listed before the rest are counted only
SHOWN_CHARS = 80  # of an attribute value in a difference


def dataset_differences(
    a_path: str | os.PathLike[str],
    b_path: str | os.PathLike[str],
    ignore_report_keys: tuple[str, ...] = TIMING_KEYS,
) -> list[str]:
    """What differs between two dataset files (empty when their content is the same).

    Values compare exactly (NaN equal to NaN), with dtype, shape, chunking and filters.
    Build reports (the /build_reports rows and the root attribute) compare as JSON without
    `ignore_report_keys`.
    """
    found: list[str] = []
    with h5py.File(a_path, 'r') as a, h5py.File(b_path, 'r') as b:
        _compare_node(a, b, '/', ignore_report_keys, found)
    if len(found) > MAX_LISTED:
        found = [*found[:MAX_LISTED], f'... and {len(found) - MAX_LISTED} more']
    return found


def _compare_node(
    a: h5py.Group, b: h5py.Group, where: str, ignore: tuple[str, ...], found: list[str]
) -> None:
    _compare_attributes(a.attrs, b.attrs, where, ignore, found)
    if list(a) != list(b):
        found.append(f'{where}: members {list(a)} != {list(b)}')
    for name in a:
        if name not in b:
            continue
        path = f'{where.rstrip("/")}/{name}'
        x, y = a[name], b[name]
        if isinstance(x, h5py.Group) and isinstance(y, h5py.Group):
            _compare_node(x, y, path, ignore, found)
        elif isinstance(x, h5py.Dataset) and isinstance(y, h5py.Dataset):
            _compare_dataset(x, y, path, ignore, found)
        else:
            found.append(f'{path}: a {type(x).__name__} in one file, a {type(y).__name__}')


def _compare_dataset(
    x: h5py.Dataset, y: h5py.Dataset, path: str, ignore: tuple[str, ...], found: list[str]
) -> None:
    _compare_attributes(x.attrs, y.attrs, path, ignore, found)
    layout = ('dtype', 'shape', 'maxshape', 'chunks', 'compression', 'compression_opts')
    for name in (*layout, 'shuffle'):
        if getattr(x, name) != getattr(y, name):
            found.append(f'{path}: {name} {getattr(x, name)} != {getattr(y, name)}')
    if x.shape != y.shape:
        return
    if x.dtype.kind == 'O':
        u, v = list(x.asstr()[()]), list(y.asstr()[()])
        if path == f'/{REPORTS}':
            u, v = [_report(t, ignore) for t in u], [_report(t, ignore) for t in v]
        if u != v:
            first = next(i for i, (p, q) in enumerate(zip(u, v, strict=True)) if p != q)
            found.append(f'{path}: strings differ, first at row {first}')
        return
    u, v = x[()], y[()]
    same = np.array_equal(u, v, equal_nan=u.dtype.kind in 'fc')
    if not same:
        rows = np.flatnonzero(~_equal_rows(u, v)) if u.ndim else np.array([0])
        found.append(f'{path}: values differ in {rows.size} rows, first row {rows[0]}')


def _equal_rows(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Per first-axis row: all elements equal (NaN equal to NaN)."""
    equal = u == v
    if u.dtype.kind in 'fc':
        equal |= np.isnan(u) & np.isnan(v)
    return equal.reshape(u.shape[0], -1).all(axis=1)


def _compare_attributes(
    a: h5py.AttributeManager,
    b: h5py.AttributeManager,
    where: str,
    ignore: tuple[str, ...],
    found: list[str],
) -> None:
    if sorted(a) != sorted(b):
        found.append(f'{where}: attributes {sorted(a)} != {sorted(b)}')
    for name in sorted(set(a) & set(b)):
        u, v = a[name], b[name]
        if name == REPORT_ATTRIBUTE:
            u, v = _report(u, ignore), _report(v, ignore)
        if not np.array_equal(np.asarray(u), np.asarray(v)):
            found.append(f'{where}: attribute {name} {_short(u)} != {_short(v)}')


def _report(text: str | bytes, ignore: tuple[str, ...]) -> str:
    """A build report's JSON without the keys that differ by nature."""
    report = json.loads(text)
    return json.dumps({k: v for k, v in report.items() if k not in ignore}, sort_keys=True)


def _short(value: object) -> str:
    text = repr(value)
    return text if len(text) <= SHOWN_CHARS else text[:SHOWN_CHARS] + '...'

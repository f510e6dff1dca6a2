"""The terrain a run walked on, bound by the sha256 of its PNG (recording meta.terrain).

A recording names its terrain by id; ids repeat across campaigns. The binding lets the
dataset builder refuse a recording whose terrain on disk is another one under the same id.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

from foothold_recorder.errors import RequestRefused

HASH_BLOCK_BYTES = 1 << 20
BINDING_KEYS = ('png_sha256', 'width_px', 'height_px', 'resolution_m')


def file_sha256(path: Path) -> str:
    """Sha256 hex digest of a file's bytes (a terrain PNG's is the sidecar's png_sha256)."""
    digest = hashlib.sha256()
    with open(path, 'rb') as stream:
        for block in iter(lambda: stream.read(HASH_BLOCK_BYTES), b''):
            digest.update(block)
    return digest.hexdigest()


def terrain_binding(terrain_dir: str | Path, terrain_id: str) -> dict[str, Any]:
    """png_sha256 (and width_px, height_px, resolution_m) of `<terrain_dir>/<terrain_id>`.

    The hash is of the PNG bytes on disk; size and resolution come from the JSON sidecar and
    are left out when it cannot be read (the hash alone binds the terrain).
    """
    png = Path(terrain_dir) / f'{terrain_id}.png'
    try:
        binding: dict[str, Any] = {'png_sha256': file_sha256(png)}
    except OSError as err:
        raise RequestRefused(f'terrain {terrain_id!r}: cannot read {png} ({err})') from err
    try:
        meta = json.loads(png.with_suffix('.json').read_text())
        binding.update(
            width_px=int(meta['width_px']),
            height_px=int(meta['height_px']),
            resolution_m=float(meta['resolution_m']),
        )
    except (OSError, ValueError, KeyError, TypeError):
        pass  # no usable sidecar: the hash is the binding
    return binding


def binding_to_metadata(binding: dict[str, Any] | None) -> dict[str, str]:
    """The binding as MCAP metadata (string values), or nothing."""
    return {} if binding is None else {'terrain': json.dumps(binding, sort_keys=True)}


def binding_from_metadata(record: dict[str, str]) -> dict[str, Any] | None:
    """The binding stored by binding_to_metadata, or None for bags written before it."""
    text = record.get('terrain')
    return None if text is None else json.loads(text)

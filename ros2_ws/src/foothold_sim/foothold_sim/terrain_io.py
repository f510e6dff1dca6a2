"""Terrain files: 16-bit PNG + JSON sidecar + preview (format in docs/terrain_format.md).

Files appear under their final names only when complete (temporary name, fsync, hard link),
and the writer refuses to overwrite. The loader validates the pair and says what is wrong.
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import os
from pathlib import Path

import cv2
import numpy as np

from foothold_msgs_py.atomic_file import FinalNameTakenError, write_bytes
from foothold_sim.errors import TerrainConfigError, TerrainExistsError, TerrainFormatError
from foothold_sim.terrain import (
    HEIGHT_COUNTS_MAX,
    Terrain,
    TerrainConfig,
    decode_heights,
    encode_heights,
)
from foothold_sim.terrain_families import family_from_dict, family_to_dict

FORMAT_NAME = 'foothold_terrain'
FORMAT_VERSION = 1
HEIGHT_FORMULA = 'height_m = offset_m + scale_m_per_count * pixel_value'
X_FORMULA = 'x_m = (col - (width_px - 1) / 2) * resolution_m'
Y_FORMULA = 'y_m = (row - (height_px - 1) / 2) * resolution_m'
SLOPE_AXIS = 'rises along +x (uphill for heading 0)'
PREVIEW_MAX_PX = 512  # preview image is subsampled to at most this many pixels a side
PREVIEW_DPI = 80  # small preview files (~100 kB)
REQUIRED_KEYS = (
    'format',
    'format_version',
    'terrain_id',
    'width_px',
    'height_px',
    'resolution_m',
    'min_height_m',
    'max_height_m',
    'height_encoding',
    'png_file',
    'png_sha256',
)


def terrain_paths(out_dir: str | os.PathLike, terrain_id: str) -> tuple[Path, Path, Path]:
    """(png, json, preview) paths of terrain `terrain_id` in `out_dir`."""
    out = Path(out_dir)
    return out / f'{terrain_id}.png', out / f'{terrain_id}.json', out / f'{terrain_id}_preview.png'


def _write_new_file(path: Path, data: bytes) -> None:
    """Write bytes atomically under `path`; refuse an existing file, even in a race."""
    try:
        write_bytes(path, data)
    except FinalNameTakenError as err:
        raise TerrainExistsError(
            f'{path} already exists; the terrain writer never overwrites. Remove it or '
            'choose another output directory or terrain id.'
        ) from err


def _preview_png(terrain: Terrain) -> bytes:
    """Render a top view (origin='lower', metres) with a colour bar in centimetres."""
    import matplotlib

    matplotlib.use('Agg')
    from matplotlib.figure import Figure

    step = max(1, int(np.ceil(max(terrain.shape_px) / PREVIEW_MAX_PX)))
    heights_cm = terrain.heights_m[::step, ::step] * 100.0
    x_min, x_max, y_min, y_max = terrain.extent_m
    fig = Figure(figsize=(5.0, 4.2), dpi=PREVIEW_DPI)
    ax = fig.add_subplot()
    image = ax.imshow(
        heights_cm,
        origin='lower',
        cmap='terrain',
        interpolation='nearest',
        extent=(x_min, x_max, y_min, y_max),
    )
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    title = terrain.terrain_id
    if terrain.family is not None:
        title += f' ({terrain.family_label})'
    ax.set_title(title, fontsize=10)
    fig.colorbar(image, ax=ax, label='height [cm]')
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format='png')
    return buf.getvalue()


def terrain_metadata(terrain: Terrain, png_bytes: bytes, offset_m: float, scale: float) -> dict:
    """The JSON sidecar content of a terrain whose PNG bytes are `png_bytes`."""
    rows, cols = terrain.shape_px
    png_name, _, preview_name = (p.name for p in terrain_paths('.', terrain.terrain_id))
    return {
        'format': FORMAT_NAME,
        'format_version': FORMAT_VERSION,
        'terrain_id': terrain.terrain_id,
        'width_px': cols,
        'height_px': rows,
        'resolution_m': terrain.resolution_m,
        'min_height_m': float(terrain.heights_m.min()),
        'max_height_m': float(terrain.heights_m.max()),
        'height_encoding': {
            'png_dtype': 'uint16',
            'formula': HEIGHT_FORMULA,
            'offset_m': offset_m,
            'scale_m_per_count': scale,
        },
        'world_frame': {
            'x_formula': X_FORMULA,
            'y_formula': Y_FORMULA,
            'origin': 'terrain centre',
            'png_row_0': 'most negative y',
        },
        'seed': terrain.seed,
        'difficulty': {
            'slope_deg': terrain.slope_deg,
            'slope_axis': SLOPE_AXIS,
            'step_height_m': terrain.step_height_m,
        },
        'generator': None
        if terrain.config is None
        else {
            'name': 'foothold_sim.terrain.generate_terrain',
            'params': dataclasses.asdict(terrain.config),
        },
        # absent in sidecars written before the families: those read as thesis terrains
        'family': family_to_dict(terrain.family),
        'png_file': png_name,
        'png_sha256': hashlib.sha256(png_bytes).hexdigest(),
        'preview_file': preview_name,
    }


def save_terrain(terrain: Terrain, out_dir: str | os.PathLike) -> Path:
    """Write `<id>.png` (uint16), `<id>_preview.png`, then `<id>.json`; return the JSON path."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = terrain_paths(out, terrain.terrain_id)
    existing = [str(p) for p in paths if p.exists()]
    if existing:
        raise TerrainExistsError(
            f'refusing to overwrite {", ".join(existing)}; remove them or save elsewhere.'
        )
    counts, offset_m, scale = encode_heights(terrain.heights_m)
    ok, encoded = cv2.imencode('.png', counts)
    if not ok:
        raise TerrainFormatError(f'OpenCV could not encode terrain {terrain.terrain_id} as PNG')
    png_bytes = encoded.tobytes()
    meta = terrain_metadata(terrain, png_bytes, offset_m, scale)
    png_path, json_path, preview_path = paths
    _write_new_file(png_path, png_bytes)
    _write_new_file(preview_path, _preview_png(terrain))
    # The sidecar comes last: a terrain without its JSON is incomplete and refused by the loader.
    _write_new_file(json_path, (json.dumps(meta, indent=2) + '\n').encode())
    return json_path


def _sidecar_paths(path: Path) -> tuple[Path, Path]:
    """(png, json) paths for a user-given .png or .json path, or a clear refusal."""
    if path.suffix == '.json':
        return path.with_suffix('.png'), path
    if path.suffix == '.png':
        return path, path.with_suffix('.json')
    raise TerrainFormatError(
        f'{path}: a terrain is given by its .png or .json file, not by a "{path.suffix}" file'
    )


def _read_metadata(json_path: Path, png_path: Path) -> dict:
    """Parse and check the JSON sidecar; raise TerrainFormatError naming the problem."""
    if not json_path.is_file():
        hint = (
            ' (this looks like a preview image; pass <id>.png or <id>.json)'
            if png_path.stem.endswith('_preview')
            else ''
        )
        raise TerrainFormatError(
            f'terrain sidecar {json_path} is missing{hint}. A terrain is a pair <id>.png + '
            '<id>.json as written by save_terrain or `foothold terrain generate`.'
        )
    try:
        meta = json.loads(json_path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise TerrainFormatError(
            f'terrain sidecar {json_path} is not valid JSON ({err}); regenerate the terrain or '
            'restore the file.'
        ) from err
    if not isinstance(meta, dict):
        raise TerrainFormatError(f'terrain sidecar {json_path} must hold a JSON object')
    if meta.get('format') != FORMAT_NAME:
        raise TerrainFormatError(
            f'{json_path}: format is {meta.get("format")!r}, expected {FORMAT_NAME!r}; this '
            'file was not written by foothold_sim.terrain.save_terrain.'
        )
    version = meta.get('format_version')
    if not isinstance(version, int) or isinstance(version, bool):
        raise TerrainFormatError(
            f'{json_path}: format_version is {version!r}, not an integer: the sidecar was '
            'edited or not written by save_terrain; regenerate the terrain.'
        )
    if meta.get('format_version') != FORMAT_VERSION:
        raise TerrainFormatError(
            f'{json_path}: format_version {meta.get("format_version")!r} is not supported '
            f'(this loader reads version {FORMAT_VERSION}); use a matching foothold_sim.'
        )
    missing = [key for key in REQUIRED_KEYS if key not in meta]
    if missing:
        raise TerrainFormatError(f'{json_path}: missing keys {missing}; regenerate the terrain.')
    return meta


def _read_counts(png_path: Path, meta: dict, json_path: Path) -> np.ndarray:
    """Read the PNG, check checksum, dtype and shape against the sidecar."""
    if not png_path.is_file():
        raise TerrainFormatError(f'terrain image {png_path} (named by {json_path}) is missing')
    png_bytes = png_path.read_bytes()
    digest = hashlib.sha256(png_bytes).hexdigest()
    if digest != meta['png_sha256']:
        raise TerrainFormatError(
            f'{png_path}: sha256 {digest[:12]}... does not match {meta["png_sha256"][:12]}... '
            f'recorded in {json_path.name}; the image was changed or corrupted. Regenerate it.'
        )
    counts = cv2.imdecode(np.frombuffer(png_bytes, np.uint8), cv2.IMREAD_UNCHANGED)
    if counts is None:
        raise TerrainFormatError(
            f'{png_path}: cannot be decoded as a PNG image (truncated or corrupt); regenerate '
            'the terrain or restore the file'
        )
    if counts.ndim != 2 or counts.dtype != np.uint16:
        raise TerrainFormatError(
            f'{png_path}: expected a single-channel 16-bit PNG, got '
            f'{counts.dtype} {counts.shape}; regenerate the terrain'
        )
    expected = (meta['height_px'], meta['width_px'])
    if counts.shape != expected:
        raise TerrainFormatError(
            f'{png_path}: image is {counts.shape[0]} x {counts.shape[1]} px (rows x cols) but '
            f'{json_path.name} says {expected[0]} x {expected[1]}; the pair does not belong '
            'together. Regenerate the terrain.'
        )
    return counts


def load_terrain(path: str | os.PathLike) -> Terrain:
    """Load a terrain from its .png or .json path, validating both files."""
    png_path, json_path = _sidecar_paths(Path(path))
    meta = _read_metadata(json_path, png_path)
    png_path = json_path.parent / meta['png_file']
    counts = _read_counts(png_path, meta, json_path)
    encoding = meta['height_encoding']
    try:
        heights = decode_heights(
            counts, float(encoding['offset_m']), float(encoding['scale_m_per_count'])
        )
        config = None
        if meta.get('generator'):
            known = {f.name for f in dataclasses.fields(TerrainConfig)}
            params = meta['generator']['params']
            config = TerrainConfig(**{k: v for k, v in params.items() if k in known})
        family = family_from_dict(meta.get('family'))
    except (KeyError, TypeError, ValueError, AttributeError, TerrainConfigError) as err:
        raise TerrainFormatError(
            f'{json_path}: bad height_encoding, generator params or family ({err}); '
            'regenerate the terrain'
        ) from err
    span = float(meta['max_height_m']) - float(meta['min_height_m'])
    tolerance = span / HEIGHT_COUNTS_MAX + 1e-6
    if (
        abs(float(heights.min()) - meta['min_height_m']) > tolerance
        or abs(float(heights.max()) - meta['max_height_m']) > tolerance
    ):
        raise TerrainFormatError(
            f'{json_path}: decoded heights [{heights.min():.6f}, {heights.max():.6f}] m do not '
            f'match min/max_height_m [{meta["min_height_m"]}, {meta["max_height_m"]}] m'
        )
    return Terrain(
        terrain_id=meta['terrain_id'],
        heights_m=heights,
        resolution_m=float(meta['resolution_m']),
        seed=meta.get('seed'),
        config=config,
        family=family,
    )

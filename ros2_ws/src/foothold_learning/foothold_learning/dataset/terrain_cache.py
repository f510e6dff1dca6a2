"""Terrain lookup by id in one folder, with a small cache of decoded terrains."""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable
from pathlib import Path

from foothold_learning.dataset.inputs import file_sha256
from foothold_learning.errors import DatasetError

# A loader takes a terrain's .json (or .png) path and returns an object with terrain_id,
# heights_m [row, col], resolution_m, extent_m and world_to_pixel(x, y) (foothold_sim.terrain).
TerrainLoader = Callable[[Path], object]


def default_terrain_loader() -> TerrainLoader:
    """foothold_sim.terrain.load_terrain, imported on first use."""
    from foothold_sim.terrain import load_terrain

    return load_terrain


class TerrainCache:
    """Loads `<terrain_id>.json/.png` from one folder on first use; keeps the last few."""

    def __init__(self, terrains_dir: Path, loader: TerrainLoader, size: int) -> None:
        self._dir = terrains_dir
        self.directory = terrains_dir
        self._loader = loader
        self._size = size
        self._cache: OrderedDict[str, object] = OrderedDict()
        self._failed: dict[str, str] = {}
        self._png_sha256: dict[str, str | None] = {}

    def png_sha256(self, terrain_id: str) -> str | None:
        """Sha256 of `<terrain_id>.png` on disk (None if there is none), computed once."""
        if terrain_id not in self._png_sha256:
            png = self._dir / f'{terrain_id}.png'
            self._png_sha256[terrain_id] = file_sha256(png) if png.is_file() else None
        return self._png_sha256[terrain_id]

    def get(self, terrain_id: str) -> object:
        """The terrain, or DatasetError saying why it cannot be used."""
        if terrain_id in self._cache:
            self._cache.move_to_end(terrain_id)
            return self._cache[terrain_id]
        if terrain_id in self._failed:
            raise DatasetError(self._failed[terrain_id])
        try:
            terrain = self._load(terrain_id)
        except DatasetError as err:
            self._failed[terrain_id] = str(err)
            raise
        self._cache[terrain_id] = terrain
        if len(self._cache) > self._size:
            self._cache.popitem(last=False)
        return terrain

    def _load(self, terrain_id: str) -> object:
        if not terrain_id or Path(terrain_id).name != terrain_id:
            raise DatasetError(f'terrain_id {terrain_id!r} is not a plain file stem')
        for suffix in ('.json', '.png'):
            path = self._dir / f'{terrain_id}{suffix}'
            if path.is_file():
                break
        else:
            raise DatasetError(
                f'terrain {terrain_id!r} not found in {self._dir} (expected '
                f'{terrain_id}.png + {terrain_id}.json); pass --terrains'
            )
        try:
            return self._loader(path)
        except Exception as err:  # a loader's own error class; the message says what is wrong
            raise DatasetError(f'terrain {terrain_id!r} cannot be loaded: {err}') from err


def check_terrain_binding(recording: object, cache: TerrainCache) -> str | None:
    """Refuse a recording whose terrain on disk is not the one it walked on.

    Recordings of format 2 carry meta.terrain.png_sha256; a different PNG under the same id
    raises DatasetError naming both hashes. Returns a warning (accepted unchecked) for a
    recording without a hash, else None.
    """
    meta = recording.meta
    bound = (meta.terrain or {}).get('png_sha256')
    if bound is None:
        return (
            f'recording has no terrain hash (recorded before format 2 or without a '
            f'terrain folder): terrain {meta.terrain_id!r} accepted unchecked'
        )
    on_disk = cache.png_sha256(meta.terrain_id)
    if on_disk != bound:
        raise DatasetError(
            f'terrain {meta.terrain_id!r} on disk is not the one the run walked on: the '
            f'recording has png_sha256 {bound}, {cache.directory / (meta.terrain_id + ".png")} '
            f'has {on_disk}; pass the --terrains folder the campaign used'
        )
    return None

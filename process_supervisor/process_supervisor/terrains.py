"""Find and check the terrain files before a campaign starts; make a default set if none."""

from __future__ import annotations

import json
from pathlib import Path

from process_supervisor.errors import InputError
from process_supervisor.terrain_choice import TerrainFile

PNG_SIGNATURE = b'\x89PNG\r\n\x1a\n'
DEFAULT_TERRAIN_COUNT = 4
DEFAULT_TERRAIN_PREFIX = 'default_'
# Default ids carry this many hex digits of the campaign id: two campaigns' default_00 are
# different terrains and must not share an id in one dataset.
CAMPAIGN_ID_DIGITS = 12  # 48 bits of a uuid4: 1,000 campaigns collide with p ~ 2e-9
# foothold_sim.terrain_io writes <id>_preview.png next to every terrain; it is not a terrain.
PREVIEW_SUFFIX = '_preview'


def find_terrains(terrain_dir: Path) -> list[TerrainFile]:
    """Every `<id>.png` with its `<id>.json` sidecar in terrain_dir; InputError if none."""
    if not terrain_dir.exists():
        raise InputError(
            f'terrains folder {terrain_dir} does not exist: pass --terrains DIR with'
            ' <id>.png + <id>.json files, or leave it out to generate a default set'
        )
    if not terrain_dir.is_dir():
        raise InputError(f'--terrains {terrain_dir} is not a folder')
    terrains = [
        TerrainFile(terrain_id=png.stem, png=png, sidecar=png.with_suffix('.json'))
        for png in sorted(terrain_dir.glob('*.png'))
        if not _is_preview(png)
    ]
    if not terrains:
        raise InputError(
            f'no terrains in {terrain_dir}: a terrain is <id>.png plus its <id>.json'
            ' sidecar (generate some with foothold_sim.terrain)'
        )
    return terrains


def _is_preview(png: Path) -> bool:
    """True for `<id>_preview.png` beside an existing terrain `<id>`."""
    if not png.stem.endswith(PREVIEW_SUFFIX):
        return False
    base = png.stem.removesuffix(PREVIEW_SUFFIX)
    return (png.parent / f'{base}.json').is_file() and not png.with_suffix('.json').exists()


def validate_terrain(terrain: TerrainFile) -> None:
    """Refuse a terrain whose files are missing or corrupt, naming the file."""
    if not terrain.sidecar.is_file():
        raise InputError(
            f'terrain {terrain.terrain_id}: sidecar {terrain.sidecar} is missing;'
            ' every <id>.png needs its <id>.json'
        )
    try:
        sidecar = json.loads(terrain.sidecar.read_text(encoding='utf-8'))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise InputError(
            f'terrain {terrain.terrain_id}: sidecar {terrain.sidecar} is not valid'
            f' JSON ({err}); regenerate the terrain'
        ) from err
    if not isinstance(sidecar, dict):
        raise InputError(
            f'terrain {terrain.terrain_id}: sidecar {terrain.sidecar} is not a JSON'
            ' object; regenerate the terrain'
        )
    with open(terrain.png, 'rb') as png:
        if png.read(len(PNG_SIGNATURE)) != PNG_SIGNATURE:
            raise InputError(
                f'terrain {terrain.terrain_id}: {terrain.png} is not a PNG file;'
                ' regenerate the terrain'
            )
    _load_with_foothold_sim(terrain)


def _terrain_library():
    """foothold_sim.terrain if it is importable, else None (checked lazily, at use)."""
    try:
        from foothold_sim import terrain as terrain_library
    except ModuleNotFoundError as err:
        if err.name in ('foothold_sim', 'foothold_sim.terrain'):
            return None
        raise
    return terrain_library


def _load_with_foothold_sim(terrain: TerrainFile) -> None:
    """Load the terrain with the loader every package uses, when it is available."""
    library = _terrain_library()
    if library is None:
        return
    try:
        library.load_terrain(terrain.png)
    except Exception as err:  # any failure of the loader means a bad terrain
        raise InputError(
            f'terrain {terrain.terrain_id}: foothold_sim.terrain.load_terrain'
            f' refused {terrain.png}: {err}; regenerate the terrain'
        ) from err


def check_supervisor_rules(terrain: TerrainFile, rim_diameter_m: float | None = None) -> None:
    """Refuse a terrain the robot supervisor would refuse at start (size, rim, margins).

    Uses the supervisor's own check with its defaults (9.9 m rim, 0.2 m edge margin, or the
    rim the graph passes it), so a terrain too small fails here, before any graph starts, and
    not in a worker log.
    """
    try:
        from foothold_supervisor.deviation import DeviationThresholds
        from foothold_supervisor.errors import SupervisorError
        from foothold_supervisor.placement import RIM_DIAMETER_M
        from foothold_supervisor.terrain_info import check_rim_fits, read_terrain_info
    except ModuleNotFoundError as err:
        if err.name is not None and err.name.startswith('foothold_supervisor'):
            return  # checked by the supervisor itself at start
        raise
    try:
        info = read_terrain_info(terrain.png)
        rim = RIM_DIAMETER_M if rim_diameter_m is None else rim_diameter_m
        check_rim_fits(info, rim, DeviationThresholds().edge_margin_m)
    except SupervisorError as err:
        raise InputError(f'terrain {terrain.terrain_id} ({terrain.png}): {err}') from err


def check_recorder_rules(terrain: TerrainFile) -> None:
    """Refuse a terrain id the recorder would refuse in every start_recording (the id becomes
    part of each run's file name): the campaign would run and record nothing."""
    from foothold_msgs_py.input_checks import identifier_problem

    problem = identifier_problem('terrain_id', terrain.terrain_id)
    if problem is not None:
        raise InputError(
            f'terrain {terrain.terrain_id!r} ({terrain.png}): {problem}; the recorder would '
            'refuse every run: rename the terrain (or generate it with `foothold terrain '
            'generate --prefix`)'
        )


def default_terrain_id(index: int, campaign_id: str | None) -> str:
    """default_<12 hex digits of the campaign id>_<index>; default_<index> without an id."""
    if not campaign_id:
        return f'{DEFAULT_TERRAIN_PREFIX}{index:02d}'
    return f'{DEFAULT_TERRAIN_PREFIX}{campaign_id[:CAMPAIGN_ID_DIGITS]}_{index:02d}'


def load_terrain_set(terrain_dir: Path) -> list[TerrainFile]:
    """Find and validate every terrain of a folder."""
    terrains = find_terrains(terrain_dir)
    for terrain in terrains:
        validate_terrain(terrain)
    return terrains


def generate_default_terrains(
    out_dir: Path,
    *,
    seed: int,
    count: int = DEFAULT_TERRAIN_COUNT,
    size_px: int | None = None,
    campaign_id: str | None = None,
) -> Path:
    """Write a small default set of thesis-size terrains with foothold_sim; keep existing ones."""
    library = _terrain_library()
    if library is None:
        raise InputError(
            'no --terrains given and foothold_sim.terrain is not importable to'
            ' generate a default set: pass --terrains DIR or build the workspace'
        )
    out_dir.mkdir(parents=True, exist_ok=True)
    for index in range(count):
        name = default_terrain_id(index, campaign_id)
        legacy = default_terrain_id(index, None)  # campaigns started before ids had one
        if (out_dir / f'{name}.json').exists() or (out_dir / f'{legacy}.json').exists():
            continue  # resumed campaign: keep the set it started with
        config = (
            library.TerrainConfig() if size_px is None else library.TerrainConfig(size_px=size_px)
        )
        terrain = library.generate_terrain(config, seed=seed + index, terrain_id=name)
        library.save_terrain(terrain, out_dir)
    return out_dir

"""Draw docs/media/terrain_families.png: every terrain family at every ladder level.

One row per family (stones, gaps, stairs), one column per level 1..6: a 3 x 3 m top view of
the terrain centre with the walk-eval start rim (1.5 m radius) and its start side (-x), and
below each row a radial height profile along +x. Run from the repository root:

    python docs/terrain_families_figure.py [--out docs/media/terrain_families.png] [--seed 7]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / 'ros2_ws' / 'src' / 'foothold_sim'))

import matplotlib  # noqa: E402

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from foothold_sim.terrain import TerrainConfig, generate_terrain  # noqa: E402
from foothold_sim.terrain_families import LADDERS, POSSIBLE_LEVELS, make_family  # noqa: E402

SIZE_PX = 401  # 4 m: the walk-eval benchmark's terrains are this size or larger
VIEW_HALF_M = 1.6
RIM_RADIUS_M = 1.5


def main() -> int:
    """Generate the terrains in memory and write the figure."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--out', type=Path, default=REPO / 'docs/media/terrain_families.png')
    parser.add_argument('--seed', type=int, default=7)
    args = parser.parse_args()
    families = list(LADDERS)
    levels = len(next(iter(LADDERS.values()))[1])
    fig, axes = plt.subplots(
        2 * len(families),
        levels,
        figsize=(2.3 * levels, 4.0 * len(families)),
        gridspec_kw={'height_ratios': [3, 1] * len(families)},
    )
    config = TerrainConfig(size_px=SIZE_PX)
    for f_index, name in enumerate(families):
        for level in range(1, levels + 1):
            terrain = generate_terrain(config, args.seed, family=make_family(name, level))
            _top_view(axes[2 * f_index, level - 1], terrain, level in POSSIBLE_LEVELS[name])
            _profile(axes[2 * f_index + 1, level - 1], terrain)
    fig.suptitle(
        'Terrain families by ladder level (top: 3.2 m top view, circle: walk-eval start rim; '
        'bottom: height along +x from the centre, near y = 0). Grey titles: rungs meant to '
        'fail often.',
        fontsize=9,
    )
    fig.tight_layout(rect=(0, 0, 1, 0.98))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=80)
    print(f'wrote {args.out}')
    return 0


def _top_view(ax, terrain, possible: bool) -> None:
    """Heights (cm) of the central window, the start rim and the start side."""
    x_min, x_max, y_min, y_max = terrain.extent_m
    image = ax.imshow(
        terrain.heights_m * 100.0,
        origin='lower',
        cmap='terrain',
        interpolation='nearest',
        extent=(x_min, x_max, y_min, y_max),
    )
    angle = np.linspace(0.0, 2.0 * np.pi, 200)
    ax.plot(RIM_RADIUS_M * np.cos(angle), RIM_RADIUS_M * np.sin(angle), 'w-', lw=0.6)
    ax.annotate('', (-0.9, 0.0), (-RIM_RADIUS_M, 0.0), arrowprops={'arrowstyle': '->'})
    ax.set_xlim(-VIEW_HALF_M, VIEW_HALF_M)
    ax.set_ylim(-VIEW_HALF_M, VIEW_HALF_M)
    ax.set_title(terrain.family_label, fontsize=8, color='black' if possible else 'grey')
    ax.tick_params(labelsize=6)
    ax.figure.colorbar(image, ax=ax, fraction=0.046, pad=0.02).ax.tick_params(labelsize=6)


def _profile(ax, terrain) -> None:
    """Height (cm) along +x from the centre to the rim, on the line near y = 0 that holds the
    most solid ground (on stones, y = 0 can run along a gap between two rows)."""
    x = np.linspace(0.0, RIM_RADIUS_M, 600)
    offsets = np.arange(-0.15, 0.16, 0.01)
    lines = [np.asarray(terrain.height_at(x, np.full_like(x, y))) for y in offsets]
    best = max(lines, key=lambda h: float(h.mean()))
    ax.plot(x, best * 100.0, lw=0.8)
    ax.set_xlabel('x [m]', fontsize=6)
    ax.set_ylabel('h [cm]', fontsize=6)
    ax.tick_params(labelsize=6)


if __name__ == '__main__':
    sys.exit(main())

"""How the heuristic scorer reads gap floors, with and without its pit term.

For each family and level: the share of gap-floor pixels (height 0) that score over 6 cm with
the full heuristic and with the edge term alone; and on a thesis terrain how much the pit
term changes the scores. Prints a Markdown table. Run from the repository root:

    python bench/heuristic_pits/run.py [--seed 8]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
for package in ('foothold_sim', 'foothold_learning', 'foothold_msgs', 'foothold_recorder'):
    sys.path.insert(0, str(REPO / 'ros2_ws' / 'src' / package))

import numpy as np  # noqa: E402

from foothold_learning.closed_loop import foothold_scorers as fs  # noqa: E402
from foothold_learning.dataset.build_config import DatasetConfig  # noqa: E402
from foothold_sim.terrain import TerrainConfig, generate_terrain  # noqa: E402
from foothold_sim.terrain_families import make_family  # noqa: E402

SIZE_PX = 301
BAD_M = 0.06
HEADINGS_RAD = (0.0, 0.8)


def _edge_only(config: DatasetConfig):
    """The heuristic without its pit term (what it was before)."""
    full = fs.heuristic_predictor(config)

    def predict(patches):
        saved = fs.pit_depth_m
        fs.pit_depth_m = lambda raw, pitch: np.zeros(len(raw))
        try:
            return full(patches)
        finally:
            fs.pit_depth_m = saved

    return predict


def main() -> int:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seed', type=int, default=8)
    args = parser.parse_args()
    config = DatasetConfig()
    full, edge = fs.heuristic_predictor(config), _edge_only(config)
    print(
        '| family | level | heading [rad] | floor points | > 6 cm, heuristic | > 6 cm, edge only |'
    )
    print('|---|---|---|---|---|---|')
    for name in ('stones', 'gaps'):
        for level in (2, 4, 6):
            terrain = generate_terrain(
                TerrainConfig(size_px=SIZE_PX), args.seed, family=make_family(name, level)
            )
            rows, cols = np.mgrid[20 : SIZE_PX - 20 : 2, 20 : SIZE_PX - 20 : 2]
            rows, cols = rows.ravel(), cols.ravel()
            floor = terrain.heights_m[rows, cols] < 0.001
            xy = np.column_stack(terrain.pixel_to_world(rows[floor], cols[floor]))
            for heading in HEADINGS_RAD:
                patches = fs.TerrainHeightSource(terrain, config).patches(xy, heading)
                a, b = full(patches), edge(patches)
                print(
                    f'| {name} | {terrain.family_label} | {heading:g} | {len(xy)} | '
                    f'{np.mean(a > BAD_M):.1%} | {np.mean(b > BAD_M):.1%} |'
                )
    thesis = generate_terrain(TerrainConfig(size_px=401), 3)
    xy = np.random.default_rng(1).uniform(-1.8, 1.8, (4000, 2))
    patches = fs.TerrainHeightSource(thesis, config).patches(xy, 0.3)
    change = full(patches) - edge(patches)
    raised = change[change > 1e-9]
    print(
        f'\nthesis terrain (401 px, seed 3, 4000 random points, heading 0.3): the pit term '
        f'raises {raised.size / change.size:.0%} of the scores, median '
        f'{np.median(raised) * 1000:.1f} mm, p90 {np.percentile(raised, 90) * 1000:.1f} mm, '
        f'max {raised.max() * 1000:.1f} mm'
    )
    return 0


if __name__ == '__main__':
    sys.exit(main())

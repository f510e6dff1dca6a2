"""What exploration does to the data: nominal footholds against explored ones, same placements.

Campaign-like walks without ROS (bench/campaign_walk: the rough 2049 px benchmark terrain,
rim placements from one seed, the robot supervisor's deviation rules), once with the crawl's
own footholds and once with each swing sent to a seeded random candidate of the selector's
grid within --radius-m (foothold_sim.exploration.Explorer, the simulator's explore_radius_m).
Prints, per arm, footholds, heavy slips per 100 (Wilson 95 %), how far the swings were moved
and how many swings had no candidate passing the filters.

    nice -n 10 python bench/exploration/exploration_labels.py --seeds 1 2 --sim-seconds 120
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'stance_labels'))

import numpy as np  # noqa: E402
from campaign_walk import CampaignWalk  # noqa: E402
from stance_labels import wilson  # noqa: E402
from tqdm import tqdm  # noqa: E402

from foothold_learning import contract  # noqa: E402
from foothold_sim.exploration import Explorer, TargetLog  # noqa: E402
from foothold_sim.gait import GaitConfig  # noqa: E402
from foothold_sim.world import PhysicsConfig  # noqa: E402

ADVANCE_S = 10.0  # sim seconds per slice (arms alternate, sharing the machine's load alike)


def run(seeds: list[int], sim_seconds: float, radius_m: float) -> dict:
    """Both arms on every seed, alternated slice by slice."""
    arms = {'nominal': [], f'explore {radius_m:g} m': []}
    for seed in seeds:
        walks = {name: CampaignWalk(GaitConfig(), PhysicsConfig(), seed) for name in arms}
        logs = {}
        for name, walk in walks.items():
            explorer = Explorer(radius_m, seed) if name != 'nominal' else None
            logs[name] = (TargetLog(explorer), explorer)
            walk.world.gait.foothold_selector = logs[name][0]
        done = 0.0
        bar = tqdm(total=sim_seconds, desc=f'seed {seed}', unit='sim s')
        while done < sim_seconds:
            for walk in walks.values():
                walk.advance(min(ADVANCE_S, sim_seconds - done))
            bar.update(min(ADVANCE_S, sim_seconds - done))
            done += ADVANCE_S
        bar.close()
        for name, walk in walks.items():
            log, explorer = logs[name]
            targets = log.drain()
            moved = [math.dist(t.nominal_xy, t.commanded_xy) for t in targets]
            result = walk.finish()
            arms[name].append(
                {
                    'slips': result['slips']['foot_slip_m'],
                    'falls': sum(result['reasons'].values()),
                    'swings': len(targets),
                    'moved_m': moved,
                    'fallbacks': explorer.fallbacks if explorer is not None else 0,
                }
            )
    out = {}
    for name, runs in arms.items():
        slips = np.concatenate([r['slips'] for r in runs])
        moved = np.concatenate([r['moved_m'] for r in runs]) if runs else np.zeros(0)
        heavy = int(np.count_nonzero(contract.is_heavy_slip(slips)))
        low, high = wilson(heavy, slips.size)
        out[name] = {
            'footholds': int(slips.size),
            'heavy': heavy,
            'heavy_per_100': 100 * heavy / slips.size if slips.size else math.nan,
            'heavy_per_100_ci95': [100 * low, 100 * high],
            'deviations': sum(r['falls'] for r in runs),
            'swings': int(moved.size),
            'moved_share': float(np.mean(moved > 1e-9)) if moved.size else math.nan,
            'moved_mean_m': float(moved.mean()) if moved.size else math.nan,
            'no_candidate_swings': sum(r['fallbacks'] for r in runs),
        }
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seeds', type=int, nargs='+', default=[1, 2])
    parser.add_argument('--sim-seconds', type=float, default=120.0, help='per seed and arm')
    parser.add_argument('--radius-m', type=float, default=0.06)
    parser.add_argument('--out', type=Path, default=None, help='JSON summary file')
    args = parser.parse_args()
    started = time.perf_counter()
    result = {'arms': run(args.seeds, args.sim_seconds, args.radius_m)}
    result.update(seeds=args.seeds, sim_seconds=args.sim_seconds, radius_m=args.radius_m)
    result['wall_s'] = time.perf_counter() - started
    text = json.dumps(result, indent=2)
    print(text)
    for name, r in result['arms'].items():
        low, high = r['heavy_per_100_ci95']
        print(
            f'{name}: {r["footholds"]} footholds, {r["heavy_per_100"]:.2f} heavy per 100 '
            f'(95 % CI {low:.2f}-{high:.2f}), {r["deviations"]} deviations, '
            f'{100 * r["moved_share"]:.0f} % of {r["swings"]} swings moved, mean '
            f'{100 * r["moved_mean_m"]:.1f} cm, {r["no_candidate_swings"]} without a candidate'
        )
    if args.out is not None:
        args.out.write_text(text + '\n')


if __name__ == '__main__':
    main()

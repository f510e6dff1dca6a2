"""One foothold per stance against a foothold per contact segment, on the thesis terrain.

Campaign-like walks without ROS (bench/campaign_walk: the rough 2049 px benchmark terrain,
rim placements, the robot supervisor's deviation rules). Every state goes into two recorders:
the stance rule (foothold_msgs_py.stance, what the recorder writes) and a cut at every contact
change (recording formats 1 and 2). Both are labelled as the dataset builder labels them
(unfiltered), and the script prints how many footholds each gives, the heavy-slip rate of
each with a Wilson 95 % interval, and how many stance labels are bit-identical to the segment
label they came from.

    nice -n 10 python bench/stance_labels/stance_labels.py --seeds 1 2 --sim-seconds 120
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402
from campaign_walk import COMMAND_MPS, STATE_PERIOD_S, TERRAIN_SEED  # noqa: E402
from tqdm import tqdm  # noqa: E402

from foothold_learning import contract  # noqa: E402
from foothold_learning.dataset.build_config import DatasetConfig  # noqa: E402
from foothold_learning.dataset.features import run_rows, segment_rows  # noqa: E402
from foothold_recorder.recording import RunRecorder  # noqa: E402
from foothold_recorder.run_session import add_state  # noqa: E402
from foothold_sim.state_message import to_view  # noqa: E402
from foothold_sim.terrain import TerrainConfig, generate_terrain  # noqa: E402
from foothold_sim.world import SimWorld  # noqa: E402
from foothold_supervisor.deviation import (  # noqa: E402
    DeviationMonitor,
    DeviationThresholds,
    StateSample,
)
from foothold_supervisor.placement import RimPlacer  # noqa: E402

LABEL = 'foot_slip_m'
Z_95 = 1.959963984540054


def wilson(k: int, n: int) -> tuple[float, float]:
    """Wilson 95 % interval of k successes in n."""
    if n == 0:
        return math.nan, math.nan
    p = k / n
    centre = (p + Z_95**2 / (2 * n)) / (1 + Z_95**2 / n)
    half = Z_95 * math.sqrt(p * (1 - p) / n + Z_95**2 / (4 * n * n)) / (1 + Z_95**2 / n)
    return centre - half, centre + half


def walk(seed: int, sim_seconds: float, terrain) -> dict:
    """Walk `sim_seconds`; return both label sets and the merge tally."""
    x_min, x_max, y_min, y_max = terrain.extent_m
    monitor = DeviationMonitor(DeviationThresholds(), 0.5 * (x_max - x_min), 0.5 * (y_max - y_min))
    placer, config = RimPlacer(seed), DatasetConfig()
    tally = {'stances': [], 'segments': [], 'identical': 0, 'joined_stances': 0, 'runs': 0}
    with SimWorld(terrain) as world:
        period = max(1, round(STATE_PERIOD_S / world.config.timestep_s))
        recorders = None

        def close() -> None:
            stance = recorders[0].finish('bench')
            cut = recorders[1].finish('bench')
            new, _ = run_rows(stance, terrain, config, 'bench')
            old, _ = segment_rows(cut, terrain, config, 'bench')
            tally['stances'] += new[LABEL].tolist()
            tally['segments'] += old[LABEL].tolist()
            old_by_index = {}
            for f, label in zip(cut.footholds, old[LABEL].tolist()):
                old_by_index[(f.foot_id, float(f.timestamps[0]), float(f.timestamps[-1]))] = label
            for f, label in zip(stance.footholds, new[LABEL].tolist()):
                key = (f.foot_id, float(f.timestamps[0]), float(f.timestamps[-1]))
                if key in old_by_index:
                    tally['identical'] += old_by_index[key] == label or (
                        math.isnan(label) and math.isnan(old_by_index[key])
                    )
                else:
                    tally['joined_stances'] += 1
            tally['runs'] += 1

        steps = int(round(sim_seconds / world.config.timestep_s)) // period
        for _ in tqdm(range(steps), desc=f'seed {seed}', unit='state', mininterval=5):
            if recorders is None:
                p = placer.next()
                world.reset_robot(p.x_m, p.y_m, p.yaw_rad)
                world.set_command(COMMAND_MPS)
                monitor.begin_run()
                recorders = (RunRecorder('t', 'r'), RunRecorder('t', 'r', stance_min_air_s=0.0))
            world.step(period)
            state = world.state()
            view = to_view(state, 0)
            for recorder in recorders:
                add_state(recorder, view, (COMMAND_MPS, 0.0))
            if monitor.update(StateSample.of_sim_state(state, world.health()[0])) is not None:
                close()
                recorders = None
        if recorders is not None:
            close()
    return tally


def summary(tallies: list[dict]) -> dict:
    """Pooled counts and rates over the seeds."""
    out = {'runs': sum(t['runs'] for t in tallies)}
    for name in ('segments', 'stances'):
        labels = np.array([v for t in tallies for v in t[name]], dtype=np.float64)
        finite = labels[np.isfinite(labels)]
        heavy = int(np.count_nonzero(contract.is_heavy_slip(finite)))
        low, high = wilson(heavy, finite.size)
        out[name] = {
            'footholds': int(labels.size),
            'heavy': heavy,
            'heavy_per_100': 100 * heavy / finite.size if finite.size else math.nan,
            'heavy_per_100_ci95': [100 * low, 100 * high],
        }
    out['stance_labels_identical_to_their_segment'] = sum(t['identical'] for t in tallies)
    out['stances_joined_from_several_segments'] = sum(t['joined_stances'] for t in tallies)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seeds', type=int, nargs='+', default=[1, 2])
    parser.add_argument('--sim-seconds', type=float, default=120.0, help='per seed')
    parser.add_argument('--out', type=Path, default=None, help='JSON summary file')
    args = parser.parse_args()
    terrain = generate_terrain(TerrainConfig(), seed=TERRAIN_SEED)
    started = time.perf_counter()
    result = summary([walk(seed, args.sim_seconds, terrain) for seed in args.seeds])
    result.update(seeds=args.seeds, sim_seconds_per_seed=args.sim_seconds)
    result['wall_s'] = time.perf_counter() - started
    text = json.dumps(result, indent=2)
    print(text)
    for name in ('segments', 'stances'):
        r = result[name]
        low, high = r['heavy_per_100_ci95']
        print(
            f'{name}: {r["footholds"]} footholds, {r["heavy"]} heavy slips, '
            f'{r["heavy_per_100"]:.2f} per 100 (95 % CI {low:.2f}-{high:.2f})'
        )
    if args.out is not None:
        args.out.write_text(text + '\n')


if __name__ == '__main__':
    main()

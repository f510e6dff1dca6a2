"""Before a session starts: is there anything left to do, and will it fit on the disk?

Both checks run with the campaign folder open (locked) but before any event is written; when
one says no, the session is given back (`Campaign.discard_session`), so a refused or empty
start leaves the campaign exactly as it was (no `sNNN` without work in its summary).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from process_supervisor.campaign import RECORDINGS_DIR, Campaign
from process_supervisor.config import SupervisorConfig, format_duration
from process_supervisor.disk import free_bytes, megabytes
from process_supervisor.run_plan import RunPlan
from process_supervisor.terrain_choice import TerrainFile

# Disk one foothold costs with both formats (JSON .json.gz + MCAP .mcap), recording format 4:
# 24.1 kB over 2 full numbered runs (`foothold terrain generate --count 2 --seed 2016 --out T &&
# foothold collect --terrains T --runs 2 --seed 2016 --bag-states --out C`, then
# `bench/recording_size C/recordings --terrains T`; docs/recording_format.md, "Size"), rounded
# up so that the estimate errs towards more disk.
BYTES_PER_FOOTHOLD = 25_000
# `--bag-states`: the bag holds the state stream too (/quadruped_state, zstd chunks: 56.0 kB
# per foothold in the same runs).
BAG_STATES_BYTES_PER_FOOTHOLD = 56_000
# Footholds one worker makes per hour, one process per graph, quiet 2-core machine: 40,935
# (bench/campaign_scaling --duration 3m --graph-process both; docs/process_supervisor.md). A
# loaded or slower machine makes fewer, so a duration estimate errs towards more disk.
FOOTHOLDS_PER_WORKER_HOUR = 41_000
# Footholds of one numbered run: 31,752 in the 80 runs of docs/reproduce_results.sh
# (docs/results/campaign_summary.json): a run walks about 280 sim s before it leaves the rim.
FOOTHOLDS_PER_RUN = 400
# Free space under this multiple of the estimate draws a warning at start.
TIGHT_FACTOR = 2.0
SECONDS_PER_HOUR = 3600.0


@dataclass(frozen=True)
class DiskEstimate:
    """What a session will write, and what the disk has."""

    needed_bytes: float
    free_bytes: int
    basis: str  # how the estimate was made, for the message

    @property
    def short(self) -> bool:
        """The free space is less than the estimate: the campaign would fill the disk."""
        return self.free_bytes < self.needed_bytes

    @property
    def tight(self) -> bool:
        """It fits, but with less than TIGHT_FACTOR times the estimate free."""
        return not self.short and self.free_bytes < TIGHT_FACTOR * self.needed_bytes

    def describe(self) -> str:
        """'needs about 2.40 GB (...), 1.10 GB free'."""
        return (
            f'needs about {megabytes(self.needed_bytes)} ({self.basis}),'
            f' {megabytes(self.free_bytes)} free'
        )


def runs_left(
    config: SupervisorConfig, campaign: Campaign, terrains: Sequence[TerrainFile]
) -> int:
    """Numbered runs not recorded yet (0 without --runs)."""
    if config.runs is None:
        return 0
    if not terrains:
        return config.runs  # a new campaign: its terrains are generated at start
    plan = RunPlan(
        config.runs,
        config.seed,
        terrains,
        config.terrain_order,
        campaign.folder / RECORDINGS_DIR,
        config.runs_per_graph,
    )
    return config.runs - len(plan.completed())


def estimate_disk(
    config: SupervisorConfig, campaign: Campaign, runs: int, bag_states: bool = False
) -> DiskEstimate | None:
    """The disk the session needs: `runs` numbered runs, or --duration with every worker;
    `bag_states`: bags with the state stream (collect --bag-states)."""
    if config.runs is not None:
        footholds = runs * FOOTHOLDS_PER_RUN
        basis = f'{runs} run(s) x {FOOTHOLDS_PER_RUN} footholds'
    elif config.duration_s is not None:
        footholds = config.workers * FOOTHOLDS_PER_WORKER_HOUR * config.duration_s
        footholds /= SECONDS_PER_HOUR
        basis = (
            f'{format_duration(config.duration_s)} x {config.workers} worker(s) x'
            f' {FOOTHOLDS_PER_WORKER_HOUR:,} footholds/h'
        )
    else:
        return None  # until Ctrl-C: nothing to estimate
    per_foothold = BYTES_PER_FOOTHOLD + (BAG_STATES_BYTES_PER_FOOTHOLD if bag_states else 0)
    basis += f' x {per_foothold / 1e3:.1f} kB'
    return DiskEstimate(footholds * per_foothold, free_bytes(campaign.folder), basis)

"""Which run comes next: the numbered runs a graph was given, or an endless seeded sequence.

Numbered runs (`runs` parameter, from `foothold collect --runs N --seed S`) take their
placements from (seed, run index) alone, so a run is the same whichever graph or worker does
it. Without a list the graph runs forever on one seeded sequence of placements, as before.
"""

from __future__ import annotations

from collections import deque

from foothold_supervisor.errors import SupervisorConfigError
from foothold_supervisor.placement import RIM_DIAMETER_M, Placement, RimPlacer, run_placer

RUN_LABEL_DIGITS = 6  # 'r000042': the recorder names the run's files after this label


def parse_run_indices(text: str) -> list[int] | None:
    """'0,3,6' -> [0, 3, 6]; '' -> None (endless). Refuses anything else with a hint."""
    text = text.strip()
    if not text:
        return None
    try:
        indices = [int(part) for part in text.split(',')]
    except ValueError as err:
        raise SupervisorConfigError(
            f'runs={text!r} is not a comma-separated list of run indices (e.g. 0,3,6); leave '
            'it empty for an endless sequence of runs'
        ) from err
    if any(i < 0 for i in indices) or len(set(indices)) != len(indices):
        raise SupervisorConfigError(f'runs={text!r} must list distinct indices >= 0')
    return indices


def run_label(index: int) -> str:
    """Label of numbered run `index` (also its recording's name: run_<label>_<terrain>)."""
    return f'r{index:0{RUN_LABEL_DIGITS}d}'


class RunList:
    """The current run's label and placements; `finished()` moves on to the next run."""

    def __init__(
        self, seed: int, rim_diameter_m: float = RIM_DIAMETER_M, indices: list[int] | None = None
    ) -> None:
        """`indices` None: endless runs labelled seed<seed>_run<NNNN>."""
        self.seed = seed
        self.rim_diameter_m = rim_diameter_m
        self._pending = None if indices is None else deque(indices)
        self._endless = RimPlacer(seed, rim_diameter_m)
        self._placer: RimPlacer | None = None
        self._endless_count = 0

    @property
    def numbered(self) -> bool:
        """True for a list of numbered runs."""
        return self._pending is not None

    @property
    def done(self) -> bool:
        """True once every listed run is finished (never for the endless sequence)."""
        return self._pending is not None and not self._pending

    @property
    def current_index(self) -> int | None:
        """Index of the run being prepared or walked (None when endless or done)."""
        return self._pending[0] if self._pending else None

    def label(self) -> str:
        """Label of the current run."""
        if self._pending is None:
            return f'seed{self.seed}_run{self._endless_count + 1:04d}'
        return run_label(self._pending[0])

    def next_placement(self) -> Placement:
        """Start pose for the next reset of the current run (a refused one draws again)."""
        if self._pending is None:
            return self._endless.next()
        if self._placer is None:
            self._placer = run_placer(self.seed, self._pending[0], self.rim_diameter_m)
        return self._placer.next()

    def finished(self) -> None:
        """The current run was written (or given up): the next one comes."""
        self._placer = None
        if self._pending is None:
            self._endless_count += 1
        elif self._pending:
            self._pending.popleft()

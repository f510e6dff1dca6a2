"""CPU seconds of each node process of a graph, read from /proc while the graph runs.

The worker samples its graph's processes every tick, before it reaps them: a process that
exited since the last tick is a zombie until then and /proc still holds its final CPU times,
so the figure of a graph is exact except for a process reaped between two samples (teardown
escalation), which loses at most one tick of CPU. The campaign summary divides the sums by
the simulated time (summary.py: CPU seconds per simulated second of each process kind).
"""

from __future__ import annotations

import os
import time

# Process kinds of the campaign summary: the graph's nodes (graph.GRAPH_NODES names) and the
# process supervisor itself (`foothold collect`).
PROCESS_SUPERVISOR = 'process_supervisor'
_CLOCK_TICKS_PER_S = os.sysconf('SC_CLK_TCK')
# Fields 14 and 15 of /proc/<pid>/stat (utime, stime), counted after the ')' of the command.
_UTIME_FIELD_AFTER_COMM = 11


def process_cpu_s(pid: int) -> float | None:
    """User + system CPU seconds of `pid` (a zombie included); None if it is gone."""
    try:
        with open(f'/proc/{pid}/stat', 'rb') as stat:
            text = stat.read()
    except OSError:
        return None
    fields = text[text.rindex(b')') + 2 :].split()
    utime, stime = fields[_UTIME_FIELD_AFTER_COMM], fields[_UTIME_FIELD_AFTER_COMM + 1]
    return (int(utime) + int(stime)) / _CLOCK_TICKS_PER_S


def own_cpu_s() -> float:
    """CPU seconds of this process (all its threads) so far."""
    return time.process_time()


class GraphCpu:
    """Latest CPU reading of every process of one graph, by node name."""

    def __init__(self) -> None:
        """Nothing read yet."""
        self._latest: dict[str, float] = {}

    def sample(self, pids: dict[str, int]) -> None:
        """Read the CPU seconds of each (name -> pid) still in /proc."""
        for name, pid in pids.items():
            cpu_s = process_cpu_s(pid)
            if cpu_s is not None:
                self._latest[name] = max(cpu_s, self._latest.get(name, 0.0))

    def totals(self) -> dict[str, float]:
        """CPU seconds by node name, rounded to the clock tick's resolution."""
        return {name: round(cpu_s, 3) for name, cpu_s in sorted(self._latest.items())}

"""Where a campaign's CPU went: CPU seconds per simulated second of each process kind.

From the events: each graph's `stop` carries the CPU seconds of its node processes (worker.py
reads them from /proc), each `session_end` the process supervisor's own. Simulated time is
the sum over graphs, so with 2 workers a simulated second of each graph counts once.
"""

from __future__ import annotations

from collections import Counter
from typing import Any

from foothold_msgs_py.cpu_split import MAIN_THREAD, PARTS
from process_supervisor.cpu_accounting import PROCESS_SUPERVISOR
from process_supervisor.graph_process import COMPOSED_GRAPH

# Summary order: the graph's nodes (graph.GRAPH_NODES), the three composed into one process
# (--graph-process one), then the supervisor.
PROCESS_KINDS = (
    'simulator',
    'robot_supervisor',
    'recorder',
    COMPOSED_GRAPH[0],
    PROCESS_SUPERVISOR,
)


def cpu_use(
    events: list[dict[str, Any]], stops: list[dict[str, Any]], sim_time_s: float, footholds: int
) -> dict[str, Any]:
    """CPU seconds by kind, per simulated second, and footholds per CPU second (all kinds)."""
    cpu_s: Counter[str] = Counter()
    for stop in stops:
        for name, seconds in (stop.get('cpu_s') or {}).items():
            cpu_s[name] += float(seconds)
    for event in events:
        if event['event'] == 'session_end' and 'cpu_s' in event:
            cpu_s[PROCESS_SUPERVISOR] += float(event['cpu_s'])
    total_s = sum(cpu_s.values())
    kinds = [k for k in PROCESS_KINDS if k in cpu_s] + sorted(set(cpu_s) - set(PROCESS_KINDS))
    per_sim_s = {k: round(cpu_s[k] / sim_time_s, 4) if sim_time_s else 0.0 for k in kinds}
    split: Counter[str] = Counter()
    for stop in stops:
        for part, seconds in (stop.get('cpu_split') or {}).items():
            split[part] += float(seconds)
    logged = {}
    if split:  # one-process graphs: where their main thread went, as they logged it at exit
        logged['cpu_split'] = {part: round(split[part], 3) for part in PARTS if part in split}
    return {
        **logged,
        'cpu_s': {k: round(cpu_s[k], 3) for k in kinds},
        'cpu_s_total': round(total_s, 3),
        'cpu_s_per_sim_s': per_sim_s,
        'cpu_s_per_sim_s_total': round(total_s / sim_time_s, 4) if sim_time_s else 0.0,
        'footholds_per_cpu_s': round(footholds / total_s, 3) if total_s else 0.0,
    }


def cpu_use_rows(cpu: dict[str, Any] | None) -> list[tuple[str, str]]:
    """Rows of the printed summary: one per process kind, then the total."""
    if not cpu or not cpu['cpu_s']:
        return []
    rows = [
        (f'CPU {kind.replace("_", " ")}', f'{seconds:.1f} s, {per_sim:.3f} s per sim s')
        for (kind, seconds), per_sim in zip(cpu['cpu_s'].items(), cpu['cpu_s_per_sim_s'].values())
    ]
    split = cpu.get('cpu_split')
    if split:
        graph_s = cpu['cpu_s'].get(COMPOSED_GRAPH[0], 0.0)
        other_s = graph_s - split.get(MAIN_THREAD, 0.0)
        parts = ', '.join(f'{part} {seconds:.1f} s' for part, seconds in split.items())
        rows.append(
            (
                f'CPU {COMPOSED_GRAPH[0].replace("_", " ")} split',
                f'{parts}; other threads (DDS, logging) {other_s:.1f} s',
            )
        )
    rows.append(
        (
            'CPU all processes',
            f'{cpu["cpu_s_total"]:.1f} s, {cpu["cpu_s_per_sim_s_total"]:.3f} s per sim s,'
            f' {cpu["footholds_per_cpu_s"]:.2f} footholds per CPU s',
        )
    )
    return rows

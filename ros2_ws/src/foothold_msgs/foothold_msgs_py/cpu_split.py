"""The CPU split a one-process graph logs at exit: written by collection_graph, read by the
process supervisor into the campaign summary (one contract, both sides import it).

    CPU split: main thread 41.2 s; simulator stepping and publishing 33.0 s; callbacks of all
    nodes 8.2 s

A graph of one process has one CPU figure in /proc; this line says where its main thread went.
"""

from __future__ import annotations

import re
from collections.abc import Mapping

MARKER = 'CPU split: '
MAIN_THREAD = 'main thread'
STEPPING = 'simulator stepping and publishing'
CALLBACKS = 'callbacks of all nodes'
PARTS = (MAIN_THREAD, STEPPING, CALLBACKS)
_PART = re.compile(r'([a-z ]+?) (-?\d+(?:\.\d+)?) s')


def format_cpu_split(seconds: Mapping[str, float]) -> str:
    """The log line for CPU seconds by part (PARTS order)."""
    return MARKER + '; '.join(f'{name} {seconds[name]:.1f} s' for name in PARTS)


def parse_cpu_split(text: str) -> dict[str, float] | None:
    """CPU seconds by part from the last split line in `text` (a log's tail), or None."""
    at = text.rfind(MARKER)
    if at < 0:
        return None
    line = text[at + len(MARKER) :].split('\n', 1)[0]
    found = {m.group(1).strip(): float(m.group(2)) for m in _PART.finditer(line)}
    return {name: found[name] for name in PARTS} if all(n in found for n in PARTS) else None

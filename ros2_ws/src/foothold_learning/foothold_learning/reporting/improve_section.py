"""The feedback-loop section of `foothold report`: the per-round table and curve of
`foothold improve`."""

from __future__ import annotations

import html
from pathlib import Path

from foothold_learning.artifacts import read_json
from foothold_learning.closed_loop.improve import SUMMARY_FILE
from foothold_learning.closed_loop.improve_report import CURVE_FILE, TABLE_FILE
from foothold_learning.reporting.walk_eval_section import markdown_to_html

IMPROVE_DIR = 'improve'  # the campaign subfolder `foothold report --campaign` looks for


def improve_section(folder: Path, image) -> str:
    """improve.md as a table, the scorer and the rounds run, and improve_curve.png.

    `image(path, alt=...)` embeds one PNG (report._image); no improve.md, no section.
    """
    table = folder / TABLE_FILE
    if not table.is_file():
        return ''
    parts = ['<h2>Feedback loop (improve)</h2>']
    summary = folder / SUMMARY_FILE
    if summary.is_file():
        payload = read_json(summary)
        config, rounds = payload.get('config', {}), payload.get('rounds', [])
        parts.append(
            f'<p>Scorer {html.escape(str(config.get("model", "?")))}, {len(rounds)} round(s), '
            f'seed {config.get("seed", "?")}, explore radius '
            f'{config.get("explore_radius_m", 0.0)} m; held out: '
            f'{len(config.get("heldout_terrains", []))} terrain(s).</p>'
        )
    parts.append(markdown_to_html(table.read_text()))
    parts.append(image(folder / CURVE_FILE, alt='improve curve'))
    return ''.join(parts)

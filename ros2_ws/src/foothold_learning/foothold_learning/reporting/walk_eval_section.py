"""The walk-eval section of `foothold report`: its markdown table, metric figures, top view."""

from __future__ import annotations

import html
from pathlib import Path

from foothold_learning.artifacts import read_json

WALK_EVAL_DIR = 'walk_eval'  # the campaign subfolder `foothold report --campaign` looks for
WALK_EVAL_JSON, WALK_EVAL_MD = 'walk_eval.json', 'walk_eval.md'
TOP_VIEW_PNG = 'walk_eval_top_view.png'


def markdown_to_html(markdown: str) -> str:
    """walk_eval.md as HTML: each pipe table (blocks between blank lines) a table, other
    lines paragraphs; the |---| separator rows are dropped."""
    parts = []
    for block in markdown.split('\n\n'):
        lines = [line for line in block.splitlines() if line.strip()]
        table = [line for line in lines if line.strip().startswith('|')]
        parts += [f'<p>{html.escape(line)}</p>' for line in lines if line not in table]
        parts.append(_table_to_html(table))
    return ''.join(parts)


def _table_to_html(lines: list[str]) -> str:
    rows = [[cell.strip() for cell in line.strip().strip('|').split('|')] for line in lines]
    rows = [r for r in rows if not all(set(c) <= set('-: ') for c in r)]
    if not rows:
        return ''
    head = ''.join(f'<th>{html.escape(c)}</th>' for c in rows[0])
    body = ''.join(
        '<tr>' + ''.join(f'<td>{html.escape(c)}</td>' for c in row) + '</tr>' for row in rows[1:]
    )
    return f'<table><tr>{head}</tr>{body}</table>'


def walk_eval_section(folder: Path, image) -> str:
    """The table, every figure listed in walk_eval.json and the paired top view.

    `image(path, alt=...)` embeds one PNG (report._image); a missing figure is skipped.
    """
    table = folder / WALK_EVAL_MD
    if not table.is_file():
        return ''
    parts = ['<h2>Closed-loop benchmark (walk-eval)</h2>']
    payload = read_json(folder / WALK_EVAL_JSON) if (folder / WALK_EVAL_JSON).is_file() else {}
    meta = payload.get('meta', {})
    if meta.get('command'):
        parts.append(
            f'<p><code>{html.escape(meta["command"])}</code>; arms '
            f'{html.escape(", ".join(meta.get("arms", [])))}, '
            f'{meta.get("runs_per_terrain", "?")} run(s) per terrain, '
            f'{len(payload.get("trials", []))} trials.</p>'
        )
    parts.append(markdown_to_html(table.read_text()))
    figures = [f for f in payload.get('files', []) if f.endswith('.png')]
    figures = figures or sorted(
        p.name for p in folder.glob('walk_eval_*.png') if p.name != TOP_VIEW_PNG
    )
    parts += [image(folder / name, alt=name) for name in figures]
    parts.append(image(folder / TOP_VIEW_PNG, alt='paired top view'))
    return ''.join(parts)

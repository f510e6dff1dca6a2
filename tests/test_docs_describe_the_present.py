"""The docs describe the product as it is: a short README, and no history of the work.

The README is for a newcomer who has five minutes: at most README_MAX_LINES lines and
README_MAX_WORDS words. About 1,200 words of prose read in five minutes at 250 words a
minute; the rest is tables and commands a reader skims. Details live in docs/. No doc tells
how the work went: numbered sessions or rounds, issue numbers, the team, merges, or result
files named after a session (`state_cost_s6.md`). A benchmark page states its target plainly
instead.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / 'README.md'
README_MAX_LINES = 200
README_MAX_WORDS = 1_800
# Phrases that tell the history of the work, with what each is.
HISTORY_PATTERNS = {
    'a numbered session': r'\bsessions?\s+\d+',
    'a numbered round': r'(?<![-\w])rounds?\s+\d+\b',
    'a session of the work': r'\b(this|last|previous|earlier|next|since)\s+session\b',
    'an issue number': r'\bissues?\s*#?\d+',
    'a ticket number': r'(?<![\w&/#])#\d+\b',
    'the team': r'\bengineers?\b',
    'the lead': r'\bthe lead\b',
    'a merge of the work': r'\b(after|before)\s+(all\s+)?(the\s+)?merg(es?|ing)\b',
    'an audit label': r'\bs\d+\s+audit\b',
    'a file named after a session': r'\b\w+_s\d+(_\w+)?\.(md|json|png|txt)\b',
}
HISTORY = re.compile('|'.join(f'(?P<p{i}>{p})' for i, p in enumerate(HISTORY_PATTERNS.values())))


def history_phrases(text: str) -> list[str]:
    """Each phrase of `text` that tells the history of the work, with what it is."""
    kinds = list(HISTORY_PATTERNS)
    return [
        f'{match.group(0)!r} ({kinds[int(match.lastgroup[1:])]})'
        for match in HISTORY.finditer(text)
    ]


def bench_docstrings() -> dict[Path, str]:
    """The module docstring of every benchmark script (what `--help` prints)."""
    texts = {}
    for path in sorted((ROOT / 'bench').iterdir()):
        if path.is_file() and path.suffix in ('', '.py'):
            try:
                texts[path] = ast.get_docstring(ast.parse(path.read_text())) or ''
            except (SyntaxError, UnicodeDecodeError):
                continue
    return texts


def docs() -> dict[Path, str]:
    """README, docs/*.md, the tables in docs/results/, any README under bench/, and the
    benchmarks' docstrings."""
    results = ROOT / 'docs' / 'results'
    pages = [README, *sorted((ROOT / 'docs').glob('*.md'))]
    pages += [*sorted(results.glob('*.md')), *sorted(results.glob('*.txt'))]
    pages += sorted(ROOT.glob('bench/**/README*'))
    return {**{page: page.read_text() for page in pages}, **bench_docstrings()}


def test_the_history_check_finds_planted_sentences() -> None:
    """The checker can fail: each planted sentence is caught, product sentences are not."""
    planted = [
        'Measured in session 6 with the old probe.',
        'Several engineers shared the two cores.',
        'The issue 17 target is 10 footholds per CPU second.',
        'Moved by #16, see issue #14.',
        'After all merges the lead ran it again.',
        'The table is in results/state_cost_s6.md.',
        'Round 2 of the audit found it; the s5 audit agrees.',
        'Since session 3 the default is one process.',
    ]
    for sentence in planted:
        assert history_phrases(sentence), sentence
    product = (
        'Each `foothold collect` run on a campaign folder writes `sessions/s001.json`; resuming '
        'starts a new session. Times are rounded to 3 decimals; 3 rounds of the lockstep '
        'campaign ran. Target: 10 footholds per CPU second. See [the table](#one-worker-2).'
    )
    assert history_phrases(product) == []


def test_no_doc_tells_the_history_of_the_work() -> None:
    pages = docs()
    assert README in pages and len(pages) > 10 and len(bench_docstrings()) > 5
    found = [
        f'{path.relative_to(ROOT)}: {phrase}'
        for path, text in pages.items()
        for phrase in history_phrases(text)
    ]
    assert not found, 'say what the product does, not how the work went: ' + '; '.join(found)


def test_the_readme_is_a_five_minute_read() -> None:
    text = README.read_text()
    lines, words = len(text.splitlines()), len(text.split())
    assert lines <= README_MAX_LINES, f'README.md has {lines} lines: move details to docs/'
    assert words <= README_MAX_WORDS, f'README.md has {words} words: move details to docs/'

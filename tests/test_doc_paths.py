"""Every repository path the docs name exists, so a move that forgets a doc fails here.

Checked: words in backticks in README.md and docs/*.md that look like paths into the source
(their first folder is a folder of the repository, a ROS package or a Python product package:
`ros2_ws/src/...`, `process_supervisor/...`, `foothold_sim/ground.py`, `evaluation/crossval.py`),
bare module names (`atomic_file.py`: some file of the source has that name), and relative
markdown links. Outputs (`demo_out/...`, campaign folders, /tmp) and ROS type
names (`foothold_msgs/QuadrupedState`) are not paths into the source and are passed over.
What counts as source is the tracked folders named below, never what the work tree holds:
`make demo` before `make test` leaves `demo_out/` in the checkout, and a benchmark or a
campaign may leave `bench_out/`, `campaigns/` or `out/`.
"""

from __future__ import annotations

import re
import subprocess
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / 'README.md', *sorted((ROOT / 'docs').glob('*.md'))]
# What colcon makes: named in the docs, absent from a fresh clone.
BUILD_OUTPUTS = ('ros2_ws/install', 'ros2_ws/build', 'ros2_ws/log')
# A name ending so is a file; a word without one is only checked under a top-level folder.
FILE_SUFFIXES = frozenset(
    {'.py', '.md', '.msg', '.srv', '.xml', '.sh', '.json', '.toml', '.txt', '.png', '.gif'}
)
PATH_WORD = re.compile(r'[\w.\-/]+')
BACKTICKED = re.compile(r'`([^`\n]+)`')
LINK = re.compile(r'\]\(([^)\s]+)\)')
MODULE_NAME = re.compile(r'\w+\.py')
SOURCE_FOLDERS = ('ros2_ws/src', 'process_supervisor', 'tests', 'bench')
# The repository's top-level folders (git ls-files); a doc path starting at the root must start
# with one of them. What the tools write into the checkout is not among them.
TRACKED_TOP_FOLDERS = frozenset({'bench', 'docs', 'process_supervisor', 'ros2_ws', 'tests'})
WORK_TREE_OUTPUTS = ('demo_out', 'campaigns', 'bench_out', 'out')


@cache
def roots() -> tuple[Path, ...]:
    """Where a named path may start: the repository, its ROS packages, its Python packages."""
    packages = sorted(p for p in (ROOT / 'ros2_ws' / 'src').iterdir() if p.is_dir())
    python_packages = [init.parent for pkg in packages for init in pkg.glob('*/__init__.py')] + [
        ROOT / 'process_supervisor' / 'process_supervisor'
    ]
    return (
        ROOT,
        ROOT / 'ros2_ws' / 'src',
        ROOT / 'process_supervisor',
        *packages,
        *python_packages,
    )


def starts_in_the_source(first: str) -> bool:
    """True if a path's first folder is a tracked top-level folder or one inside the source."""
    if first in TRACKED_TOP_FOLDERS:
        return True
    return any((root / first).is_dir() for root in roots() if root != ROOT)


def is_source_path(word: str) -> bool:
    """True for a word that names a file or folder of the source (see the module docstring)."""
    if '/' not in word or word.startswith(('/', '.')) or word.startswith(BUILD_OUTPUTS):
        return False
    first = word.split('/')[0]
    if not starts_in_the_source(first):
        return False
    return (
        word.endswith('/')
        or Path(word).suffix in FILE_SUFFIXES
        or first in TRACKED_TOP_FOLDERS - {'ros2_ws'}
        or word.startswith('ros2_ws/src/')
    )


def backticked_words(doc: Path) -> list[str]:
    """Every word in backticks, without a trailing `:line` or `::test` and punctuation."""
    words = []
    for quoted in BACKTICKED.findall(doc.read_text()):
        for word in quoted.split():
            word = word.split('::')[0].rstrip('.,;')
            words.append(re.sub(r':\d+(-\d+)?$', '', word))
    return words


def named_paths(doc: Path) -> list[str]:
    """The source paths a doc names in backticks."""
    return [w for w in backticked_words(doc) if PATH_WORD.fullmatch(w) and is_source_path(w)]


@cache
def source_module_names() -> frozenset[str]:
    """The name of every Python file of the source (not the venv, not colcon's folders)."""
    return frozenset(p.name for folder in SOURCE_FOLDERS for p in (ROOT / folder).rglob('*.py'))


def test_the_docs_name_source_paths() -> None:
    """The extraction finds what it is for (a broken regex would pass everything)."""
    found = {word for doc in DOCS for word in named_paths(doc)}
    assert 'process_supervisor/' in ' '.join(found) and len(found) > 30, sorted(found)
    assert not is_source_path('foothold_msgs/QuadrupedState')


def test_outputs_left_in_the_checkout_are_not_source() -> None:
    """`make demo` then `make test`: demo_out/ exists, and its files are still not source."""
    for folder in WORK_TREE_OUTPUTS:
        for word in (f'{folder}/latest/report.html', f'{folder}/latest/commands.sh', f'{folder}/'):
            assert not is_source_path(word), word
    assert is_source_path('docs/results.md') and is_source_path('foothold_sim/terrain.py')


def test_the_tracked_top_level_folders_are_the_repository_s() -> None:
    """TRACKED_TOP_FOLDERS follows the repository (checked where git knows the checkout)."""
    result = subprocess.run(
        ['git', 'ls-files'], cwd=ROOT, capture_output=True, text=True, check=False
    )
    if result.returncode != 0:
        pytest.skip('not a git checkout: ' + result.stderr.strip())
    tracked = {line.split('/')[0] for line in result.stdout.splitlines() if '/' in line}
    assert tracked - {'.ci'} == TRACKED_TOP_FOLDERS
    assert not set(WORK_TREE_OUTPUTS) & tracked


def test_every_path_named_in_the_docs_exists() -> None:
    missing = [
        f'{doc.relative_to(ROOT)}: `{word}`'
        for doc in DOCS
        for word in named_paths(doc)
        if not any((root / word).exists() for root in roots())
    ]
    assert not missing, 'stale paths (moved or renamed?): ' + ', '.join(missing)


def test_every_module_named_in_the_docs_exists() -> None:
    missing = [
        f'{doc.relative_to(ROOT)}: `{word}`'
        for doc in DOCS
        for word in backticked_words(doc)
        if MODULE_NAME.fullmatch(word) and word not in source_module_names()
    ]
    assert not missing, 'stale module names (moved or renamed?): ' + ', '.join(missing)


def test_every_relative_link_in_the_docs_exists() -> None:
    missing = [
        f'{doc.relative_to(ROOT)}: ({link})'
        for doc in DOCS
        for link in LINK.findall(doc.read_text())
        if not re.match(r'[a-z]+:', link)
        and link.split('#')[0]
        and not (doc.parent / link.split('#')[0]).exists()
    ]
    assert not missing, 'broken links: ' + ', '.join(missing)

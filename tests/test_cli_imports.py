"""`foothold --help` stays quick: building the parser imports no torch, sklearn or matplotlib
(the config dataclasses the help reads live in torch-free modules; handlers import the rest).
scipy.ndimage comes in through the patch contract (contract.py), which the dataset needs."""

from __future__ import annotations

import json
import subprocess
import sys

HEAVY = ('torch', 'sklearn', 'matplotlib')
TIMEOUT_S = 120  # a cold interpreter on a loaded 2-core machine
# Build the parser, render every subcommand's help, then list what got imported.
PROBE = f"""
import json, sys
from process_supervisor.foothold_cli import build_parser
parser = build_parser()
parser.format_help()
actions = [a for a in parser._actions if getattr(a, 'choices', None)]
for sub in actions[0].choices.values():
    sub.format_help()
print(json.dumps({{
    'commands': sorted(actions[0].choices),
    'heavy': sorted(m for m in sys.modules if m.split('.')[0] in {HEAVY!r}),
}}))
"""


def test_foothold_help_imports_no_heavy_library() -> None:
    result = subprocess.run(
        [sys.executable, '-c', PROBE], capture_output=True, text=True, timeout=TIMEOUT_S
    )
    assert result.returncode == 0, result.stderr
    loaded = json.loads(result.stdout.splitlines()[-1])
    # Every package's commands registered (a skipped registrar would import nothing too).
    assert {'train', 'evaluate', 'scoremap', 'report', 'dataset', 'collect'} <= set(
        loaded['commands']
    ), (loaded['commands'], result.stderr)
    assert 'skipping' not in result.stderr, result.stderr
    assert not loaded['heavy'], f'imported while building the help: {loaded["heavy"][:10]}'


def test_learning_help_shows_the_config_defaults() -> None:
    """The defaults in `foothold evaluate/scoremap --help` are the config dataclasses' own."""
    import argparse

    from foothold_learning import learning_cli
    from foothold_learning.evaluation.evaluation_configs import CrossValConfig, EvaluationConfig
    from foothold_learning.maps.map_configs import SLOW_REGION_PX, ZoomWindow

    parser = argparse.ArgumentParser()
    subparsers = parser.add_subparsers(dest='command')
    learning_cli.register(subparsers)
    helps = {name: sub.format_help() for name, sub in subparsers.choices.items()}
    evaluate, scoremap = (' '.join(helps[n].split()) for n in ('evaluate', 'scoremap'))
    assert f'resamples ({CrossValConfig().n_bootstrap})' in evaluate
    assert f'error bars ({EvaluationConfig().curve_seeds})' in evaluate
    assert '(' + ' '.join(f'{v:g}' for v in EvaluationConfig().curve_fractions) + ')' in evaluate
    assert f'(default: {" ".join(CrossValConfig().cnn_variants)})' in evaluate
    assert f'in metres ({ZoomWindow().size_m:g})' in scoremap
    assert f'skip; {SLOW_REGION_PX})' in scoremap
    argv = ['scoremap', 'terrain.png', '--models', 'm', '--heading', '0', '--out', 'o']
    args = parser.parse_args(argv)
    assert tuple(args.zoom_centre) == ZoomWindow().centre_xy_m
    assert args.zoom_size_m == ZoomWindow().size_m and args.slow_region == SLOW_REGION_PX

"""Pack trained model folders as the shipped reference models (models/reference.py).

    python -m foothold_learning.models.reference_pack --root ROOT --out PACKAGE_FOLDER

ROOT is the folder docs/reproduce_reference_models.sh fills: `dataset.h5`, `terrains/`,
`campaign/summary.json`, `models/<set>/` (one `foothold train` folder per set), `loto/` (the
leave-one-terrain-out output), `failure_loto.md` and `commands.sh` (every command it ran, one
a line). The model files are copied as they are; `manifest.json` gets their sha256, the
dataset's sha256, each set's exact training command, and each model's predictions on
`reference.fixed_inputs()`, which the tests compare against the loaded files.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

from foothold_learning.dataset.reader import file_sha256
from foothold_learning.models.reference import (
    FIXED_PATCH_NAMES,
    MANIFEST,
    PREDICTION_TOLERANCE,
    SETS,
    predict_fixed,
)

FORMAT_VERSION = 1
# What `foothold train` writes that the models need (the training-curve PNG is left out).
MODEL_FILES = ('svr.joblib', 'svr.json', 'svr_split.npz', 'cnn.pt', 'cnn.json', 'cnn_split.npz')
# Tables: where the script leaves them -> where they are shipped (the package data globs).
TABLE_FILES = {
    'loto/crossval.md': 'loto/crossval.md',
    'loto/crossval.json': 'loto/crossval.json',
    'failure_loto.md': 'loto/failure_loto.md',
}
DESCRIPTIONS = {
    'patch': 'SVR and thesis CNN on the 20 x 20 patch; slip label (m)',
    'state': 'SVR and thesis CNN with the robot-state inputs (--inputs patch+state); slip (m)',
    'failure': 'failure classifiers (--target failure): logistic regression on the SVR '
    'features and the thesis CNN with a logit output; P(failure)',
}


def command_lines(root: Path) -> list[str]:
    """The commands the reproduction script ran, in order."""
    return [line.strip() for line in (root / 'commands.sh').read_text().splitlines() if line]


def find_command(lines: list[str], *needles: str) -> str:
    """The last command that contains every needle."""
    hits = [line for line in lines if all(n in line for n in needles)]
    if not hits:
        raise SystemExit(f'reference_pack: no command with {needles} in commands.sh')
    return hits[-1]


def training_command(lines: list[str], name: str) -> str:
    """The last `foothold train` command whose --out is models/<name> (not a fold's folder)."""
    for line in reversed(lines):
        words = line.split()
        if 'train' in words and '--out' in words:
            out = words[words.index('--out') + 1]
            if Path(out).parts[-2:] == ('models', name):
                return line
    raise SystemExit(f'reference_pack: no `foothold train --out .../models/{name}` in commands.sh')


def dataset_entry(root: Path, lines: list[str]) -> dict:
    """sha256, size and labels of the dataset every set learnt from."""
    from foothold_learning.dataset.reader import load_dataset

    dataset = load_dataset(root / 'dataset.h5', 'failure')
    return {
        'file': 'dataset.h5 (not shipped: rebuilt by docs/reproduce_reference_models.sh)',
        'sha256': dataset.sha256,
        'footholds': int(len(dataset.slip_m)),
        'failures': int(dataset.failure.sum()),
        'terrains': sorted(set(dataset.terrain_id.tolist())),
        'runs': int(len(set(dataset.run_id.tolist()))),
        'builder_version': dataset.builder_version,
        'command': find_command(lines, 'foothold dataset build'),
    }


def pack(root: Path, out: Path) -> dict:
    """Copy every set into out and write its manifest; returns the manifest."""
    lines = command_lines(root)
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    sets = {}
    for name in SETS:
        source = root / 'models' / name
        files = [f for f in MODEL_FILES if (source / f).is_file()]
        (out / name).mkdir()
        for f in files:
            shutil.copy2(source / f, out / name / f)
        sets[name] = {
            'description': DESCRIPTIONS[name],
            'command': training_command(lines, name),
            'files': {f: file_sha256(out / name / f) for f in files},
            'predictions': predict_fixed(out / name),
        }
    tables = {}
    for relative, shipped in TABLE_FILES.items():
        target = out / shipped
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(root / relative, target)
        tables[shipped] = file_sha256(target)
    terrains = {
        path.stem: json.loads(path.read_text())['png_sha256']
        for path in sorted((root / 'terrains').glob('*.json'))
        if 'png_sha256' in json.loads(path.read_text())
    }
    summary = json.loads((root / 'campaign' / 'summary.json').read_text())
    manifest = {
        'format_version': FORMAT_VERSION,
        'what': 'a small reference: models trained on one short exploration campaign, for '
        'trying the tools without collecting first (docs/reference_models.md)',
        'campaign': {
            'command': find_command(lines, 'foothold collect'),
            'terrain_commands': [line for line in lines if 'foothold terrain generate' in line],
            'summary': summary,
        },
        'dataset': dataset_entry(root, lines),
        'training_terrains': terrains,
        'sets': sets,
        'fixed_inputs': {
            'patches': list(FIXED_PATCH_NAMES),
            'definition': 'foothold_learning.models.reference.fixed_inputs()',
            'tolerance': PREDICTION_TOLERANCE,
        },
        'loto': {
            'command': find_command(lines, '--cross-validate terrain'),
            'failure_commands': [line for line in lines if 'failure_loto/' in line],
            'files': tables,
        },
    }
    manifest['size_bytes'] = sum(p.stat().st_size for p in out.rglob('*') if p.is_file())
    (out / MANIFEST).write_text(json.dumps(manifest, indent=2) + '\n')
    manifest['size_bytes'] = sum(p.stat().st_size for p in out.rglob('*') if p.is_file())
    return manifest


def main(argv: list[str] | None = None) -> int:
    """Command line: pack ROOT into OUT and print the shipped size."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--root', type=Path, required=True)
    parser.add_argument('--out', type=Path, required=True)
    args = parser.parse_args(argv)
    manifest = pack(args.root, args.out)
    print(f'packed {", ".join(SETS)} into {args.out}: {manifest["size_bytes"] / 1e6:.2f} MB')
    return 0


if __name__ == '__main__':
    sys.exit(main())

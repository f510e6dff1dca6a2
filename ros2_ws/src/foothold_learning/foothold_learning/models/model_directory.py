"""A models folder written by `foothold train`: its SVR and CNN, checked to share one split."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from foothold_learning.artifacts import read_json
from foothold_learning.dataset.reader import FootholdDataset
from foothold_learning.errors import ModelFileError
from foothold_learning.models.cnn import CNN_META, load_cnn
from foothold_learning.models.reference import resolve_models, training_terrain_digests
from foothold_learning.models.svr import SVR_META, load_svr
from foothold_learning.models.train_command import SPLIT_FILE, load_splits


@dataclass
class LoadedModels:
    """Whatever models a directory holds, with their sidecars and the shared split."""

    svr: object | None
    svr_meta: dict | None
    cnn: object | None
    cnn_meta: dict | None
    splits: dict[str, dict[str, np.ndarray]]

    def metas(self) -> dict[str, dict]:
        """Sidecars of the models present."""
        return {k: m for k, m in (('svr', self.svr_meta), ('cnn', self.cnn_meta)) if m}


def trained_target(models_dir: str | Path) -> str | None:
    """The label (--target) the models of a folder learnt, from their sidecars.

    None when no sidecar records one (older models) or they disagree; an unreadable sidecar
    is left for load_models to report.
    """
    targets = set()
    models_dir = resolve_models(models_dir)
    for name in (SVR_META, CNN_META):
        path = Path(models_dir) / name
        try:
            targets.add(read_json(path).get('dataset', {}).get('target'))
        except (OSError, ValueError, AttributeError):
            continue
    targets.discard(None)
    return targets.pop() if len(targets) == 1 else None


def load_models(models_dir: str | Path, dataset: FootholdDataset | None = None) -> LoadedModels:
    """Load svr/cnn from a directory (or the shipped `reference[:set]`); check they share one
    split and match the dataset."""
    models_dir = Path(resolve_models(models_dir))
    found = {
        name: (models_dir / SPLIT_FILE.format(model=name)).is_file() for name in ('svr', 'cnn')
    }
    if not any(found.values()):
        raise ModelFileError(f'{models_dir} holds no trained model; run `foothold train`')
    svr, svr_meta = load_svr(models_dir) if found['svr'] else (None, None)
    cnn, cnn_meta = load_cnn(models_dir) if found['cnn'] else (None, None)
    splits = {n: load_splits(models_dir / SPLIT_FILE.format(model=n)) for n in found if found[n]}
    names = list(splits)
    if len(names) == 2:
        for kind in ('balanced', 'natural'):
            for set_name, rows in splits['svr'][kind].items():
                if not np.array_equal(rows, splits['cnn'][kind][set_name]):
                    raise ModelFileError(
                        f'svr and cnn in {models_dir} were trained on different splits '
                        f'({kind} {set_name} differs); retrain both with the same --seed, '
                        '--filters and --holdout-terrain'
                    )
    loaded = LoadedModels(svr, svr_meta, cnn, cnn_meta, splits[names[0]])
    if dataset is not None:
        try:
            check_models_match(loaded, dataset)
        except ModelFileError as err:
            if training_terrain_digests(models_dir) is None:
                raise
            raise ModelFileError(
                f'{err}; the reference models learnt the dataset that '
                'docs/reproduce_reference_models.sh builds'
            ) from err
    return loaded


def check_models_match(models: LoadedModels, dataset: FootholdDataset) -> None:
    """Raise ModelFileError unless every model learnt this file and this label."""
    for name, meta in models.metas().items():
        if meta['dataset']['sha256'] != dataset.sha256:
            raise ModelFileError(
                f'the {name} model was trained on dataset sha256 '
                f'{meta["dataset"]["sha256"][:12]}..., {dataset.path} is '
                f'{dataset.sha256[:12]}...; evaluate on the dataset it was trained on'
            )
        learnt = meta['dataset'].get('target')
        if learnt is not None and learnt != dataset.target:
            raise ModelFileError(
                f'the {name} model learnt the {learnt!r} label, but {dataset.path} is '
                f'loaded with --target {dataset.target}; evaluate with --target {learnt} '
                "(or leave --target out: evaluate then uses the models' label)"
            )

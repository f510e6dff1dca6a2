"""A models folder written by `foothold train`: its SVR and CNN, checked to share one split."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from foothold_learning.dataset.reader import FootholdDataset
from foothold_learning.errors import ModelFileError
from foothold_learning.models.cnn import load_cnn
from foothold_learning.models.svr import load_svr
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


def load_models(models_dir: str | Path, dataset: FootholdDataset | None = None) -> LoadedModels:
    """Load svr/cnn from a directory; check they share one split and match the dataset."""
    models_dir = Path(models_dir)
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
        for name, meta in loaded.metas().items():
            if meta['dataset']['sha256'] != dataset.sha256:
                raise ModelFileError(
                    f'the {name} model was trained on dataset sha256 '
                    f'{meta["dataset"]["sha256"][:12]}..., {dataset.path} is '
                    f'{dataset.sha256[:12]}...; evaluate on the dataset it was trained on'
                )
    return loaded

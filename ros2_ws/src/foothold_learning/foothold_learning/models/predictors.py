"""Predict dataset rows with a fitted SVR pipeline or CNN, whatever inputs it was trained on."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from foothold_learning.dataset.reader import FootholdDataset
from foothold_learning.models.cnn import FootholdCnn, predict_patches
from foothold_learning.models.model_inputs import INPUTS_PATCH, dataset_state
from foothold_learning.models.svr import svr_inputs, svr_rows

RowPredictor = Callable[[np.ndarray], np.ndarray]


def rows_predictor(model: object, dataset: FootholdDataset) -> RowPredictor:
    """predict(rows) -> slip (m) of those dataset rows, with the state if the model reads it.

    `model` is an SVR pipeline, a FootholdCnn or a CnnRegressor; DatasetError when the model
    reads the state and the dataset has none.
    """
    net = getattr(model, 'model_', model)
    if isinstance(net, FootholdCnn):
        if not net.state_features:
            return lambda rows: predict_patches(net, dataset.heightmap[rows])
        state = dataset_state(dataset)
        return lambda rows: predict_patches(net, dataset.heightmap[rows], state=state[rows])
    if svr_inputs(model) == INPUTS_PATCH:
        return lambda rows: model.predict(dataset.heightmap_raw_m[rows])
    state = dataset_state(dataset)
    return lambda rows: model.predict(svr_rows(dataset.heightmap_raw_m[rows], state[rows]))

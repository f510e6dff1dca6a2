"""What a model reads (`foothold train --inputs`): the patch alone, or the patch and the robot
state (foothold_learning.state_inputs), and the state's standardisation.

`patch` is the thesis's model. `patch+state` adds the 18 state features: the SVR after its 5
patch features (all 23 standardised by its pipeline's scaler), the CNN through a vector branch
(model cnn.py). A state value that is not known (NaN: a foot not seen yet at the start of a
run) is replaced by the training mean, i.e. 0 once standardised; a scorer refuses NaN state
instead (score_service). Plain numpy; no torch or sklearn here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from foothold_learning.dataset.reader import FootholdDataset
from foothold_learning.errors import DatasetError, ModelFileError
from foothold_learning.state_inputs import STATE_FEATURE_NAMES, STATE_FEATURES

INPUTS_PATCH = 'patch'
INPUTS_STATE = 'patch+state'
INPUTS = (INPUTS_PATCH, INPUTS_STATE)
MIN_STD = 1e-6  # a constant state feature (one foot only, a level trunk) is left unscaled


def check_inputs(inputs: str) -> str:
    """The name, or ValueError naming the choices."""
    if inputs not in INPUTS:
        raise ValueError(f'inputs must be one of {INPUTS}, not {inputs!r}')
    return inputs


def model_inputs(meta: dict | None) -> str:
    """What the model of a sidecar reads ('patch' for models that record nothing)."""
    return (meta or {}).get('inputs', INPUTS_PATCH)


def dataset_state(dataset: FootholdDataset) -> np.ndarray:
    """(N, STATE_FEATURES) state vectors of a dataset, or DatasetError if it has none."""
    if dataset.state is None:
        raise DatasetError(
            f'{dataset.path} has no robot state (schema version {dataset.schema_version}, '
            'no other_feet_position_m); rebuild it with `foothold dataset` to use '
            f'--inputs {INPUTS_STATE}'
        )
    return dataset.state


def dataset_direction(dataset: FootholdDataset) -> np.ndarray:
    """(N,) slip direction in the body frame (rad), or DatasetError if the file has none."""
    if dataset.slip_direction_body_rad is None:
        raise DatasetError(
            f'{dataset.path} has no slip_direction_body_rad column; rebuild it with '
            '`foothold dataset` to learn the slip direction'
        )
    return dataset.slip_direction_body_rad


@dataclass(frozen=True)
class StateScaler:
    """Per-feature mean and std of the training state; NaN becomes 0 after scaling."""

    mean: np.ndarray  # (STATE_FEATURES,)
    std: np.ndarray  # (STATE_FEATURES,)

    @classmethod
    def fit(cls, state: np.ndarray) -> StateScaler:
        """Mean and std (ddof 0) of the finite values of each feature."""
        state = np.asarray(state, dtype=np.float64)
        with np.errstate(all='ignore'):
            mean = np.nan_to_num(np.nanmean(state, axis=0)) if len(state) else np.zeros(0)
            std = np.nan_to_num(np.nanstd(state, axis=0)) if len(state) else np.zeros(0)
        if mean.shape != (STATE_FEATURES,):
            mean, std = np.zeros(STATE_FEATURES), np.ones(STATE_FEATURES)
        return cls(mean, np.where(std < MIN_STD, 1.0, std))

    def transform(self, state: np.ndarray) -> np.ndarray:
        """(N, STATE_FEATURES) float32 standardised state, unknown values 0."""
        scaled = (np.asarray(state, dtype=np.float64) - self.mean) / self.std
        return np.nan_to_num(scaled, nan=0.0, posinf=0.0, neginf=0.0).astype(np.float32)

    def to_dict(self) -> dict:
        """JSON sidecar form, with the feature names."""
        return {
            'features': list(STATE_FEATURE_NAMES),
            'mean': [float(v) for v in self.mean],
            'std': [float(v) for v in self.std],
            'unknown_value': 'NaN -> 0 after scaling (the training mean)',
        }

    @classmethod
    def from_dict(cls, values: dict, where: str) -> StateScaler:
        """Rebuild from a sidecar; ModelFileError if its features are not this build's."""
        if list(values.get('features', [])) != list(STATE_FEATURE_NAMES):
            raise ModelFileError(
                f'{where} was trained on state features {values.get("features")}, this '
                f'Foothold computes {list(STATE_FEATURE_NAMES)}; train it again'
            )
        return cls(np.asarray(values['mean'], float), np.asarray(values['std'], float))


def state_sidecar(inputs: str, scaler: StateScaler | None) -> dict:
    """The `inputs` entries every model sidecar carries."""
    out: dict = {'inputs': inputs}
    if inputs == INPUTS_STATE and scaler is not None:
        out['state'] = scaler.to_dict()
    return out

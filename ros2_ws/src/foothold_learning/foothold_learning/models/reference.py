"""The reference models shipped with foothold_learning, named `reference` wherever a models
folder is asked for (`--models reference`, the scorer node's `models` parameter).

The package data folder `reference_models/` holds one `foothold train` folder per set
(`patch`: SVR + CNN on the patch; `state`: SVR + CNN with the robot-state inputs; `failure`:
the `--target failure` classifiers), the leave-one-terrain-out tables the tools wrote, and
`manifest.json`: every file's sha256, the dataset's sha256, the exact commands and the
predictions of each model on fixed inputs (`fixed_inputs`). `resolve_models` is the one place
that turns a name into a folder; it checks every file of the set against the manifest first.
"""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path

import numpy as np

from foothold_learning.errors import ModelFileError

REFERENCE = 'reference'  # `--models reference` = the `patch` set; `reference:<set>` another
SETS = ('patch', 'state', 'failure')
DEFAULT_SET = 'patch'
PACKAGE_FOLDER = 'reference_models'
MANIFEST = 'manifest.json'
# float32 CNNs and float64 sklearn models give the recorded numbers to rounding on any CPU;
# 1e-5 (m of slip, or probability) is far below any difference a scorer could act on.
PREDICTION_TOLERANCE = 1e-5
RESTORE_HINT = (
    'restore the package data (`git checkout ros2_ws/src/foothold_learning/foothold_learning/'
    'reference_models`, then `make setup`) or pass a `foothold train` folder'
)

# The fixed inputs the recorded predictions are made on (patch convention of contract.py:
# column = along the walking direction, row = to the left; centre pixel [10, 10]).
PATCH_PX = 20
STEP_COLUMN = 13  # a 4 cm step up 3 px (3 cm) ahead of the centre
STEP_HEIGHT_M = 0.04
GAP_COLUMNS = slice(11, 17)  # a 6 cm wide, 12 cm deep gap just ahead of the centre
GAP_DEPTH_M = 0.12
FIXED_PATCH_NAMES = ('flat', 'step_up_4cm', 'gap_6cm')
# A standing crawl (m, world frame = body frame, yaw 0): LF, RF, LH, RH ball centres.
FIXED_FEET_M = ((0.30, 0.20, 0.0), (0.30, -0.20, 0.0), (-0.30, 0.20, 0.0), (-0.30, -0.20, 0.0))
FIXED_FOOT = 0  # LF steps
FIXED_QUATERNION_XYZW = (0.0, 0.0, 0.0, 1.0)


def reference_spec(spec: object) -> str | None:
    """The set a models argument names ('patch', ...), or None when it is a folder path."""
    text = str(spec)
    if text == REFERENCE:
        return DEFAULT_SET
    if text.startswith(REFERENCE + ':'):
        name = text.split(':', 1)[1]
        if name not in SETS:
            raise ModelFileError(
                f'{text!r} names no reference set; use {REFERENCE} or '
                + ', '.join(f'{REFERENCE}:{s}' for s in SETS)
            )
        return name
    return None


def reference_root() -> Path:
    """The installed reference_models folder of foothold_learning (package data)."""
    return Path(str(resources.files('foothold_learning') / PACKAGE_FOLDER))


def read_manifest(root: Path | None = None) -> dict:
    """manifest.json of the shipped set; ModelFileError when it is missing or unreadable."""
    path = (root or reference_root()) / MANIFEST
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError) as err:
        raise ModelFileError(
            f'the reference models are not installed ({path}: {type(err).__name__}); '
            + RESTORE_HINT
        ) from err


def verify_set(name: str, root: Path | None = None) -> Path:
    """The folder of one reference set, after checking each of its files against the
    manifest (a missing file or another sha256 is a ModelFileError naming the file)."""
    from foothold_learning.dataset.reader import file_sha256

    root = root or reference_root()
    manifest = read_manifest(root)
    entry = manifest.get('sets', {}).get(name)
    if entry is None:
        raise ModelFileError(f'the reference manifest lists no set {name!r}; ' + RESTORE_HINT)
    for relative, expected in entry['files'].items():
        path = root / name / relative
        if not path.is_file():
            raise ModelFileError(f'reference model file {path} is missing; ' + RESTORE_HINT)
        actual = file_sha256(path)
        if actual != expected:
            raise ModelFileError(
                f'reference model file {path} has sha256 {actual[:12]}..., the manifest '
                f'says {expected[:12]}... (changed or damaged); ' + RESTORE_HINT
            )
    return root / name


def resolve_models(spec: str | Path | None) -> str | None:
    """A models argument as a folder: `reference[:set]` becomes the verified shipped folder,
    anything else is returned as given (a folder a user trained). None stays None."""
    if spec is None or spec == '':
        return None if spec is None else ''
    name = reference_spec(spec)
    return str(spec) if name is None else str(verify_set(name))


def training_terrain_digests(models_dir: str | Path) -> set[str] | None:
    """png sha256 of the terrains the shipped models learnt from, when models_dir is a
    reference set (its dataset is not shipped); None for any other folder."""
    root = reference_root()
    try:
        inside = Path(models_dir).resolve().parent == root.resolve()
    except OSError:
        return None
    if not inside or not (root / MANIFEST).is_file():
        return None
    return set(read_manifest(root).get('training_terrains', {}).values())


def fixed_inputs() -> tuple[np.ndarray, np.ndarray]:
    """The fixed raw patches (3, 20, 20) in metres and one state (3, 18) per patch."""
    from foothold_learning.state_inputs import other_feet, state_features

    flat = np.zeros((PATCH_PX, PATCH_PX))
    step = flat.copy()
    step[:, STEP_COLUMN:] = STEP_HEIGHT_M
    gap = flat.copy()
    gap[:, GAP_COLUMNS] = -GAP_DEPTH_M
    patches = np.stack((flat, step, gap))
    feet = np.asarray(FIXED_FEET_M)[None]
    index = np.full(1, FIXED_FOOT)
    candidate = feet[:, FIXED_FOOT]
    state = state_features(index, FIXED_QUATERNION_XYZW, candidate, other_feet(index, feet))
    return patches, np.repeat(state, len(patches), axis=0)


def predict_fixed(models_dir: str | Path) -> dict[str, list[float]]:
    """Each model of a folder on the fixed inputs: slip (m) or P(failure), per model."""
    from foothold_learning.contract import normalise_patches
    from foothold_learning.dataset.reader import TARGET_FAILURE
    from foothold_learning.models.failure_models import cnn_probability, logistic_probability
    from foothold_learning.models.model_directory import load_models
    from foothold_learning.models.model_inputs import INPUTS_STATE, model_inputs
    from foothold_learning.models.svr import svr_rows

    models = load_models(models_dir)
    raw, state = fixed_inputs()
    scale = next(iter(models.metas().values()))['dataset']['heightmap_scale_m']
    normalised = normalise_patches(raw, scale)
    out: dict[str, np.ndarray] = {}
    failure = any(m['dataset'].get('target') == TARGET_FAILURE for m in models.metas().values())
    if models.svr is not None:
        rows = svr_rows(raw, state if model_inputs(models.svr_meta) == INPUTS_STATE else None)
        predict = logistic_probability if failure else lambda svr, x: svr.predict(x)
        out['svr'] = predict(models.svr, rows)
    if models.cnn is not None:
        from foothold_learning.models.cnn import predict_patches

        given = state if model_inputs(models.cnn_meta) == INPUTS_STATE else None
        out['cnn'] = (
            cnn_probability(models.cnn, normalised)
            if failure
            else predict_patches(models.cnn, normalised, state=given)
        )
    return {name: [float(v) for v in values] for name, values in out.items()}

"""Models with robot-state inputs (--inputs patch+state): they learn what the patch cannot
show, record their inputs and state scaling, and every predictor feeds them the state."""

from __future__ import annotations

from foothold_testing.learning_campaign import state_campaign_fixture  # noqa: F401 (fixture)

# isort: split
import numpy as np
import pytest

from foothold_learning.closed_loop.foothold_scorers import TerrainHeightSource, make_scorer
from foothold_learning.dataset.build_config import DatasetConfig
from foothold_learning.dataset.heightmap import extract_patches, normalise_patches
from foothold_learning.dataset.reader import load_dataset
from foothold_learning.errors import DatasetError, ModelFileError
from foothold_learning.evaluation.evaluate_command import metrics_table
from foothold_learning.maps.scoremap_command import write_scoremap
from foothold_learning.models.cnn import predict_patches
from foothold_learning.models.model_directory import load_models
from foothold_learning.models.model_inputs import INPUTS_STATE, StateScaler
from foothold_learning.models.predictors import rows_predictor
from foothold_learning.models.splits import SplitConfig
from foothold_learning.models.svr import svr_rows
from foothold_learning.models.train_command import train
from foothold_learning.state_inputs import STATE_FEATURE_NAMES, STATE_FEATURES, state_features
from foothold_sim.foothold_selection import SwingState
from foothold_sim.terrain import Terrain
from foothold_testing.synthetic_datasets import SyntheticConfig, write_synthetic


def test_the_dataset_gives_state_vectors_computed_at_load_time(state_campaign):
    dataset = load_dataset(state_campaign.dataset)
    assert dataset.state.shape == (len(dataset), STATE_FEATURES)
    assert dataset.schema_version == 3
    one_hot = dataset.state[:, :4]
    np.testing.assert_array_equal(one_hot.argmax(axis=1), dataset.foot_id)
    # the planted stance (noise 3 cm): the other feet lie 0.4 to 0.72 m from the candidate
    others = dataset.state[:, 6:15].reshape(-1, 3, 3)
    distance = np.linalg.norm(others[..., :2], axis=2)
    assert distance.min() > 0.2 and distance.max() < 0.95


def test_state_models_learn_the_slip_only_the_state_shows(state_campaign):
    metas = state_campaign.metas
    for model in ('svr', 'cnn'):
        patch = metas['patch', model]['metrics']['test_natural']['rmse_m']
        state = metas[INPUTS_STATE, model]['metrics']['test_natural']['rmse_m']
        assert state < 0.8 * patch, model


def test_sidecars_record_inputs_names_and_scaling(state_campaign):
    dataset = load_dataset(state_campaign.dataset)
    metas = state_campaign.metas
    for model in ('svr', 'cnn'):
        assert metas['patch', model]['inputs'] == 'patch' and 'state' not in metas['patch', model]
        meta = metas[INPUTS_STATE, model]
        assert meta['inputs'] == INPUTS_STATE
        assert meta['state']['features'] == list(STATE_FEATURE_NAMES)
        scaler = StateScaler.from_dict(meta['state'], model)
        train_rows = np.load(state_campaign.state_models / f'{model}_split.npz')['balanced_train']
        # the standardisation is the training rows' (roll: a uniform spread, not the default 1)
        roll = STATE_FEATURE_NAMES.index('roll_rad')
        assert scaler.mean[roll] == pytest.approx(dataset.state[train_rows, roll].mean(), abs=1e-5)
        assert scaler.std[roll] == pytest.approx(dataset.state[train_rows, roll].std(), rel=1e-4)
    assert metas[INPUTS_STATE, 'svr']['features'][5:] == list(STATE_FEATURE_NAMES)
    assert metas[INPUTS_STATE, 'cnn']['state_branch']['features'] == STATE_FEATURES


def test_loaded_models_predict_with_the_state_as_trained(state_campaign):
    dataset = load_dataset(state_campaign.dataset)
    models = load_models(state_campaign.state_models, dataset)
    rows = models.splits['natural']['test']
    svr = models.svr.predict(svr_rows(dataset.heightmap_raw_m[rows], dataset.state[rows]))
    np.testing.assert_array_equal(rows_predictor(models.svr, dataset)(rows), svr)
    cnn = predict_patches(models.cnn, dataset.heightmap[rows], state=dataset.state[rows])
    np.testing.assert_array_equal(rows_predictor(models.cnn, dataset)(rows), cnn)
    table = metrics_table(models, dataset, 0.02)
    stored = state_campaign.metas[INPUTS_STATE, 'cnn']['metrics']['test_natural']['rmse_m']
    assert table['test_natural']['regression']['cnn']['rmse_m'] == pytest.approx(stored, rel=1e-5)
    with pytest.raises(ModelFileError, match='needs the robot state'):
        predict_patches(models.cnn, dataset.heightmap[rows])
    with pytest.raises(ModelFileError, match='robot state'):
        models.svr.predict(dataset.heightmap_raw_m[rows])


def test_unknown_state_values_are_the_training_mean(state_campaign):
    dataset = load_dataset(state_campaign.dataset)
    models = load_models(state_campaign.state_models, dataset)
    rows = np.arange(5)
    state = dataset.state[rows].copy()
    state[:, 6:] = np.nan  # the other feet not known yet
    mean = StateScaler.from_dict(state_campaign.metas[INPUTS_STATE, 'cnn']['state'], 'cnn').mean
    imputed = dataset.state[rows].copy()
    imputed[:, 6:] = mean[6:]
    np.testing.assert_allclose(
        predict_patches(models.cnn, dataset.heightmap[rows], state=state),
        predict_patches(models.cnn, dataset.heightmap[rows], state=imputed),
        atol=1e-5,
    )
    assert np.isfinite(models.svr.predict(svr_rows(dataset.heightmap_raw_m[rows], state))).all()


def test_a_dataset_without_state_is_refused_for_state_inputs(tmp_path):
    path = write_synthetic(tmp_path / 'v2.h5', SyntheticConfig(n_terrains=1, runs_per_terrain=4))
    assert load_dataset(path).state is None
    with pytest.raises(DatasetError, match='rebuild it with `foothold dataset`'):
        train(path, 'svr', tmp_path / 'm', SplitConfig(), progress=False, inputs=INPUTS_STATE)
    assert not (tmp_path / 'm' / 'svr.json').exists()


def test_a_score_map_of_a_state_model_is_refused(state_campaign, tmp_path):
    terrain = Terrain('flat', np.zeros((64, 64), dtype=np.float32), 0.01)
    with pytest.raises(ModelFileError, match='read the robot state'):
        write_scoremap(terrain, state_campaign.state_models, 0.0, tmp_path, progress=False)
    assert not list(tmp_path.iterdir())


def test_closed_loop_scorers_feed_the_state_and_patch_models_ignore_it(state_campaign):
    terrain = Terrain('flat', np.zeros((201, 201), dtype=np.float32), 0.01)
    source = TerrainHeightSource(terrain)
    points = np.array([[0.3, -0.2], [0.32, -0.18], [0.28, -0.24]])
    feet = np.array([[0.3, 0.2, 0.025], [0.3, -0.2, 0.025], [-0.3, 0.2, 0.025], [-0.3, -0.2, 0]])
    rolled = np.array([np.sin(0.075), 0.0, 0.0, np.cos(0.075)])  # roll 0.15 rad
    state = SwingState(rolled, feet)
    cnn = make_scorer('cnn', source, state_campaign.state_models)
    assert cnn.needs_state
    with pytest.raises(ModelFileError, match='reads the robot state'):
        cnn('RF', 0.0, points)
    slip, valid = cnn('RF', 0.0, points, state=state)
    assert valid.all()
    # the candidate's ball centre on the flat ground: z = the foot radius
    vectors = state_features(
        np.full(3, 1),
        rolled,
        np.column_stack((points, np.full(3, 0.025))),
        np.repeat(feet[[0, 2, 3]][None], 3, axis=0),
    )
    raw = extract_patches(terrain, points, np.zeros(3), DatasetConfig())
    model = load_models(state_campaign.state_models).cnn
    expected = predict_patches(model, normalise_patches(raw, DatasetConfig()), state=vectors)
    np.testing.assert_allclose(slip, expected, atol=1e-6)
    patch = make_scorer('svr', source, state_campaign.patch_models)
    assert not patch.needs_state
    np.testing.assert_array_equal(patch('RF', 0.0, points)[0], patch('RF', 0.0, points, state)[0])


def test_the_walk_eval_scorer_of_a_state_folder_reads_the_state(state_campaign, tmp_path):
    from foothold_learning.closed_loop.walk_eval import TrialSpec
    from foothold_learning.closed_loop.walk_eval_runner import TrialJob, scorer_for
    from foothold_sim.terrain import save_terrain

    terrain = Terrain('flat', np.zeros((201, 201), dtype=np.float32), 0.01)
    path = save_terrain(terrain, tmp_path / 'terrains')
    spec = TrialSpec(str(path), 'flat', 'flat', 0, 0, 0.0, 0.0, 0.0)
    cache: dict = {}
    scorer = scorer_for(TrialJob(spec, 'svr'), str(state_campaign.state_models), cache)
    assert (
        scorer.needs_state and cache[('svr', str(state_campaign.state_models))][1] == INPUTS_STATE
    )
    again = scorer_for(TrialJob(spec, 'svr'), str(state_campaign.state_models), cache)
    assert again.needs_state  # from the cache, still with its inputs


@pytest.mark.slow
def test_a_walk_with_a_state_model_scores_every_swing_with_the_gaits_state(
    state_campaign, tmp_path
):
    from foothold_learning.closed_loop.walk_eval import make_specs, run_trial
    from foothold_learning.closed_loop.walk_eval_runner import TrialJob, scorer_for
    from foothold_sim.terrain import TerrainConfig, generate_terrain, save_terrain

    terrain = generate_terrain(TerrainConfig(size_px=257), seed=3)
    save_terrain(terrain, tmp_path / 'terrains')
    spec = make_specs([tmp_path / 'terrains' / 'terrain_000.json'], 1, 4, rim_diameter_m=0.3)[0]
    scorer = scorer_for(TrialJob(spec, 'cnn'), str(state_campaign.state_models), {})
    result = run_trial(spec, 'cnn', scorer, rim_diameter_m=0.3)
    assert scorer.needs_state and len(result.latencies_s) >= 4, result.stop_reason
    assert result.fallbacks == 0  # no swing lacked the state or failed to score

"""CNN training: beats the mean and the SVR on the directional planted signal; seeded."""

from __future__ import annotations

from foothold_testing.learning_campaign import campaign_fixture  # noqa: F401 (fixture, OMP env)

# isort: split
import numpy as np

from foothold_learning.models.cnn import CnnConfig
from foothold_learning.models.cnn_training import CnnRegressor, CnnTrainConfig
from foothold_testing.synthetic_datasets import SyntheticConfig, make_synthetic


def test_cnn_beats_the_mean_and_the_svr_on_the_directional_signal(campaign):
    cnn = campaign.cnn_meta['metrics']
    svr = campaign.svr_meta['metrics']
    for name in ('val_balanced', 'test_balanced'):
        assert cnn[name]['rmse_m'] < 0.6 * cnn[name]['mean_rmse_m']
        assert cnn[name]['rmse_m'] < 0.85 * svr[name]['rmse_m']


def test_history_logs_rmse_per_epoch_and_the_best_epoch_is_kept(campaign):
    meta = campaign.cnn_meta
    history = meta['history']
    assert [h['epoch'] for h in history] == list(range(1, meta['epochs_run'] + 1))
    assert all('train_rmse_m' in h and 'val_rmse_m' in h for h in history)
    best = min(history, key=lambda h: h['val_rmse_m'])
    assert meta['best_epoch'] == best['epoch']
    assert abs(meta['metrics']['val_balanced']['rmse_m'] - best['val_rmse_m']) < 1e-6
    assert (campaign.models / 'cnn_training.png').stat().st_size > 0


def test_same_seed_same_model_other_seed_other_model():
    data = make_synthetic(SyntheticConfig(n_terrains=1, runs_per_terrain=4, seed=2))
    x, y = data['heightmap'][:256], data['slip_m'][:256]
    config = CnnConfig(fc_sizes=(32, 16))

    def fit(seed):
        train = CnnTrainConfig(epochs=2, batch_size=32, seed=seed)
        return CnnRegressor(config, train, progress=False).fit(x, y, x[:64], y[:64])

    a, b, c = fit(1), fit(1), fit(2)
    np.testing.assert_array_equal(a.predict(x), b.predict(x))
    assert not np.array_equal(a.predict(x), c.predict(x))
    assert a.best_epoch_ in (1, 2) and len(a.history_) == 2


def test_early_stopping_stops_after_patience_epochs_without_improvement():
    data = make_synthetic(SyntheticConfig(n_terrains=1, runs_per_terrain=3, seed=5))
    x, y = data['heightmap'][:128], data['slip_m'][:128]
    noise = np.random.default_rng(0).permutation(y)  # validation labels unrelated to x
    train = CnnTrainConfig(epochs=30, batch_size=32, patience_epochs=2, seed=0, learning_rate=1e-2)
    model = CnnRegressor(CnnConfig(fc_sizes=(16, 8)), train, progress=False)
    model.fit(x, y, x[:64], noise[:64])
    assert model.n_epochs_run_ < 30
    assert model.n_epochs_run_ - model.best_epoch_ == 2

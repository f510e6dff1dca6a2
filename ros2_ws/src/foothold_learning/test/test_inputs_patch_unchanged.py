"""`--inputs patch` (the default) is the model it was before robot-state inputs existed.

The expected predictions were computed by the code before the robot-state inputs, on the same
seeded synthetic dataset and training settings (there, and with this code, the sha256 of all
predictions was svr 978ac434d57280cc..., cnn 764fdd7016c4f51a...). The
tolerances only leave room for another CPU's float rounding.
"""

from __future__ import annotations

from foothold_testing.learning_campaign import campaign_fixture  # noqa: F401 (OMP env)

# isort: split
import numpy as np

from foothold_learning.dataset.reader import load_dataset
from foothold_learning.models.cnn import CnnConfig, predict_patches
from foothold_learning.models.cnn_training import CnnTrainConfig
from foothold_learning.models.model_directory import load_models
from foothold_learning.models.splits import SplitConfig
from foothold_learning.models.train_command import train
from foothold_testing.synthetic_datasets import SyntheticConfig, write_synthetic

DATA = SyntheticConfig(n_terrains=2, runs_per_terrain=6, seed=3)
ROWS = np.arange(0, 556, 37)
EXPECTED_SVR_M = [
    0.021282193828122235,
    0.02517825642580885,
    0.008739093354697906,
    0.003713294815662578,
    0.008681450531376693,
    0.019110394018530437,
    0.012110938898574931,
    0.008600623026863034,
    0.009083936905568975,
    0.01034589107611334,
    0.02808695529468131,
    0.008827126673415099,
    0.006618577975878288,
    0.006575294287608717,
    0.01550957805206949,
    0.01661602170053616,
]
EXPECTED_CNN_M = [
    0.02170746773481369,
    0.021982906386256218,
    0.021725362166762352,
    0.021770574152469635,
    0.021791448816657066,
    0.021799705922603607,
    0.02177184447646141,
    0.021740833297371864,
    0.021709216758608818,
    0.021798117086291313,
    0.021669844165444374,
    0.02170218527317047,
    0.021720118820667267,
    0.021828994154930115,
    0.021864252164959908,
    0.021692024543881416,
]


def test_default_inputs_train_the_models_of_before(tmp_path):
    path = write_synthetic(tmp_path / 'd.h5', DATA)
    models = tmp_path / 'm'
    svr_meta = train(path, 'svr', models, SplitConfig(seed=1), progress=False)
    cnn_meta = train(
        path,
        'cnn',
        models,
        SplitConfig(seed=1),
        cnn_config=CnnConfig(fc_sizes=(32, 16)),
        cnn_train=CnnTrainConfig(epochs=3, seed=0),
        progress=False,
    )
    assert svr_meta['inputs'] == cnn_meta['inputs'] == 'patch'
    assert 'state_branch' not in cnn_meta
    dataset = load_dataset(path)
    loaded = load_models(models, dataset)
    assert len(dataset) == 798
    svr = loaded.svr.predict(dataset.heightmap_raw_m[ROWS])
    cnn = predict_patches(loaded.cnn, dataset.heightmap[ROWS])
    np.testing.assert_allclose(svr, EXPECTED_SVR_M, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(cnn, EXPECTED_CNN_M, rtol=0, atol=1e-7)

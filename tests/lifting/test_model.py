import json

import numpy as np
import pytest
import torch

from tgt_dataset.errors import InputError, TgtError
from tgt_dataset.lifting.data import Standardiser
from tgt_dataset.lifting.model import (Lifter, LifterNet, apply_max_norm, flops_per_frame, n_parameters,
                                       resolve_device)


def test_full_size_network_matches_the_paper():
    net = LifterNet(22, 36, hidden=1024, blocks=2)
    linear = [m for m in net.modules() if isinstance(m, torch.nn.Linear)]
    bn = [m for m in net.modules() if isinstance(m, torch.nn.BatchNorm1d)]
    assert len(linear) == 6 and len(bn) == 5
    assert 4.2e6 < n_parameters(net) < 4.4e6  # "about 4 M parameters"
    assert flops_per_frame(net) == 2 * (22 * 1024 + 4 * 1024 * 1024 + 1024 * 36)
    assert net.eval()(torch.zeros(3, 22)).shape == (3, 36)


def test_residual_blocks_add_their_input():
    net = LifterNet(4, 3, hidden=8, blocks=1, dropout=0.0).eval()
    block = net.blocks[0]
    with torch.no_grad():
        for m in block.body.modules():
            if isinstance(m, torch.nn.Linear):
                m.weight.zero_()
                m.bias.fill_(-1.0)  # ReLU then gives 0 -> the block is the identity
        x = torch.randn(5, 8)
        torch.testing.assert_close(block(x), x)


def test_max_norm_caps_every_weight_row():
    net = LifterNet(22, 36, hidden=32)
    with torch.no_grad():
        for m in net.modules():
            if isinstance(m, torch.nn.Linear):
                m.weight.mul_(10)
    apply_max_norm(net, 1.0)
    for m in net.modules():
        if isinstance(m, torch.nn.Linear):
            assert m.weight.norm(dim=1).max() <= 1.0 + 1e-5


def _lifter(hidden=16, residual=True):
    rng = np.random.default_rng(0)
    std = Standardiser.fit(rng.normal(size=(50, 22)), rng.normal(size=(50, 36)))
    trained = [True] * 12
    trained[3] = False  # e.g. no nose in the training data
    mean = rng.normal(0, 0.3, (13, 3))
    mean[0] = 0
    return Lifter.new(hidden, 1, 0.5, std, trained, mean, residual, torch.device("cpu"))


@pytest.mark.parametrize("residual", [True, False])
def test_save_load_round_trip(tmp_path, residual):
    lifter = _lifter(residual=residual)
    lifter.save(tmp_path)
    back = Lifter.load(tmp_path)
    assert back.residual == residual
    np.testing.assert_allclose(back.mean_pose, lifter.mean_pose)
    uv = np.random.default_rng(1).uniform(200, 800, size=(7, 13, 2))
    a, b = lifter.predict(uv), back.predict(uv)
    np.testing.assert_allclose(a, b, atol=1e-6)
    assert np.isnan(a[:, 4]).all()  # the untrained nose comes out missing
    np.testing.assert_allclose(a[:, 0], 0.0)  # pelvis at the origin
    assert json.loads((tmp_path / "lifter.json").read_text())["arch"]["hidden"] == 16


def test_load_names_the_problem(tmp_path):
    with pytest.raises(InputError, match="lifter.json is missing"):
        Lifter.load(tmp_path)
    _lifter().save(tmp_path)
    cfg = json.loads((tmp_path / "lifter.json").read_text())
    cfg["arch"]["hidden"] = 32
    (tmp_path / "lifter.json").write_text(json.dumps(cfg))
    with pytest.raises(InputError, match="weights do not load"):
        Lifter.load(tmp_path)
    cfg["input_joints"] = ["neck"]
    (tmp_path / "lifter.json").write_text(json.dumps(cfg))
    with pytest.raises(InputError, match="joint lists"):
        Lifter.load(tmp_path)


def test_device_choice():
    assert resolve_device("cpu").type == "cpu"
    assert resolve_device("auto").type in ("cpu", "cuda")
    with pytest.raises(TgtError):
        resolve_device("tpu")
    if not torch.cuda.is_available():
        with pytest.raises(TgtError, match="no CUDA"):
            resolve_device("cuda")
